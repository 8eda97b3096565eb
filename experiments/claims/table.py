"""The claims table as data: every claim and sub-claim, what it needs and how it is judged.

In the spirit of the ambiguity ledger (:mod:`experiments.paper.ledger`), one entry per
row of ``results/claims.csv``: its id, the paper's statement and words, the
runs it needs, the metric, the comparison (a name in
:data:`experiments.claims.criteria.CRITERIA`), the threshold and where it comes
from, the verdict rule (:mod:`experiments.claims.verdict`), whether it counts
toward the claim's summary, and a reason template. The templates use only
fields computed from the runs (``{n_pass}``, ``{median_iae_post:.3g}`` …: the
evidence of :mod:`experiments.claims.evaluate`); a test formats every template
with the evidence of a small evaluation, so a field that is not computed fails.

Two kinds of row:

``claim``
    A statement of the paper, judged **reproduced / partly / not reproduced**.
    Rows whose statement starts with "Sensitivity:" test it under a switch of
    the ambiguity ledger; they keep that vocabulary but are not counted.
``finding``
    A property of this replication that the paper does not state (the sign of
    NLGPC's offset, the bias of its weight on x); judged in the findings'
    vocabulary (``finding: systematic`` …), never counted toward a claim.
"""

from __future__ import annotations

from dataclasses import dataclass

from nlgpc.noise import NOISE_K

from .thresholds import (
    CSTR_SETTLE_FRACTION,
    EXCURSION_RANGES,
    MORE_ACTIVE_RATIO,
    SIMILAR_FACTOR,
)
from .verdict import ALL_RUNS, FRACTION, SIGN_TEST, SIGN_TEST_P

SENSITIVITY = "Sensitivity:"
BEYOND = "Beyond the paper:"  # statements of uncounted rows that go past what the paper tested
CLAIM, FINDING, SUMMARY_KIND = "claim", "finding", "summary"

# Where the thresholds come from: a formula with its inputs, or a constant with its reason.
NOISE_SOURCE = (
    f"formula: {NOISE_K:g} standard errors of a 10-sample mean of the plant's open-loop output "
    "noise ξ/A, k·σ·sqrt(Σ h_k²) with h = (impulse response of 1/A) * box(10)/10; inputs: "
    "the plant's A and noise variance (offset_noise_threshold)"
)
SIMILAR_SOURCE = (
    f"constant {SIMILAR_FACTOR:g}: 'similar' = a ratio within a factor {SIMILAR_FACTOR:g} "
    "either way (symmetric on a log scale), a difference of less than a quarter"
)
ACTIVE_SOURCE = f"constant {MORE_ACTIVE_RATIO:g}: strictly more input movement than GPC"
EXCURSION_SOURCE = (
    f"constant {EXCURSION_RANGES:g}: leaving the setpoint range by more than the range itself "
    "(a 100 % overshoot), or the |y| > 100 envelope"
)
PER_SEED_SOURCE = "per seed: the same seed's IAE_post of GPC at Table 1's λ"
CSTR_SOURCE = (
    "formula: the 5 % band of the setpoint step (method §13 settling band) × |473 − 463| K; "
    f"constant {CSTR_SETTLE_FRACTION:g}: settled within that fraction of a setpoint segment"
)
SIGN_SOURCE = f"constant {SIGN_TEST_P:g}: the usual two-sided significance level"
CONCENTRATION_SOURCE = "constant 1: NLGPC's excess over GPC larger near the changes than between"


@dataclass(frozen=True)
class Row:
    """One row of the claims table (a sub-claim or a finding).

    Attributes
    ----------
    id, claim
        ``C2a`` and the claim it belongs to, ``C2``.
    kind
        ``claim`` (a statement of the paper) or ``finding`` (this replication's own).
    statement
        What is tested, in one sentence.
    quote
        The paper's words behind it ('' for a finding the paper does not state).
    runs
        The runs it needs (experiment presets and settings, over which seeds).
    metric
        The metric, as the ``metric`` column shows it.
    criterion
        The per-run comparison, a key of :data:`~experiments.claims.criteria.CRITERIA`
        (``"cstr"`` for C6's compound criterion, ``""`` for a sign test).
    threshold
        The ``threshold`` column, a template over the evidence (``{threshold_value:.3g}``).
    source
        Where the threshold's number comes from.
    rule
        The verdict rule (:mod:`experiments.claims.verdict`).
    counted
        Whether it counts toward its claim's summary verdict.
    reason
        The reason template, over computed fields only.
    untestable
        The reason template when no run meets the row's premise (``n = 0``, verdict
        "not testable"): which premise and why none meets it.
    """

    id: str
    claim: str
    kind: str
    statement: str
    quote: str
    runs: str
    metric: str
    criterion: str
    threshold: str
    source: str
    rule: str
    counted: bool
    reason: str
    untestable: str = "Not testable: no run to judge."


@dataclass(frozen=True)
class Claim:
    """A claim of the paper: id, statement, the paper's words, and a short form for tables."""

    id: str
    statement: str
    quote: str
    short: str = ""


Q_C1 = (
    "for a linear process model, the general form of NLGPC produces a response similar to "
    "that of the GPC. However, the NLGPC seems to be more active at the instant of setpoint "
    "change."
)
Q_GOOD = {
    "C2": "The NLGPC algorithm controls the nonlinear process model 2 very well as shown in "
    "Figure 3.",
    "C3": "the NLGPC showed good performance with both linear and nonlinear models.",
}
Q_LOOSE = (
    "Unacceptably, large process output occurs or sometimes the closed-loop system went "
    "unstable when the GPC was loosely tuned."
)
Q_HEAVY = (
    "Better, though still unsatisfactory, results were obtained when the GPC was heavily penalized."
)
Q_OFFSET = (
    "Even after much tuning of the GPC a persistent offset (due to the second-order input "
    "nonlinearity) was experienced which could not be properly eliminated by the integral "
    "action."
)
Q_C4 = (
    "It can be observed that good control was obtained, thus showing the extended ability of "
    "the NLGPC algorithm to control bilinear systems as well."
)
Q_C5 = (
    "hence confirming that the NLGPC has no steady-state errors irrespective of any presence "
    "of modeling errors."
)
Q_C6 = (
    "From Figure 8 it can be seen that the NLGPC controls the CSTR temperature very well, "
    "while using a simple Hammerstein model for parameter estimation."
)
Q_C7 = (
    "In developing this algorithm, the process dynamics are not restricted to a particular "
    "order, as is the case with the current nonlinear adaptive algorithms."
)

CLAIMS_TABLE: tuple[Claim, ...] = (
    Claim(
        "C1",
        "Model 1 (linear): NLGPC and GPC give similar responses; NLGPC more active at "
        "setpoint changes",
        Q_C1,
        "NLGPC ≈ GPC on a linear plant; NLGPC more active at changes",
    ),
    Claim(
        "C2",
        "Model 2: NLGPC controls well; GPC does not (large outputs or instability loosely "
        "tuned, better but unsatisfactory heavily penalised, a persistent offset after much "
        "tuning)",
        f"{Q_GOOD['C2']} … {Q_LOOSE} {Q_HEAVY} {Q_OFFSET}",
        "model 2: NLGPC good; GPC large/unstable, then an offset",
    ),
    Claim(
        "C3",
        "Model 3: as C2",
        "It is clear that GPC was unable to control the nonlinear processes well (models 2 "
        "and 3), whereas the NLGPC showed good performance with both linear and nonlinear "
        "models.",
        "model 3: as C2",
    ),
    Claim(
        "C4", "Model 4 (bilinear): NLGPC gives good control", Q_C4, "model 4 (bilinear): NLGPC good"
    ),
    Claim(
        "C5",
        "NLGPC has no steady-state error whatever the modelling error (§3.1.2)",
        Q_C5,
        "no steady-state error whatever the model error",
    ),
    Claim(
        "C6",
        "CSTR: NLGPC controls To well with a simple Hammerstein model, Fi within its bounds",
        Q_C6,
        "CSTR: To well controlled, Fi in bounds",
    ),
    Claim(
        "C7",
        "The algorithm is not restricted to a particular order of dynamics or nonlinearity",
        Q_C7,
        "any order of dynamics or nonlinearity",
    ),
)
CLAIM_IDS = tuple(c.id for c in CLAIMS_TABLE)

_SIGN_REASON = (
    "{n_negative} of {n} stable seeds have y above w on average (sign test p = {p:.2g}); "
    "{n_x_clipped} of them had x clipped at least once (median {median_x_clips:.3g} x clips)."
)
_GPC_SIGN_REASON = (
    "{n_negative} of {n} stable seeds have y above w on average, {n_positive} below (sign test "
    "p = {p:.2g}); GPC at {tuning}."
)
_UNTESTABLE_STABLE = (
    "Not testable: the claim is about a stable closed loop (the paper's argument starts "
    "“for a stable closed loop”) and none of the {n_runs} runs is stable."
)
_OFFSET_REASON = (
    "{n_pass}/{n} seeds stable and within {threshold_value:.3g} ({unstable_note}; median "
    "IAE_post {median_iae_post:.3g})."
)


def _sign_row(rid: str, claim: str, label: str, runs: str, controller: str = "NLGPC") -> Row:
    """A sign-test finding: the post-start-up offset of ``controller`` has a systematic sign.

    The same test for both controllers (method §11.1): NLGPC at Table 1, GPC at the
    tuning its claim's offset row judges.
    """
    gpc = controller == "GPC"
    return Row(
        id=rid,
        claim=claim,
        kind=FINDING,
        statement=f"{label}: {controller}'s post-start-up offset has a systematic sign across "
        "seeds" + (" ({tuning})" if gpc else ""),
        quote="",
        runs=runs,
        metric="mean signed post-start-up offset w − y per stable seed",
        criterion="",
        threshold="sign test p < {threshold_value:g}",
        source=SIGN_SOURCE,
        rule=SIGN_TEST,
        counted=False,
        reason=_GPC_SIGN_REASON if gpc else _SIGN_REASON,
        untestable="Not testable: no stable seed whose offset has a sign.",
    )


def _hammerstein_rows(claim: str, m: str, nl: str, gp: str) -> tuple[Row, ...]:
    M = m.capitalize()
    return (
        Row(
            f"{claim}a",
            claim,
            CLAIM,
            f"{M}: NLGPC controls well",
            Q_GOOD[claim],
            f"{nl} × seeds",
            "post-start-up max |offset| (inf if unstable)",
            "stable and <=",
            "stable and <= {threshold_value:.3g}",
            NOISE_SOURCE,
            FRACTION,
            True,
            _OFFSET_REASON,
        ),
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
            "λ = {lam_loose:g} ({n_stable} stable).",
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
            f"{M}: a persistent offset remains after much tuning of GPC",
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
        _sign_row(f"{claim}f", claim, M, f"{nl} × seeds"),
        _sign_row(f"{claim}g", claim, M, f"{gp}: the best-tuned GPC of {claim}e × seeds", "GPC"),
        # Beyond the paper: C2d/C3d and C2e/C3e again at the best of the GPC tuning map's
        # much wider search (plan.MAP_BEST_GPC), not counted: the claims' own grid stays the
        # paper's "much tuning"; these rows say whether a wider search changes the verdict.
        Row(
            f"{claim}d-map",
            claim,
            CLAIM,
            f"{BEYOND} {m}: GPC at the tuning map's best tuning is still unsatisfactory "
            "(worse than NLGPC)",
            Q_HEAVY,
            f"{gp} at plan.MAP_BEST_GPC (the best of results/gpc_tuning_map.csv) and {nl}, "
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
            f"{BEYOND} {m}: a persistent offset remains at the tuning map's best GPC tuning",
            Q_OFFSET,
            f"{gp} at plan.MAP_BEST_GPC (the best of results/gpc_tuning_map.csv) × seeds",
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
    )


def _disturbance_rows() -> tuple[Row, ...]:
    """C5 beyond model error: per disturbance scenario and model, NLGPC's row and GPC's
    (the same test for both controllers; neither counted). See
    :mod:`experiments.claims.disturbance`."""
    from ..studies.disturbances import SCENARIOS
    from .disturbance import gpc_label, model_label, row_id

    out = []
    for sc in SCENARIOS:
        what = sc.claim.split(":", 1)[1].strip().removeprefix("NLGPC ").removesuffix(" (CSTR)")
        for model in sc.models:
            for ctl in ("nlgpc", "gpc"):
                who = "NLGPC" if ctl == "nlgpc" else f"GPC ({gpc_label(model)})"
                out.append(
                    Row(
                        row_id(sc, model, ctl),
                        "C5",
                        CLAIM,
                        f"{BEYOND} {model_label(model)}: {who} {what}",
                        Q_C5,
                        f"{' '.join(sc.overrides)} and without it, {sc.samples} samples × seeds",
                        "max over the segments from sample {after:g} of |offset|{beyond_floor} "
                        f"({' '.join(sc.overrides)}; inf if unstable)",
                        "stable and <=",
                        "stable and <= {threshold_value:.3g}",
                        NOISE_SOURCE + "; the floor: the plant's steady-state map after the "
                        "disturbance over the inputs in bounds (X4, method §11.1)",
                        FRACTION,
                        False,
                        "{n_pass}/{n} runs stable and within {threshold_value:.3g}{floor_note} "
                        "after the disturbance ({n_left_out} seed(s) unstable without it left "
                        "out; median |offset| {median_raw:.3g}); {other} median "
                        "{median_other:.3g}.",
                        "Not testable: every seed is unstable without the disturbance, so none "
                        "says anything about it.",
                    )
                )
    return tuple(out)


ROWS: tuple[Row, ...] = (
    Row(
        "C1a",
        "C1",
        CLAIM,
        "Model 1: NLGPC (fig 1) and GPC (fig 2) give similar responses",
        Q_C1,
        "fig1, fig2 × seeds, paired by seed",
        "post-start-up IAE ratio NLGPC/GPC (paired by seed)",
        "within a factor",
        "in [{band_lo:.2f}, {band_hi:.2f}]",
        SIMILAR_SOURCE,
        FRACTION,
        True,
        "{n_pass}/{n} seeds within the band (median IAE_post NLGPC {median_iae_post:.3g}, "
        "GPC {median_iae_post_gpc:.3g}; whole-run IAE ratio {median_iae_ratio:.3g}"
        "{saturated_note}).",
    ),
    Row(
        "C1b",
        "C1",
        CLAIM,
        "Model 1: NLGPC is more active at setpoint changes",
        Q_C1,
        "fig1, fig2 × seeds, paired by seed",
        "mean |Δu| per sample in [c−N2, c+N2) around changes, ratio NLGPC/GPC",
        ">",
        "> {threshold_value:g}",
        ACTIVE_SOURCE,
        FRACTION,
        True,
        "{n_pass}/{n} seeds. Away from the changes the ratio is {median_act_between:.3g} "
        "(whole-run Σ|Δu| ratio {median_tv_ratio:.3g}); B1's zero at {b1_zero:.3g}.",
    ),
    Row(
        "C1c",
        "C1",
        CLAIM,
        f"{SENSITIVITY} C1a without noise (plant.noise_var=0)",
        Q_C1,
        "fig1, fig2 noise-free, first seed",
        "post-start-up IAE ratio NLGPC/GPC, noise-free",
        "within a factor",
        "in [{band_lo:.2f}, {band_hi:.2f}]",
        SIMILAR_SOURCE,
        FRACTION,
        False,
        "Noise-free ratio {median:.3g} ({n_pass}/{n} within the band), against C1a's median "
        "{median_ratio_noisy:.3g} with the paper's noise.",
    ),
    Row(
        "C1d",
        "C1",
        CLAIM,
        "Model 1: NLGPC's extra activity is concentrated at the setpoint changes",
        Q_C1,
        "fig1, fig2 × seeds, paired by seed",
        "(NLGPC/GPC activity ratio near changes) / (the same ratio between changes)",
        ">",
        "> {threshold_value:g}",
        CONCENTRATION_SOURCE,
        FRACTION,
        True,
        "{n_pass}/{n} seeds (median ratio near changes {median_act_change:.3g}, between "
        "{median_act_between:.3g}).",
    ),
    *_hammerstein_rows("C2", "model 2", "fig3", "fig4"),
    *_hammerstein_rows("C3", "model 3", "fig5", "fig6"),
    Row(
        "C4a",
        "C4",
        CLAIM,
        "Model 4 (bilinear): NLGPC gives good control",
        Q_C4,
        "fig7 × seeds",
        "post-start-up max |offset| (inf if unstable)",
        "stable and <=",
        "stable and <= {threshold_value:.3g}",
        NOISE_SOURCE,
        FRACTION,
        True,
        _OFFSET_REASON + " GPC (no figure in the paper, model4_gpc) is unstable in "
        "{n_unstable_gpc}/{n_gpc} seeds at Table 1's λ; at the best λ = {lam_gpc:g} of its "
        "sweep {n_stable_gpc_best}/{n_gpc} are stable, median IAE_post "
        "{median_iae_post_gpc_best:.3g}.",
    ),
    _sign_row("C4b", "C4", "Model 4", "fig7 × seeds"),
    _sign_row("C4c", "C4", "Model 4", "model4_gpc at the best λ of its sweep × seeds", "GPC"),
    *(
        Row(
            f"C5{letter}",
            "C5",
            CLAIM,
            "No steady-state error whatever the modelling error: {case_text}",
            Q_C5,
            "the mismatch case × seeds; noise-free, first seed",
            "post-start-up max |offset|, stable runs only",
            "<=",
            "<= {threshold_value:.3g}",
            NOISE_SOURCE + "; the paper's argument assumes a stable loop, so n counts "
            "the stable seeds",
            FRACTION,
            True,
            "{n_pass}/{n} stable seeds within it ({n_unstable} of {n_runs} unstable). "
            "Noise-free the same mismatch: {noise_free_offset} (median {median_x_clips:.3g} "
            "x clips).",
            _UNTESTABLE_STABLE + " Noise-free the same mismatch: {noise_free_offset}.",
        )
        for letter in "abcde"
    ),
    Row(
        "C5λ",
        "C5",
        FINDING,
        "With a perfect model, NLGPC's steady-state error from its weight on x stays below "
        "the paper's noise for every λ swept (model 1, true parameters, noise-free)",
        "",
        "fig1, fixed estimator, noise-free, λ ∈ NLGPC_LAMBDAS, first seed",
        "post-start-up max |offset| over λ ∈ {lambdas}",
        "<=",
        "<= {threshold_value:.3g} (model 1's noise threshold at the paper's noise)",
        NOISE_SOURCE + " at the paper's noise variance",
        ALL_RUNS,
        False,
        "Measured {measured} vs predicted w·κ/(1+κ), κ = λA(1)/Σ_i s_i: {predicted} "
        "({monotone} with λ); {n_pass}/{n} λ values below {threshold_value:.3g}.",
    ),
    *_disturbance_rows(),
    *(
        Row(
            rid,
            "C6",
            CLAIM,
            statement,
            Q_C6,
            runs,
            "post-start-up max |offset|, K",
            "cstr",
            "stable, Fi in bounds, <= {threshold_value:.3g} K, settling <= {settle_max:g} samples",
            CSTR_SOURCE,
            FRACTION,
            counted,
            reason,
        )
        for rid, statement, runs, counted, reason in (
            (
                "C6a",
                "CSTR: NLGPC controls To well with Fi within its bounds (deterministic "
                "default, no noise)",
                "fig8 (noise-free: one run stands for every seed)",
                True,
                "{n_pass}/{n} runs pass (settling {median_settling:.3g} samples, IAE_post "
                "{median_iae_post:.3g} K·samples); Fi in bounds in {n_in_bounds}/{n}, on a "
                "bound {median_sat_pct:.3g} % of the samples; {median_skips:.3g} dead-zone "
                "skips ({median_skips_at_bound:.3g} with Fi on a bound), {median_x_clips:.3g} "
                "x clips.",
            ),
            (
                "C6b",
                "CSTR: as C6a with measurement noise σ = {noise_std:g} K (A18 switch)",
                "fig8 with plant.noise_std × seeds",
                True,
                "{n_pass}/{n} runs pass (median settling {median_settling:.3g} samples, "
                "IAE_post {median_iae_post:.3g} K·samples); Fi in bounds in {n_in_bounds}/{n}, "
                "on a bound {median_sat_pct:.3g} % of the samples (median); "
                "{median_skips:.3g} dead-zone skips ({median_skips_at_bound:.3g} with Fi on "
                "a bound).",
            ),
            (
                "C6c",
                f"{SENSITIVITY} C6b with the dead zone off (A8, δ = 0)",
                "fig8 with plant.noise_std and estimator.dead_zone=0 × seeds",
                False,
                "{n_pass}/{n} runs pass (median settling {median_settling:.3g} samples, "
                "IAE_post {median_iae_post:.3g} K·samples).",
            ),
            (
                "C6d",
                f"{SENSITIVITY} C6a over the sampling interval Ts ∈ {{ts_grid}} min (A11)",
                "fig8 over plant.Ts_min (RK4 sub-step kept), first seed",
                False,
                "{n_pass}/{n} intervals pass (failing: {failures}).",
            ),
            (
                "C6e",
                f"{SENSITIVITY} C6a over the dead zone δ ∈ {{dz_grid}} (A8)",
                "fig8 over estimator.dead_zone, first seed",
                False,
                "{n_pass}/{n} pass (failing: {failures}); skipped updates with Fi on a bound: "
                "{skips_by_dead_zone}.",
            ),
        )
    ),
    *(
        Row(
            f"C7{letter}",
            "C7",
            CLAIM,
            "Not restricted to an order or nonlinearity: {case_text}",
            Q_C7,
            "the new plant × seeds (controller structure = the plant's)",
            "post-start-up max |offset| (inf if unstable)",
            "stable and <=",
            "stable and <= {threshold_value:.3g}",
            NOISE_SOURCE,
            FRACTION,
            True,
            _OFFSET_REASON[:-2] + ", max |u| {median_max_abs_u:.3g}).",
        )
        for letter in "abcde"
    ),
)

ROW_IDS = tuple(r.id for r in ROWS)


def rows_of(claim: str) -> tuple[Row, ...]:
    """The rows of claim ``claim``, in table order."""
    return tuple(r for r in ROWS if r.claim == claim)


def row(rid: str) -> Row:
    """The row with id ``rid``."""
    for r in ROWS:
        if r.id == rid:
            return r
    raise KeyError(f"{rid}: not a row of the claims table")
