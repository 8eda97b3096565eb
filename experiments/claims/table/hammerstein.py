"""C2 and C3, the Hammerstein models 2 and 3: NLGPC controls well; GPC loosely tuned,
heavily penalised and after much tuning; the re-reads at the tuning map's best tuning."""

from __future__ import annotations

from ..plan import PERSIST_PERIOD, PERSIST_SAMPLES
from ..verdict import FRACTION
from .base import (
    BEYOND,
    CLAIM,
    EXCURSION_SOURCE,
    NOISE_SOURCE,
    PER_SEED_SOURCE,
    SENSITIVITY,
    SIMILAR_SOURCE,
    Row,
    offset_row,
    sign_row,
)
from .statements import Q_GOOD, Q_HEAVY, Q_LOOSE, Q_OFFSET

PERSIST_SOURCE = NOISE_SOURCE + " (the same τ as the 50-sample rows)"
FLOOR_SOURCE = (
    "constant 0.01 × the setpoint span: an offset below 1 % of the span is no offset "
    "(method §13; noise-free, so no noise to beat)"
)


def persist_rows(
    rid: str, claim: str, m: str, gp: str, counted: bool, where: str
) -> tuple[Row, ...]:
    """``<rid>-persists`` (with the paper's noise) and ``<rid>-persists-nf`` (noise-free): the
    offset of GPC at ``where`` at the end of long segments (:data:`PERSIST_PERIOD`)."""
    M = m.capitalize()
    lead = "" if counted else f"{BEYOND} "
    return (
        Row(
            f"{rid}-persists",
            claim,
            CLAIM,
            f"{lead}{M}: the offset of GPC at {where} persists: still beyond the noise "
            f"threshold at the end of {PERSIST_PERIOD}-sample segments",
            Q_OFFSET,
            f"{gp} at {where}, period={PERSIST_PERIOD}, samples={PERSIST_SAMPLES} × seeds",
            f"post-start-up max |offset| with {PERSIST_PERIOD}-sample segments",
            "stable and >",
            "stable and > {threshold_value:.3g}",
            PERSIST_SOURCE,
            FRACTION,
            counted,
            "{n_pass}/{n} seeds stable with an offset beyond the noise threshold at the end of "
            "{period}-sample segments (median {median:.3g}; with the paper's 50-sample segments "
            "{median_visible:.3g}; mean signed offset {median_mean_offset:.3g}). Noise-free the "
            "largest offset is {nf_short} at 50-sample segments and {nf_long} at {period}.",
        ),
        Row(
            f"{rid}-persists-nf",
            claim,
            CLAIM,
            f"{SENSITIVITY} {rid}-persists without noise (plant.noise_var=0): an offset beyond "
            f"1 % of the setpoint span at the end of {PERSIST_PERIOD}-sample segments",
            Q_OFFSET,
            f"{gp} at {where}, period={PERSIST_PERIOD}, noise-free, first seed",
            f"post-start-up max |offset| with {PERSIST_PERIOD}-sample segments, noise-free",
            "stable and >",
            "stable and > {threshold_value:.3g}",
            FLOOR_SOURCE,
            FRACTION,
            False,
            "Noise-free largest offset {nf_long} at {period}-sample segments against "
            "{floor:.3g} (at the paper's 50-sample segments {nf_short}): {n_pass}/{n}.",
        ),
    )


def hammerstein_rows(claim: str, m: str, nl: str, gp: str) -> tuple[Row, ...]:
    M = m.capitalize()
    return (
        offset_row(f"{claim}a", claim, f"{M}: NLGPC controls well", Q_GOOD[claim], f"{nl} × seeds"),
        Row(
            f"{claim}b",
            claim,
            CLAIM,
            f"{M}: loosely tuned GPC (Table 1, λ = {{lam_loose:g}}) gives large outputs or "
            "instability",
            Q_LOOSE,
            f"{gp} at Table 1's λ × seeds",
            "post-start-up excursion beyond the setpoint range, in ranges (inf if unstable)",
            "unstable or >",
            "unstable or > {threshold_value:g}",
            EXCURSION_SOURCE,
            FRACTION,
            True,
            "{n_pass}/{n} seeds (GPC orders: {orders}, A15): {n_unstable} unstable, leaving "
            "the envelope at sample {median_unstable_at} (median; the first setpoint change "
            "is at sample {t_post:g}), after |u| reached {median_max_abs_u:.3g} (median; "
            "bounds ±{u_bound:g}).",
        ),
        Row(
            f"{claim}c",
            claim,
            CLAIM,
            f"{M}: heavily penalised GPC is better than loosely tuned",
            Q_HEAVY,
            f"{gp} over λ ∈ GPC_LAMBDAS × seeds; the best λ > Table 1's",
            "post-start-up IAE of GPC at the best λ = {lam:g} (inf if unstable)",
            "stable and <",
            "stable and < loosely tuned IAE_post (per seed)",
            PER_SEED_SOURCE,
            FRACTION,
            True,
            "Best λ = the λ > {lam_loose:g} of the sweep with the lowest median IAE_post "
            "(chosen on the same seeds); {n_pass}/{n} seeds stable and better than at "
            "λ = {lam_loose:g} ({n_stable} stable). The row rests on the loosely tuned loop's "
            "instability: it is unstable in {n_loose_unstable} of {n} seeds (IAE_post inf, "
            "which any stable loop beats); {loose_stable_note}.",
        ),
        Row(
            f"{claim}d",
            claim,
            CLAIM,
            f"{M}: but heavily penalised GPC is still unsatisfactory (worse than NLGPC)",
            Q_HEAVY,
            f"{gp} at the best λ and {nl}, paired by seed",
            "post-start-up IAE ratio GPC(λ = {lam:g}) / NLGPC (paired by seed)",
            ">",
            "> {threshold_value:g}",
            SIMILAR_SOURCE + " (a ratio above it is 'worse')",
            FRACTION,
            True,
            "{n_pass}/{n} seeds (median IAE_post GPC {median_iae_post_gpc:.3g}, NLGPC "
            "{median_iae_post:.3g}).",
        ),
        Row(
            f"{claim}e",
            claim,
            CLAIM,
            f"{M}: after much tuning of GPC an offset remains, visible at the end of the "
            "paper's 50-sample segments",
            Q_OFFSET,
            f"{gp}: λ sweep, then the GPC_VARIANTS at the best λ; the best of the grid",
            "post-start-up max |offset| of the best-tuned GPC ({best_tuning})",
            "stable and >",
            "stable and > {threshold_value:.3g}",
            NOISE_SOURCE,
            FRACTION,
            True,
            "Best of {n_grid} tunings by median IAE_post: {best_tuning}; {n_pass}/{n} seeds "
            "stable with an offset beyond the noise threshold (median {median:.3g} vs NLGPC "
            "{median_offset_nlgpc:.3g}; mean signed offset {median_mean_offset:.3g}). Median "
            "offset at the larger λ: {larger_lambda_offsets}.",
        ),
        *persist_rows(f"{claim}e", claim, m, gp, True, "its best tuning of the grid"),
        sign_row(f"{claim}f", claim, M, f"{nl} × seeds"),
        sign_row(f"{claim}g", claim, M, f"{gp}: the best-tuned GPC of {claim}e × seeds", "GPC"),
        # Beyond the paper: C2d/C3d and C2e/C3e again at the best of the GPC tuning map's
        # much wider search (read from its CSV, plan.map_best_settings), not counted: the
        # claims' own grid stays the paper's "much tuning"; these rows say whether a wider
        # search changes the verdict.
        Row(
            f"{claim}d-map",
            claim,
            CLAIM,
            f"{BEYOND} {m}: GPC at the tuning map's best tuning is still unsatisfactory "
            "(worse than NLGPC)",
            Q_HEAVY,
            f"{gp} at the tuning map's best (results/gpc_best_vs_nlgpc.csv) and {nl}, "
            "paired by seed",
            "post-start-up IAE ratio GPC({map_tuning}) / NLGPC (paired by seed)",
            ">",
            "> {threshold_value:g}",
            SIMILAR_SOURCE + " (a ratio above it is 'worse')",
            FRACTION,
            False,
            "{n_pass}/{n} seeds (median IAE_post GPC {median_iae_post_gpc:.3g}, NLGPC "
            "{median_iae_post:.3g}; {n_unstable_gpc} GPC seeds unstable).",
        ),
        Row(
            f"{claim}e-map",
            claim,
            CLAIM,
            f"{BEYOND} {m}: an offset remains at the tuning map's best GPC tuning, visible at "
            "the end of the paper's 50-sample segments",
            Q_OFFSET,
            f"{gp} at the tuning map's best (results/gpc_best_vs_nlgpc.csv) × seeds",
            "post-start-up max |offset| of GPC at {map_tuning}",
            "stable and >",
            "stable and > {threshold_value:.3g}",
            NOISE_SOURCE,
            FRACTION,
            False,
            "{n_pass}/{n} seeds stable with an offset beyond the noise threshold (median "
            "{median:.3g} vs NLGPC {median_offset_nlgpc:.3g}; mean signed offset "
            "{median_mean_offset:.3g}; {n_unstable_gpc} seeds unstable).",
        ),
        *persist_rows(f"{claim}e-map", claim, m, gp, False, "the tuning map's best"),
    )


ROWS: tuple[Row, ...] = (
    *hammerstein_rows("C2", "model 2", "fig3", "fig4"),
    *hammerstein_rows("C3", "model 3", "fig5", "fig6"),
)
