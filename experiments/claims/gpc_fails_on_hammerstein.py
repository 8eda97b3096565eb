"""C2 and C3, the Hammerstein models 2 and 3: NLGPC controls well; GPC does not (loosely tuned,
heavily penalised and after much tuning); the re-reads at the tuning map's best tuning. Their
rows, and the evidence (with the GPC λ sweep and its best λ, which C4 uses too)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from nlgpc.noise import OFFSET_FLOOR

from ..app.schemas import GPCConfig, HammersteinConfig, RLSConfig
from .analysis import level_offsets, window_noise
from .evidence import (
    Evaluated,
    Frames,
    Judge,
    all_deterministic,
    cols,
    constant,
    g,
    level_ratios,
    med,
    offset_evidence,
    ratio_noise,
    sign_evidence,
    stable,
)
from .keys import RunKey
from .plan import (
    GPC_LAMBDAS,
    GPC_SWEEPS,
    GPC_VARIANTS,
    HAMMERSTEIN_PAIRS,
    MAP_GROUP,
    PERSIST_GROUP,
    PERSIST_PERIOD,
    PERSIST_SAMPLES,
    gpc_key,
    map_best_key,
    map_best_settings,
    map_key_of,
    persist_key,
    persist_keys,
    variant_keys,
)
from .power import OFFSET_ABOVE, Noise
from .rows import Evidence, quantile
from .spec import (
    BEYOND,
    EXCURSION_SOURCE,
    NOISE_SOURCE,
    PER_SEED_SOURCE,
    SENSITIVITY,
    SIMILAR_SOURCE,
    Claim,
    Row,
    Scope,
    offset_row,
    sign_row,
)
from .thresholds import EXCURSION_RANGES, SIMILAR_FACTOR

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
            f"{lead}{M}: the offset of GPC at {where} persists: still beyond the noise "
            f"threshold at the end of {PERSIST_PERIOD}-sample segments",
            Q_OFFSET,
            f"{gp} at {where}, period={PERSIST_PERIOD}, samples={PERSIST_SAMPLES} × seeds",
            f"post-start-up max |offset| with {PERSIST_PERIOD}-sample segments",
            "stable and >",
            "stable and > {threshold_value:.3g}",
            PERSIST_SOURCE,
            "{n_pass}/{n} seeds stable with an offset beyond the noise threshold at the end of "
            "{period}-sample segments (median {median:.3g}; with the paper's 50-sample segments "
            "{median_visible:.3g}; mean signed offset {median_mean_offset:.3g}). Noise-free the "
            "largest offset is {nf_short} at 50-sample segments and {nf_long} at {period}.",
            counted=counted,
        ),
        Row(
            f"{rid}-persists-nf",
            claim,
            f"{SENSITIVITY} {rid}-persists without noise (plant.noise_var=0): an offset beyond "
            f"1 % of the setpoint span at the end of {PERSIST_PERIOD}-sample segments",
            Q_OFFSET,
            f"{gp} at {where}, period={PERSIST_PERIOD}, noise-free, first seed",
            f"post-start-up max |offset| with {PERSIST_PERIOD}-sample segments, noise-free",
            "stable and >",
            "stable and > {threshold_value:.3g}",
            FLOOR_SOURCE,
            "Noise-free largest offset {nf_long} at {period}-sample segments against "
            "{floor:.3g} (at the paper's 50-sample segments {nf_short}): {n_pass}/{n}.",
            counted=False,
        ),
    )


def hammerstein_rows(claim: str, m: str, nl: str, gp: str) -> tuple[Row, ...]:
    M = m.capitalize()
    return (
        offset_row(f"{claim}a", claim, f"{M}: NLGPC controls well", Q_GOOD[claim], f"{nl} × seeds"),
        Row(
            f"{claim}b",
            claim,
            f"{M}: loosely tuned GPC (Table 1, λ = {{lam_loose:g}}) gives large outputs or "
            "instability",
            Q_LOOSE,
            f"{gp} at Table 1's λ × seeds",
            "post-start-up excursion beyond the setpoint range, in ranges (inf if unstable)",
            "unstable or >",
            "unstable or > {threshold_value:g}",
            EXCURSION_SOURCE,
            "{n_pass}/{n} seeds (GPC orders: {orders}, A15): {n_unstable} unstable, leaving "
            "the envelope at sample {median_unstable_at} (median; the first setpoint change "
            "is at sample {t_post:g}), after |u| reached {median_max_abs_u:.3g} (median; "
            "bounds ±{u_bound:g}).",
        ),
        Row(
            f"{claim}c",
            claim,
            f"{M}: heavily penalised GPC is better than loosely tuned",
            Q_HEAVY,
            f"{gp} over λ ∈ GPC_LAMBDAS × seeds; the best λ > Table 1's",
            "post-start-up IAE of GPC at the best λ = {lam:g} (inf if unstable)",
            "stable and <",
            "stable and < loosely tuned IAE_post (per seed)",
            PER_SEED_SOURCE,
            "Best λ = the λ > {lam_loose:g} of the sweep with the lowest median IAE_post "
            "(chosen on the same seeds); {n_pass}/{n} seeds stable and better than at "
            "λ = {lam_loose:g} ({n_stable} stable). The row rests on the loosely tuned loop's "
            "instability: it is unstable in {n_loose_unstable} of {n} seeds (IAE_post inf, "
            "which any stable loop beats); {loose_stable_note}.",
        ),
        Row(
            f"{claim}d",
            claim,
            f"{M}: but heavily penalised GPC is still unsatisfactory (worse than NLGPC)",
            Q_HEAVY,
            f"{gp} at the best λ and {nl}, paired by seed",
            "post-start-up IAE ratio GPC(λ = {lam:g}) / NLGPC (paired by seed)",
            ">",
            "> {threshold_value:g}",
            SIMILAR_SOURCE + " (a ratio above it is 'worse')",
            "{n_pass}/{n} seeds (median IAE_post GPC {median_iae_post_gpc:.3g}, NLGPC "
            "{median_iae_post:.3g}).",
        ),
        Row(
            f"{claim}e",
            claim,
            f"{M}: after much tuning of GPC an offset remains, visible at the end of the "
            "paper's 50-sample segments",
            Q_OFFSET,
            f"{gp}: λ sweep, then the GPC_VARIANTS at the best λ; the best of the grid",
            "post-start-up max |offset| of the best-tuned GPC ({best_tuning})",
            "stable and >",
            "stable and > {threshold_value:.3g}",
            NOISE_SOURCE,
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
            f"{BEYOND} {m}: GPC at the tuning map's best tuning is still unsatisfactory "
            "(worse than NLGPC)",
            Q_HEAVY,
            f"{gp} at the tuning map's best (results/gpc_best_vs_nlgpc.csv) and {nl}, "
            "paired by seed",
            "post-start-up IAE ratio GPC({map_tuning}) / NLGPC (paired by seed)",
            ">",
            "> {threshold_value:g}",
            SIMILAR_SOURCE + " (a ratio above it is 'worse')",
            "{n_pass}/{n} seeds (median IAE_post GPC {median_iae_post_gpc:.3g}, NLGPC "
            "{median_iae_post:.3g}; {n_unstable_gpc} GPC seeds unstable).",
            counted=False,
        ),
        Row(
            f"{claim}e-map",
            claim,
            f"{BEYOND} {m}: an offset remains at the tuning map's best GPC tuning, visible at "
            "the end of the paper's 50-sample segments",
            Q_OFFSET,
            f"{gp} at the tuning map's best (results/gpc_best_vs_nlgpc.csv) × seeds",
            "post-start-up max |offset| of GPC at {map_tuning}",
            "stable and >",
            "stable and > {threshold_value:.3g}",
            NOISE_SOURCE,
            "{n_pass}/{n} seeds stable with an offset beyond the noise threshold (median "
            "{median:.3g} vs NLGPC {median_offset_nlgpc:.3g}; mean signed offset "
            "{median_mean_offset:.3g}; {n_unstable_gpc} seeds unstable).",
            counted=False,
        ),
        *persist_rows(f"{claim}e-map", claim, m, gp, False, "the tuning map's best"),
    )


ROWS: tuple[Row, ...] = (
    *hammerstein_rows("C2", "model 2", "fig3", "fig4"),
    *hammerstein_rows("C3", "model 3", "fig5", "fig6"),
)


def best_key(frames: Frames, keys: Sequence[RunKey]) -> RunKey:
    """The key with the lowest median post-start-up IAE (unstable = inf); ties: the first."""
    meds = [med(frames[k]["iae_post"]) for k in keys]
    return keys[int(np.argmin(meds))]


def best_lambda(frames: Frames, gp: str) -> float:
    """Best λ among the heavily penalised ones (above Table 1's), by median post-start-up IAE."""
    heavy = [lam for lam in GPC_LAMBDAS if lam > GPC_LAMBDAS[0]]
    keys = [gpc_key(gp, lam) for lam in heavy]
    return heavy[keys.index(best_key(frames, keys))]


def best_lambda_of_summary(summary: pd.DataFrame, plant: str) -> float:
    """:func:`best_lambda` read back from ``sweeps/gpc_tuning_summary.csv`` for ``plant``.

    The λ > Table 1's at the default forgetting and orders with the lowest
    median post-start-up IAE (the first of a tie, in λ order), as the claims chose it.
    """
    df = summary[
        (summary["plant"] == plant)
        & (summary["forgetting"] == RLSConfig.forgetting)
        & (summary["orders"] == GPCConfig.orders)
        & (summary["lam"] > GPC_LAMBDAS[0])
    ].sort_values("lam")
    if df.empty:
        raise KeyError(f"{plant}: no GPC λ sweep in the summary")
    return float(df["lam"].iloc[int(np.argmin(df["median_iae_post"].to_numpy()))])


def tuning_grid(claim: str, frames: Frames) -> list[RunKey]:
    """The "much tuning" grid of ``claim`` (C2, C3): the λ sweep, then the variants at the
    best λ."""
    gp = HAMMERSTEIN_PAIRS[claim][2]
    lam = best_lambda(frames, gp)
    return [gpc_key(gp, x) for x in GPC_LAMBDAS] + [gpc_key(gp, lam, v) for v in GPC_VARIANTS]


def best_tuned_key(frames: Frames, claim: str) -> RunKey:
    """The best-tuned GPC of ``claim``'s grid (:func:`tuning_grid`), by median IAE_post."""
    return best_key(frames, tuning_grid(claim, frames))


def persist_evidence(
    claim: str, f: Frames, key: RunKey, nl: pd.DataFrame, j: Judge, facts: dict[str, Any]
) -> dict[str, Evidence]:
    """C2e-persists (noisy) and C2e-persists-nf (noise-free) for GPC run ``key``: its
    offset at the end of :data:`PERSIST_PERIOD`-sample segments (``-map`` in ``claim``:
    the tuning map's best)."""
    long, nf = f[persist_key(key)], f[persist_key(key, noise_free=True)]
    short_nf = f[persist_key(key, noise_free=True, long=False)]
    nf_off, short_off = j.offsets(nf), j.offsets(short_nf)
    span = float(constant(nf, "setpoint_span"))
    floor = OFFSET_FLOOR * span
    more = {
        **facts,
        "period": PERSIST_PERIOD,
        "samples": PERSIST_SAMPLES,
        "nf_long": g(med(nf_off)),
        "nf_short": g(med(short_off)),
        "floor": floor,
    }
    noisy = gpc_offset_evidence(long, nl, j, more)
    det = all_deterministic(nf)
    return {
        f"{claim}-persists": noisy,
        f"{claim}-persists-nf": Evidence(
            nf_off,
            stable(nf),
            floor,
            floor,
            more,
            deterministic=det,
            noise=Noise(OFFSET_ABOVE, 0.0 if det else window_noise(nf, j.analysis)),
            levels=level_offsets(nf, j.analysis),
        ),
    }


def tuning_label(key: RunKey) -> str:
    """``lam=1, forgetting=0.98`` for a GPC key (the settings' last name parts)."""
    return ", ".join(
        f"{k.rpartition('.')[2]}={format(v, 'g') if isinstance(v, float) else v}"
        for k, v in key.settings
    )


def map_evidence(claim: str, f: Frames, nl: pd.DataFrame, j: Judge) -> dict[str, Evidence]:
    """C2d-map, C2e-map (C3 alike): GPC at the tuning map's best tuning against NLGPC."""
    key = map_key_of(f, claim)
    gpc = f[key]
    facts: dict[str, Any] = {
        "map_tuning": tuning_label(key),
        "n_unstable_gpc": int((~stable(gpc)).sum()),
    }
    return {
        f"{claim}d-map": worse_evidence(gpc, nl, facts),
        f"{claim}e-map": gpc_offset_evidence(gpc, nl, j, facts),
    }


def worse_evidence(gpc: pd.DataFrame, nl: pd.DataFrame, facts: dict[str, Any]) -> Evidence:
    """C2d and alike: GPC's IAE_post over NLGPC's, paired by seed, above the 'similar' band."""
    ratio = gpc["iae_post"].to_numpy() / nl["iae_post"].to_numpy()
    det = all_deterministic(gpc, nl)
    return Evidence(
        ratio,
        np.full(len(nl), True),
        SIMILAR_FACTOR,
        SIMILAR_FACTOR,
        {
            **facts,
            "median_iae_post_gpc": med(gpc["iae_post"]),
            "median_iae_post": med(nl["iae_post"]),
        },
        deterministic=det,
        noise=ratio_noise(ratio, det),
        levels=level_ratios(gpc, nl),
    )


def gpc_offset_evidence(
    gpc: pd.DataFrame, nl: pd.DataFrame, j: Judge, facts: dict[str, Any]
) -> Evidence:
    """C2e and alike: GPC's post-start-up offset, stable seeds, beyond the noise threshold
    (the same threshold and window as NLGPC's offset rows)."""
    tau = j.tau(gpc)
    return Evidence(
        j.offsets(gpc),
        stable(gpc),
        tau,
        tau,
        {
            **facts,
            "median_offset_nlgpc": med(j.offsets(nl)),
            "median_mean_offset": med(j.means(gpc)),
        },
        deterministic=all_deterministic(gpc),
        noise=j.noise(gpc, above=True),
        levels=level_offsets(gpc, j.analysis),
    )


def _loose_stable_note(heavy: pd.DataFrame, loose: pd.DataFrame) -> str:
    """C2c's test where the loosely tuned loop is stable: 'k of m seeds …', or that none is."""
    st = stable(loose)
    if not st.any():
        return "no seed has a stable loosely tuned loop to compare IAEs with"
    better = stable(heavy)[st] & (
        heavy["iae_post"].to_numpy()[st] < loose["iae_post"].to_numpy()[st]
    )
    return f"where it is stable, {int(better.sum())} of {int(st.sum())} seeds are better"


def c23(claim: str, f: Frames, j: Judge) -> Evaluated:
    plant, nl_exp, gp = HAMMERSTEIN_PAIRS[claim]
    nl = f[RunKey(nl_exp)]
    lam0 = GPC_LAMBDAS[0]
    loose = f[gpc_key(gp, lam0)]
    lam = best_lambda(f, gp)
    heavy = f[gpc_key(gp, lam)]
    grid = tuning_grid(claim, f)
    best = best_key(f, grid)
    tuned = f[best]
    t_unst = loose.loc[~stable(loose), "unstable_at"]
    larger = ", ".join(
        f"λ = {x:g}: {g(med(j.offsets(f[gpc_key(gp, x)])))}" for x in GPC_LAMBDAS if x > lam
    )
    ev = {
        f"{claim}a": offset_evidence(nl, j),
        f"{claim}b": Evidence(
            loose["excursion_post"].to_numpy(),
            stable(loose),
            EXCURSION_RANGES,
            EXCURSION_RANGES,
            {
                "lam_loose": lam0,
                "orders": constant(loose, "orders"),
                "n_unstable": int((~stable(loose)).sum()),
                "median_unstable_at": g(med(t_unst)) if len(t_unst) else "-",
                "t_post": float(constant(loose, "t_post")),
                "median_max_abs_u": med(loose["max_abs_u"]),
                "u_bound": max(abs(b) for b in HammersteinConfig().u_bounds),
            },
            deterministic=all_deterministic(loose),
        ),
        f"{claim}c": Evidence(
            heavy["iae_post"].to_numpy(),
            stable(heavy),
            loose["iae_post"].to_numpy(),
            math.nan,
            {
                "lam": lam,
                "lam_loose": lam0,
                "n_stable": int(stable(heavy).sum()),
                "n_loose_unstable": int((~stable(loose)).sum()),
                "loose_stable_note": _loose_stable_note(heavy, loose),
            },
            deterministic=all_deterministic(heavy, loose),
        ),
        f"{claim}d": worse_evidence(heavy, nl, {"lam": lam}),
        f"{claim}e": gpc_offset_evidence(
            tuned,
            nl,
            j,
            {
                "best_tuning": tuning_label(best),
                "n_grid": len(grid),
                "larger_lambda_offsets": larger or "no larger λ",
            },
        ),
        f"{claim}f": sign_evidence(nl, j),
        f"{claim}g": sign_evidence(tuned, j, tuning=tuning_label(best)),
    }
    ev.update(map_evidence(claim, f, nl, j))
    visible = {"median_visible": med(j.offsets(tuned)), "best_tuning": tuning_label(best)}
    ev.update(persist_evidence(f"{claim}e", f, best, nl, j, visible))
    mkey = map_key_of(f, claim)
    visible_map = {"median_visible": med(j.offsets(f[mkey])), "map_tuning": tuning_label(mkey)}
    ev.update(persist_evidence(f"{claim}e-map", f, mkey, nl, j, visible_map))
    per_seed = pd.concat(
        [
            cols(nl).assign(controller="nlgpc", tuning="Table 1"),
            cols(loose).assign(controller="gpc", tuning=f"lam={lam0:g}"),
            cols(heavy).assign(controller="gpc", tuning=f"lam={lam:g} (best λ)"),
            cols(tuned).assign(controller="gpc", tuning=f"{tuning_label(best)} (best tuned)"),
            cols(f[mkey]).assign(controller="gpc", tuning=f"{tuning_label(mkey)} (tuning map)"),
            cols(f[persist_key(best)]).assign(
                controller="gpc",
                tuning=f"{tuning_label(best)} (best tuned, period={PERSIST_PERIOD})",
            ),
        ],
        ignore_index=True,
    )
    return ev, {f"{claim.lower()}_{plant}": per_seed}


def gpc_sweep(f: Frames, claims: Sequence[str]) -> dict[str, pd.DataFrame]:
    """Every GPC tuning run of C2/C3 (per seed) and its summary by grid point."""
    parts = []
    for c, (plant, gp) in GPC_SWEEPS.items():
        if c not in claims:
            continue
        for key in [
            k
            for k in f
            if k.experiment == gp and not k.group and k.get("controller.lam") is not None
        ]:
            parts.append(cols(f[key], ("lam", "forgetting", "orders")).assign(plant=plant))
    if not parts:
        return {}
    per_seed = pd.concat(parts, ignore_index=True)
    front = ["plant", "lam", "forgetting", "orders"]
    per_seed = per_seed[front + [c for c in per_seed.columns if c not in front]]
    summary = (
        per_seed.groupby(front)  # sorted by the grid point
        .agg(
            n=("seed", "size"),
            stable_frac=("unstable", lambda s: float((s == 0).mean())),
            median_unstable_at=("unstable_at", lambda s: med(s[s >= 0]) if (s >= 0).any() else -1),
            median_iae_post=("iae_post", med),
            q10_iae_post=("iae_post", lambda s: quantile(list(s), 0.1)),
            q90_iae_post=("iae_post", lambda s: quantile(list(s), 0.9)),
            median_offset_post=("offset_post", med),
            median_excursion_post=("excursion_post", med),
            median_max_abs_y=("max_abs_y", med),
        )
        .reset_index()
    )
    return {"gpc_lambda": per_seed, "gpc_tuning_summary": summary}


def keys_of(claim: str, scope: Scope) -> list[RunKey]:
    """Every run of ``claim`` (C2, C3) before its best GPC λ is known: NLGPC, GPC over
    :data:`GPC_LAMBDAS` and GPC at the tuning map's best tuning (read from
    ``scope.results_dir``, :func:`~experiments.claims.plan.map_best_settings`)."""
    _, nl, gp = HAMMERSTEIN_PAIRS[claim]
    map_best = map_best_settings((claim,), scope.results_dir)[claim]
    return [RunKey(nl), *(gpc_key(gp, lam) for lam in GPC_LAMBDAS), map_best_key(claim, map_best)]


def later_of(claim: str) -> tuple[Callable[[Frames], list[RunKey]], ...]:
    """``claim``'s later stages: the "much tuning" variants at its best λ, then the
    persistence runs of its best-tuned GPC and of the tuning map's best."""
    gp = HAMMERSTEIN_PAIRS[claim][2]
    return (
        lambda f: variant_keys(claim, best_lambda(f, gp)),
        lambda f: [*persist_keys(best_tuned_key(f, claim)), *persist_keys(map_key_of(f, claim))],
    )


def row_runs_of(claim: str, rid: str) -> Callable[[RunKey], bool] | None:
    """The runs a ``-persists`` row (the persistence runs) or a ``-map`` row (NLGPC and the
    map-tuned GPC) of ``claim`` is judged on; ``None`` for its other rows."""
    _, nl, gp = HAMMERSTEIN_PAIRS[claim]
    if "-persists" in rid:
        return lambda k: k.group == PERSIST_GROUP and k.experiment == gp
    if rid.endswith("-map"):
        return lambda k: (k.experiment == nl and not k.group) or k.group == MAP_GROUP
    return None


def runs_of(claim: str) -> Callable[[RunKey], bool]:
    """The runs behind ``claim``'s summary ``n``: its two figures' and the persistence runs."""
    figs = HAMMERSTEIN_PAIRS[claim][1:]
    return lambda k: k.experiment in figs and k.group in ("", PERSIST_GROUP)


C2 = Claim(
    id="C2",
    statement="Model 2: NLGPC controls well; GPC does not (large outputs or instability loosely "
    "tuned, better but unsatisfactory heavily penalised, a persistent offset after much "
    "tuning)",
    quote=f"{Q_GOOD['C2']} … {Q_LOOSE} {Q_HEAVY} {Q_OFFSET}",
    short="model 2: NLGPC good; GPC large/unstable, then an offset",
    rows=tuple(r for r in ROWS if r.claim == "C2"),
    keys=lambda scope: keys_of("C2", scope),
    evaluate=lambda f, j, scope: c23("C2", f, j),
    runs=runs_of("C2"),
    later=later_of("C2"),
    row_runs=lambda rid: row_runs_of("C2", rid),
)
C3 = Claim(
    id="C3",
    statement="Model 3: as C2",
    quote="It is clear that GPC was unable to control the nonlinear processes well (models 2 "
    "and 3), whereas the NLGPC showed good performance with both linear and nonlinear "
    "models.",
    short="model 3: as C2",
    rows=tuple(r for r in ROWS if r.claim == "C3"),
    keys=lambda scope: keys_of("C3", scope),
    evaluate=lambda f, j, scope: c23("C3", f, j),
    runs=runs_of("C3"),
    later=later_of("C3"),
    row_runs=lambda rid: row_runs_of("C3", rid),
)
