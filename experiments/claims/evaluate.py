"""Evaluate the claims table: run the plan, compute each row's evidence, apply the table.

    from . import evaluate_claims
    out = evaluate_claims(seeds=range(200), workers=2)
    out.table    # one summary row per claim and one row per sub-claim (C2a, C2b, ...)
    out.sweeps   # the per-seed rows behind every row, and every tuning sweep

Each claim has one function that turns its runs into :class:`Evidence`, one per
row of :data:`~experiments.claims.table.ROWS`: the per-run metric values, which
runs stayed stable, the threshold, and the computed fields the row's templates
use. :func:`build_row` then applies the row's criterion and rule; nothing about
a verdict is decided outside :mod:`~experiments.claims.criteria` and
:mod:`~experiments.claims.verdict`.

About 8 800 runs with the default 200 seeds (:data:`DEFAULT_SEEDS`): each
stochastic configuration over every seed, as one batch of the batched engine,
and the deterministic ones (noise-free CSTR default, its Ts × dead-zone grid,
the fixed-model λ sweep, the noise-free mismatch and model-1 runs) once, with
the first seed. The λ sweeps pick a best λ and then run the "much tuning"
variants there (a second stage).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..app.schemas import (
    Config,
    CSTRConfig,
    GPCConfig,
    HammersteinConfig,
    RLSConfig,
)
from . import criteria as crit
from .analysis import DEFAULT as DEFAULT_ANALYSIS
from .analysis import Analysis, Taus, max_offsets, mean_offsets
from .extra import Extra, with_extra
from .plan import (
    CSTR_DEAD_ZONES,
    CSTR_NOISE_STD,
    CSTR_TS,
    GPC_LAMBDAS,
    GPC_SWEEPS,
    GPC_VARIANTS,
    HAMMERSTEIN_PAIRS,
    MISMATCH_CASES,
    NEW_PLANTS,
    NLGPC_LAMBDAS,
    NOISE_FREE,
    RunKey,
    cstr_noise_key,
    cstr_sweep_key,
    execute,
    gpc_key,
    lambda_key,
    map_best_key,
    mismatch_key,
    new_plant_key,
    plan_stage1,
    plan_stage2,
)
from .rows import COLUMNS, Evidence, build_row, quantile, summary_row
from .table import CLAIM_IDS, rows_of
from .thresholds import (
    CSTR_SETTLE_FRACTION,
    EXCURSION_RANGES,
    MORE_ACTIVE_RATIO,
    SIMILAR_FACTOR,
)

Frames = dict[RunKey, pd.DataFrame]


@dataclass
class ClaimsOutput:
    """What :func:`evaluate_claims` returns.

    Attributes
    ----------
    table
        One row per claim (summary) and per sub-claim, columns :data:`COLUMNS`.
    sweeps
        Per-seed rows behind the claims and every tuning sweep, by file stem.
    n_runs
        Number of closed-loop runs made.
    frames
        The per-seed records of every run, by key (what :func:`judge_claims` judges).
    """

    table: pd.DataFrame
    sweeps: dict[str, pd.DataFrame] = field(default_factory=dict)
    n_runs: int = 0
    frames: dict[RunKey, pd.DataFrame] = field(default_factory=dict)


def _med(x: Iterable[float]) -> float:
    return quantile(list(x), 0.5)


def _g(v: float) -> str:
    return f"{v:.3g}"


# ---------------------------------------------------------------------------------------------
# Per-seed frames


PER_SEED = [
    "seed",
    "unstable",
    "unstable_at",
    "iae",
    "iae_post",
    "max_abs_offset",
    "offset_post",
    "mean_offset_post",
    "excursion_post",
    "max_abs_y",
    "max_settling",
    "tv_u",
    "max_abs_u",
    "act_change",
    "act_between",
    "sat_frac",
    "x_clips",
    "updates",
    "dead_zone_skips",
    "skips_counted",
    "skips_at_bound",
    "in_bounds",
    "tau_offset",
    "status",
]


def _cols(df: pd.DataFrame, extra: Sequence[str] = ()) -> pd.DataFrame:
    return df[[c for c in [*PER_SEED, *extra] if c in df.columns]].reset_index(drop=True)


def _det(*dfs: pd.DataFrame) -> bool:
    """Whether every run behind these per-seed frames is deterministic (as each was run:
    under a ledger reading, the reading's configuration)."""
    return all(bool(df["deterministic"].astype(bool).all()) for df in dfs)


def _stable(df: pd.DataFrame) -> np.ndarray:
    return ~df["unstable"].astype(bool).to_numpy()


def _constant(df: pd.DataFrame, col: str) -> Any:
    """The one value of ``col`` in a configuration's frame (a threshold, the GPC orders)."""
    vals = df[col].unique()
    if len(vals) != 1:
        shown = ", ".join(str(v) for v in vals[:3])
        raise RuntimeError(f"{col}: one value per configuration expected, got {shown}")
    return vals[0]


def _unstable_note(df: pd.DataFrame) -> str:
    """'k unstable (at samples …)' for a per-seed frame, and the seeds that ended locked on
    an input bound (status ``saturated``), if any."""
    at = df.loc[~_stable(df), "unstable_at"].astype(int).tolist()
    text = f"{len(at)} unstable" + (f", at samples {at}" if at else "")
    return text + _saturated_note(df)


def _saturated_note(df: pd.DataFrame) -> str:
    """'; k saturated (seeds …: locked on an input bound)' or ''."""
    if "status" not in df.columns:
        return ""
    seeds = df.loc[df["status"] == "saturated", "seed"].astype(int).tolist()
    if not seeds:
        return ""
    return f"; {len(seeds)} saturated (seeds {seeds}: the input locked on a bound)"


@dataclass(frozen=True)
class Judge:
    """How one evaluation judges the per-seed frames: the analysis (method §11.1) and its
    offset thresholds."""

    analysis: Analysis
    taus: Taus

    def offsets(self, df: pd.DataFrame) -> np.ndarray:
        """Per run: the largest post-start-up |offset| (the analysis's window)."""
        return max_offsets(df, self.analysis)

    def means(self, df: pd.DataFrame) -> np.ndarray:
        """Per run: the mean signed post-start-up offset (the analysis's window)."""
        return mean_offsets(df, self.analysis)

    def tau(self, df: pd.DataFrame, paper_noise: bool = False) -> float:
        """The offset threshold of ``df``'s configuration."""
        return self.taus(df, paper_noise)


def _offset_evidence(df: pd.DataFrame, j: Judge) -> Evidence:
    tau = j.tau(df)
    return Evidence(
        j.offsets(df),
        _stable(df),
        tau,
        tau,
        {
            "unstable_note": _unstable_note(df),
            "median_iae_post": _med(df["iae_post"]),
            "median_max_abs_u": _med(df["max_abs_u"]),
        },
        deterministic=_det(df),
    )


def _sign_evidence(df: pd.DataFrame, j: Judge, **facts: Any) -> Evidence:
    st = _stable(df)
    signed = j.means(df)[st]
    clips = df.loc[st, "x_clips"].to_numpy(dtype=float)
    neg = signed < 0
    return Evidence(
        signed,
        np.ones(signed.size, dtype=bool),
        facts={
            "n_x_clipped": int(np.sum(clips[neg] > 0)),
            "median_x_clips": _med(clips),
            "n_positive": int(np.sum(signed > 0)),
            **facts,
        },
        deterministic=_det(df),
    )


# ---------------------------------------------------------------------------------------------
# The claims: runs → evidence per row, and the sweeps written beside claims.csv


def _c1(f: Frames, j: Judge) -> tuple[dict[str, Evidence], dict[str, pd.DataFrame]]:
    nl, gp = f[RunKey("fig1")], f[RunKey("fig2")]
    if not (nl["seed"].to_numpy() == gp["seed"].to_numpy()).all():
        raise RuntimeError("C1: NLGPC and GPC runs are not paired by seed")
    # Same seed → same noise sequence ξ: the comparison is paired seed by seed.
    ratio = nl["iae_post"].to_numpy() / gp["iae_post"].to_numpy()
    act = nl["act_change"].to_numpy() / gp["act_change"].to_numpy()
    act_far = nl["act_between"].to_numpy() / gp["act_between"].to_numpy()
    tv = nl["tv_u"].to_numpy() / gp["tv_u"].to_numpy()
    nf_ratio = (
        f[RunKey("fig1", (NOISE_FREE,))]["iae_post"].to_numpy()
        / f[RunKey("fig2", (NOISE_FREE,))]["iae_post"].to_numpy()
    )
    with np.errstate(invalid="ignore"):
        concentration = act / act_far
    det, det_nf = (
        _det(nl, gp),
        _det(f[RunKey("fig1", (NOISE_FREE,))], f[RunKey("fig2", (NOISE_FREE,))]),
    )
    band = {"band_lo": 1.0 / SIMILAR_FACTOR, "band_hi": SIMILAR_FACTOR}
    all_stable = np.full(ratio.size, True)
    ev = {
        "C1a": Evidence(
            ratio,
            all_stable,
            SIMILAR_FACTOR,
            SIMILAR_FACTOR,
            {
                **band,
                "median_iae_post": _med(nl["iae_post"]),
                "median_iae_post_gpc": _med(gp["iae_post"]),
                "median_iae_ratio": _med(nl["iae"] / gp["iae"]),
                "saturated_note": _saturated_note(nl).removeprefix("; ").join(("; NLGPC: ", ""))
                if _saturated_note(nl)
                else "",
            },
            deterministic=det,
        ),
        "C1b": Evidence(
            act,
            all_stable,
            MORE_ACTIVE_RATIO,
            MORE_ACTIVE_RATIO,
            {
                "median_act_between": _med(act_far),
                "median_tv_ratio": _med(tv),
                "b1_zero": _med(nl["b1_zero"]),
            },
            deterministic=det,
        ),
        "C1c": Evidence(
            nf_ratio,
            np.full(nf_ratio.size, True),
            SIMILAR_FACTOR,
            SIMILAR_FACTOR,
            {**band, "median_ratio_noisy": _med(ratio)},
            deterministic=det_nf,
        ),
        "C1d": Evidence(
            concentration,
            all_stable,
            1.0,
            1.0,
            {"median_act_change": _med(act), "median_act_between": _med(act_far)},
            deterministic=det,
        ),
    }
    sweep = pd.DataFrame(
        {
            "seed": nl["seed"],
            "iae_post_nlgpc": nl["iae_post"],
            "iae_post_gpc": gp["iae_post"],
            "iae_post_ratio": ratio,
            "iae_nlgpc": nl["iae"],
            "iae_gpc": gp["iae"],
            "act_change_nlgpc": nl["act_change"],
            "act_change_gpc": gp["act_change"],
            "act_change_ratio": act,
            "act_between_ratio": act_far,
            "tv_u_ratio": tv,
            "offset_post_nlgpc": nl["offset_post"],
            "offset_post_gpc": gp["offset_post"],
            "status_nlgpc": nl["status"],
            "status_gpc": gp["status"],
        }
    )
    return ev, {"c1_model1": sweep}


def best_key(frames: Frames, keys: Sequence[RunKey]) -> RunKey:
    """The key with the lowest median post-start-up IAE (unstable = inf); ties: the first."""
    meds = [_med(frames[k]["iae_post"]) for k in keys]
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


def _tuning_label(key: RunKey) -> str:
    """``lam=1, forgetting=0.98`` for a GPC key (the settings' last name parts)."""
    return ", ".join(
        f"{k.rpartition('.')[2]}={v:g}" if isinstance(v, float) else f"{k.rpartition('.')[2]}={v}"
        for k, v in key.settings
    )


def _map_evidence(claim: str, f: Frames, nl: pd.DataFrame, j: Judge) -> dict[str, Evidence]:
    """C2d-map, C2e-map (C3 alike): GPC at the tuning map's best tuning against NLGPC."""
    key = map_best_key(claim)
    gpc = f[key]
    facts: dict[str, Any] = {
        "map_tuning": _tuning_label(key),
        "n_unstable_gpc": int((~_stable(gpc)).sum()),
    }
    return {
        f"{claim}d-map": _worse_evidence(gpc, nl, facts),
        f"{claim}e-map": _gpc_offset_evidence(gpc, nl, j, facts),
    }


def _worse_evidence(gpc: pd.DataFrame, nl: pd.DataFrame, facts: dict[str, Any]) -> Evidence:
    """C2d and alike: GPC's IAE_post over NLGPC's, paired by seed, above the 'similar' band."""
    return Evidence(
        gpc["iae_post"].to_numpy() / nl["iae_post"].to_numpy(),
        np.full(len(nl), True),
        SIMILAR_FACTOR,
        SIMILAR_FACTOR,
        {
            **facts,
            "median_iae_post_gpc": _med(gpc["iae_post"]),
            "median_iae_post": _med(nl["iae_post"]),
        },
        deterministic=_det(gpc, nl),
    )


def _gpc_offset_evidence(
    gpc: pd.DataFrame, nl: pd.DataFrame, j: Judge, facts: dict[str, Any]
) -> Evidence:
    """C2e and alike: GPC's post-start-up offset, stable seeds, beyond the noise threshold
    (the same threshold and window as NLGPC's offset rows)."""
    tau = j.tau(gpc)
    return Evidence(
        j.offsets(gpc),
        _stable(gpc),
        tau,
        tau,
        {
            **facts,
            "median_offset_nlgpc": _med(j.offsets(nl)),
            "median_mean_offset": _med(j.means(gpc)),
        },
        deterministic=_det(gpc),
    )


def _c23(claim: str, f: Frames, j: Judge) -> tuple[dict[str, Evidence], dict[str, pd.DataFrame]]:
    plant, nl_exp, gp = HAMMERSTEIN_PAIRS[claim]
    nl = f[RunKey(nl_exp)]
    lam0 = GPC_LAMBDAS[0]
    loose = f[gpc_key(gp, lam0)]
    lam = best_lambda(f, gp)
    heavy = f[gpc_key(gp, lam)]
    grid = [gpc_key(gp, x) for x in GPC_LAMBDAS] + [gpc_key(gp, lam, v) for v in GPC_VARIANTS]
    best = best_key(f, grid)
    tuned = f[best]
    t_unst = loose.loc[~_stable(loose), "unstable_at"]
    larger = ", ".join(
        f"λ = {x:g}: {_g(_med(j.offsets(f[gpc_key(gp, x)])))}" for x in GPC_LAMBDAS if x > lam
    )
    ev = {
        f"{claim}a": _offset_evidence(nl, j),
        f"{claim}b": Evidence(
            loose["excursion_post"].to_numpy(),
            _stable(loose),
            EXCURSION_RANGES,
            EXCURSION_RANGES,
            {
                "lam_loose": lam0,
                "orders": _constant(loose, "orders"),
                "n_unstable": int((~_stable(loose)).sum()),
                "median_unstable_at": _g(_med(t_unst)) if len(t_unst) else "-",
                "t_post": float(_constant(loose, "t_post")),
                "median_max_abs_u": _med(loose["max_abs_u"]),
                "u_bound": max(abs(b) for b in HammersteinConfig().u_bounds),
            },
            deterministic=_det(loose),
        ),
        f"{claim}c": Evidence(
            heavy["iae_post"].to_numpy(),
            _stable(heavy),
            loose["iae_post"].to_numpy(),
            math.nan,
            {"lam": lam, "lam_loose": lam0, "n_stable": int(_stable(heavy).sum())},
            deterministic=_det(heavy, loose),
        ),
        f"{claim}d": _worse_evidence(heavy, nl, {"lam": lam}),
        f"{claim}e": _gpc_offset_evidence(
            tuned,
            nl,
            j,
            {
                "best_tuning": _tuning_label(best),
                "n_grid": len(grid),
                "larger_lambda_offsets": larger or "no larger λ",
            },
        ),
        f"{claim}f": _sign_evidence(nl, j),
        f"{claim}g": _sign_evidence(tuned, j, tuning=_tuning_label(best)),
    }
    ev.update(_map_evidence(claim, f, nl, j))
    per_seed = pd.concat(
        [
            _cols(nl).assign(controller="nlgpc", tuning="Table 1"),
            _cols(loose).assign(controller="gpc", tuning=f"lam={lam0:g}"),
            _cols(heavy).assign(controller="gpc", tuning=f"lam={lam:g} (best λ)"),
            _cols(tuned).assign(controller="gpc", tuning=f"{_tuning_label(best)} (best tuned)"),
            _cols(f[map_best_key(claim)]).assign(
                controller="gpc", tuning=f"{_tuning_label(map_best_key(claim))} (tuning map)"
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
            parts.append(_cols(f[key], ("lam", "forgetting", "orders")).assign(plant=plant))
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
            median_unstable_at=("unstable_at", lambda s: _med(s[s >= 0]) if (s >= 0).any() else -1),
            median_iae_post=("iae_post", _med),
            q10_iae_post=("iae_post", lambda s: quantile(list(s), 0.1)),
            q90_iae_post=("iae_post", lambda s: quantile(list(s), 0.9)),
            median_offset_post=("offset_post", _med),
            median_excursion_post=("excursion_post", _med),
            median_max_abs_y=("max_abs_y", _med),
        )
        .reset_index()
    )
    return {"gpc_lambda": per_seed, "gpc_tuning_summary": summary}


def _c4(f: Frames, j: Judge) -> tuple[dict[str, Evidence], dict[str, pd.DataFrame]]:
    nl, gp = f[RunKey("fig7")], f[gpc_key("model4_gpc", GPC_LAMBDAS[0])]
    lam = best_lambda(f, "model4_gpc")
    best = f[gpc_key("model4_gpc", lam)]
    a = _offset_evidence(nl, j)
    a.facts.update(
        n_unstable_gpc=int((~_stable(gp)).sum()),
        n_gpc=len(gp),
        lam_gpc=lam,
        n_stable_gpc_best=int(_stable(best).sum()),
        median_iae_post_gpc_best=_med(best["iae_post"]),
    )
    per_seed = pd.concat(
        [_cols(nl).assign(controller="nlgpc"), _cols(gp).assign(controller="gpc")],
        ignore_index=True,
    )
    ev = {
        "C4a": a,
        "C4b": _sign_evidence(nl, j),
        "C4c": _sign_evidence(best, j, tuning=f"lam={lam:g}"),
    }
    return ev, {"c4_model4": per_seed}


def _c5(
    f: Frames, j: Judge, disturbances: bool = True
) -> tuple[dict[str, Evidence], dict[str, pd.DataFrame]]:
    ev: dict[str, Evidence] = {}
    parts, nf_parts = [], []
    for letter, (case, (text, _)) in zip("abcde", MISMATCH_CASES.items(), strict=True):
        df = f[mismatch_key(case)]
        nf = f[mismatch_key(case, noise_free=True)]
        tau = j.tau(df)
        st = _stable(df)
        nf_off = float(j.offsets(nf)[0])
        ev[f"C5{letter}"] = Evidence(
            j.offsets(df)[st],
            np.ones(int(st.sum()), dtype=bool),
            tau,
            tau,
            {
                "case_text": text,
                "n_unstable": int((~st).sum()),
                "n_runs": len(df),
                "noise_free_offset": f"offset {_g(nf_off)}"
                if math.isfinite(nf_off)
                else "unstable",
                "median_x_clips": _med(df["x_clips"]),
            },
            deterministic=_det(df),
        )
        parts.append(_cols(df).assign(case=case))
        nf_parts.append(_cols(nf).assign(case=case))

    lam_df = pd.concat(
        [f[lambda_key(lam)].assign(lam=lam) for lam in NLGPC_LAMBDAS], ignore_index=True
    )
    tau_paper = j.tau(lam_df, paper_noise=True)
    off = j.offsets(lam_df)
    pred = lam_df["lambda_bias_pred"].to_numpy()
    ev["C5λ"] = Evidence(
        off,
        ~lam_df["unstable"].astype(bool).to_numpy(),
        tau_paper,
        tau_paper,
        {
            "lambdas": list(NLGPC_LAMBDAS),
            "measured": ", ".join(_g(v) for v in off),
            "predicted": ", ".join(_g(v) for v in pred),
            "monotone": "growing" if bool(np.all(np.diff(off) > 0)) else "not monotone",
        },
        deterministic=_det(lam_df),
    )
    sweeps = {
        "c5_mismatch": pd.concat(parts, ignore_index=True),
        "c5_noise_free": pd.concat(nf_parts, ignore_index=True),
        "nlgpc_lambda_bias": lam_df[
            ["lam", "offset_post", "lambda_bias_pred", "max_abs_offset", "iae", "unstable"]
        ].rename(columns={"lambda_bias_pred": "predicted_bias"}),
    }
    if disturbances:
        from .disturbance import disturbance_evidence

        ev.update(disturbance_evidence(f, j.analysis, j.taus))
    return ev, sweeps


def _cstr_evidence(df: pd.DataFrame, settle_max: float, j: Judge, **facts: Any) -> Evidence:
    offsets = j.offsets(df)
    tau = j.tau(df)
    args = (
        _stable(df),
        df["in_bounds"].astype(bool).to_numpy(),
        offsets,
        np.full(len(df), tau),
        df["max_settling"].to_numpy(),
        settle_max,
    )
    return Evidence(
        offsets,
        _stable(df),
        tau,
        tau,
        {
            "settle_max": settle_max,
            "median_settling": _med(df["max_settling"]),
            "median_iae_post": _med(df["iae_post"]),
            "n_in_bounds": int(df["in_bounds"].sum()),
            "median_sat_pct": 100 * _med(df["sat_frac"]),
            "median_skips": _med(df["dead_zone_skips"]),
            "median_skips_at_bound": _med(df["skips_at_bound"]),
            "median_x_clips": _med(df["x_clips"]),
            **facts,
        },
        passed=crit.cstr_ok(*args),
        deterministic=_det(df),
    )


def _c6(f: Frames, j: Judge) -> tuple[dict[str, Evidence], dict[str, pd.DataFrame]]:
    settle_max = CSTR_SETTLE_FRACTION * Config.period
    det, noisy = f[RunKey("fig8")], f[cstr_noise_key()]
    noisy_dz0 = f[cstr_noise_key(dead_zone=0.0)]
    grid = [(ts, dz) for ts in CSTR_TS for dz in CSTR_DEAD_ZONES]
    sw = pd.concat(
        [f[cstr_sweep_key(ts, dz)].assign(Ts_min=ts, dead_zone=dz) for ts, dz in grid],
        ignore_index=True,
    )
    ts_rows = sw[sw["dead_zone"] == RLSConfig.dead_zone].sort_values("Ts_min", kind="stable")
    dz_rows = sw[sw["Ts_min"] == CSTRConfig.Ts_min].sort_values("dead_zone", kind="stable")

    def failures(df: pd.DataFrame, col: str) -> str:
        out = crit.cstr_failures(
            [f"{col}={v:g}" for v in df[col]],
            _stable(df),
            df["in_bounds"].astype(bool).to_numpy(),
            j.offsets(df),
            np.full(len(df), j.tau(df)),
            df["max_settling"].to_numpy(),
            settle_max,
        )
        return "; ".join(out) or "none"

    ev = {
        "C6a": _cstr_evidence(det, settle_max, j),
        "C6b": _cstr_evidence(noisy, settle_max, j, noise_std=CSTR_NOISE_STD),
        "C6c": _cstr_evidence(noisy_dz0, settle_max, j),
        "C6d": _cstr_evidence(
            ts_rows, settle_max, j, ts_grid=list(CSTR_TS), failures=failures(ts_rows, "Ts_min")
        ),
        "C6e": _cstr_evidence(
            dz_rows,
            settle_max,
            j,
            dz_grid=list(CSTR_DEAD_ZONES),
            failures=failures(dz_rows, "dead_zone"),
            skips_by_dead_zone=", ".join(
                f"δ={r.dead_zone:g}: {r.skips_at_bound:.0f} of {r.skips_counted:.0f}"
                for r in dz_rows.itertuples()
            ),
        ),
    }
    front = ["Ts_min", "dead_zone"]
    sweep = (
        sw[front + list(_cols(sw).columns)].sort_values(front, kind="stable").reset_index(drop=True)
    )
    per_seed = pd.concat(
        [
            _cols(det).assign(noise_std=0.0, dead_zone=RLSConfig.dead_zone),
            _cols(noisy).assign(noise_std=CSTR_NOISE_STD, dead_zone=RLSConfig.dead_zone),
            _cols(noisy_dz0).assign(noise_std=CSTR_NOISE_STD, dead_zone=0.0),
        ],
        ignore_index=True,
    )
    return ev, {"c6_cstr": per_seed, "cstr_ts_dead_zone": sweep}


def _c7(f: Frames, j: Judge) -> tuple[dict[str, Evidence], dict[str, pd.DataFrame]]:
    ev, parts = {}, []
    for letter, (case, (text, _)) in zip("abcde", NEW_PLANTS.items(), strict=True):
        df = f[new_plant_key(case)]
        e = _offset_evidence(df, j)
        e.facts["case_text"] = text
        ev[f"C7{letter}"] = e
        parts.append(_cols(df).assign(case=case))
    return ev, {"c7_plants": pd.concat(parts, ignore_index=True)}


Evaluator = Callable[[Frames, Judge], tuple[dict[str, Evidence], dict[str, pd.DataFrame]]]
EVALUATORS: dict[str, Evaluator] = {
    "C1": _c1,
    "C2": lambda f, j: _c23("C2", f, j),
    "C3": lambda f, j: _c23("C3", f, j),
    "C4": _c4,
    "C5": _c5,
    "C6": _c6,
    "C7": _c7,
}
# The runs behind each claim's summary ``n``: keys of these experiments (and groups).
_CLAIM_RUNS: dict[str, Callable[[RunKey], bool]] = {
    "C1": lambda k: k.experiment in ("fig1", "fig2") and not k.group,
    "C2": lambda k: k.experiment in ("fig3", "fig4") and not k.group,
    "C3": lambda k: k.experiment in ("fig5", "fig6") and not k.group,
    "C4": lambda k: k.experiment in ("fig7", "model4_gpc") and not k.group,
    "C5": lambda k: k.group.startswith("c5"),
    "C6": lambda k: k.experiment == "fig8" and k.group != "dist",
    "C7": lambda k: k.group == "c7",
}


def row_runs(row_id: str) -> Callable[[RunKey], bool]:
    """The runs a claims-table row is judged on (for the multiverse's ``applied``): the
    disturbance rows' own runs, a ``-map`` row's NLGPC and map-tuned GPC, else the claim's."""
    from .plan import DISTURBANCE_GROUP

    claim = row_id[:2]
    if row_id.startswith("C5-"):
        return lambda k: k.group == DISTURBANCE_GROUP
    if row_id.endswith("-map"):
        nl = HAMMERSTEIN_PAIRS[claim][1]
        return lambda k: (k.experiment == nl and not k.group) or k.group == "map"
    return _CLAIM_RUNS[claim]


DEFAULT_SEEDS = 200  # noise seeds 0 … 199 of every stochastic configuration


def run_claims(
    seeds: Iterable[int] = range(DEFAULT_SEEDS),
    workers: int = 2,
    claims: Sequence[str] = CLAIM_IDS,
    extra: Extra | None = None,
    disturbances: bool = True,
    execute_fn: Callable[..., Frames] | None = None,
) -> Frames:
    """Every run the claims need, by key: the per-seed records :func:`judge_claims` judges.

    ``execute_fn`` replaces :func:`experiments.claims.plan.execute` (the multiverse reuses
    the default reading's runs that a switch does not reach).
    """
    seeds = tuple(int(s) for s in seeds)
    if not seeds:
        raise ValueError("seeds: must name at least one seed")
    claims = _claim_ids(claims)
    run = with_extra(execute if execute_fn is None else execute_fn, extra)
    frames = run(plan_stage1(claims, seeds, disturbances), workers)
    best = {c: best_lambda(frames, HAMMERSTEIN_PAIRS[c][2]) for c in ("C2", "C3") if c in claims}
    frames.update(run(plan_stage2(claims, seeds, best), workers))
    return frames


def _claim_ids(claims: Sequence[str]) -> tuple[str, ...]:
    unknown = [c for c in claims if c not in CLAIM_IDS]
    if unknown:
        raise ValueError(f"claims: unknown {unknown}, choose from {list(CLAIM_IDS)}")
    return tuple(c for c in CLAIM_IDS if c in claims)


def judge_claims(
    frames: Frames,
    claims: Sequence[str] = CLAIM_IDS,
    analysis: Analysis = DEFAULT_ANALYSIS,
    disturbances: bool = True,
) -> ClaimsOutput:
    """The claims table from the per-seed records of :func:`run_claims`, judged with
    ``analysis`` (method §11.1; the default: ``claims.csv``'s). No run is made."""
    claims = _claim_ids(claims)
    ref = frames.get(RunKey("fig2"))
    j = Judge(analysis, Taus.of(analysis, ref))
    rows: list[dict[str, Any]] = []
    sweeps: dict[str, pd.DataFrame] = {}
    for c in claims:
        if c == "C5":
            evidence, sw = _c5(frames, j, disturbances)
        else:
            evidence, sw = EVALUATORS[c](frames, j)
        specs = [s for s in rows_of(c) if disturbances or not s.id.startswith("C5-")]
        subs = [build_row(spec, evidence[spec.id], analysis.cuts) for spec in specs]
        n_runs = int(sum(len(df) for k, df in frames.items() if _CLAIM_RUNS[c](k)))
        rows.append(summary_row(c, subs, n_runs, analysis.cuts))
        rows.extend(subs)
        sweeps.update(sw)
    sweeps.update(gpc_sweep(frames, claims))
    table = pd.DataFrame(rows, columns=COLUMNS)
    return ClaimsOutput(
        table=table,
        sweeps=sweeps,
        n_runs=sum(len(df) for df in frames.values()),
        frames=frames,
    )


def evaluate_claims(
    seeds: Iterable[int] = range(DEFAULT_SEEDS),
    workers: int = 2,
    claims: Sequence[str] = CLAIM_IDS,
    extra: Extra | None = None,
    analysis: Analysis = DEFAULT_ANALYSIS,
    disturbances: bool = True,
) -> ClaimsOutput:  # pragma: no mutate block (runs simulations; `make test` covers it)
    """Evaluate the claims C1–C7 (method §11) over noise ``seeds``.

    Parameters
    ----------
    seeds
        Noise seeds of every stochastic run (the reported table has
        :data:`DEFAULT_SEEDS`; each pass fraction's Wilson interval shows what
        that many seeds pin down). A deterministic run (no noise) is run once,
        with the first seed (:func:`experiments.claims.plan.execute`).
    workers
        Worker processes; the numbers do not depend on it.
    claims
        A subset of the claim ids (for tests); the table then has only these.
    extra
        Settings to add to each run (``key → settings``, :mod:`experiments.studies.multiverse`);
        the runs stay filed under their own key, so the evaluation is unchanged.
    analysis
        How the runs are judged (method §11.1); the default is ``claims.csv``'s.
    disturbances
        With C5, also the disturbance rows (:mod:`experiments.claims.disturbance`).

    Returns
    -------
    ClaimsOutput
        The table (columns :data:`COLUMNS`), the sweeps behind it and the runs' records.
    """
    frames = run_claims(seeds, workers, claims, extra, disturbances)
    return judge_claims(frames, claims, analysis, disturbances)
