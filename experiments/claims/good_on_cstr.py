"""C6, the exothermic CSTR: NLGPC controls To well with a simple Hammerstein model, Fi within
its bounds; with noise, without the dead zone, over Ts and over the dead zone. Its rows, and
their evidence: the compound criterion on the default, with noise, without the dead zone,
and over the Ts × dead-zone grid."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ..app.schemas import Config, CSTRConfig, RLSConfig
from . import criteria as crit
from .analysis import measured_windows
from .disturbance import DISTURBANCE_GROUP
from .evidence import Evaluated, Frames, Judge, all_deterministic, cols, med, stable
from .keys import RunKey
from .power import OFFSET_WITHIN, Noise
from .rows import Evidence
from .spec import CSTR_SOURCE, SENSITIVITY, Claim, Row
from .thresholds import CSTR_SETTLE_FRACTION

Q_C6 = (
    "From Figure 8 it can be seen that the NLGPC controls the CSTR temperature very well, "
    "while using a simple Hammerstein model for parameter estimation."
)

# --- The runs ----------------------------------------------------------------------------------
CSTR_TS = (0.25, 0.5, 1.0, 2.0, 4.0)  # A11 sweep, min ("0.25–4 min")
CSTR_DEAD_ZONES = (0.0, 1e-3, 1e-2)  # A8 sweep: off, the default, ten times the default
# CSTR with measurement noise (A18 switch): σ = 0.1 K, 1 % of the 10 K step, a thermocouple's
# typical resolution; its 10-sample mean has a standard error of 0.03 K, far below 0.5 K.
CSTR_NOISE_STD = 0.1


def cstr_noise_key(dead_zone: float | None = None) -> RunKey:
    """C6b/C6c: the CSTR with measurement noise, with the default dead zone or ``dead_zone``."""
    key = RunKey("fig8", (("plant.noise_std", CSTR_NOISE_STD),))
    return key if dead_zone is None else key.with_(("estimator.dead_zone", float(dead_zone)))


def cstr_sweep_key(ts: float, dead_zone: float) -> RunKey:
    """C6d/C6e: the noise-free CSTR at sampling interval ``ts`` and dead zone ``dead_zone``.

    The RK4 sub-step stays at the default's (or finer): ``n_sub`` grows with ``ts``.
    """
    h = CSTRConfig.Ts_min / CSTRConfig.n_sub
    n_sub = max(CSTRConfig.n_sub, math.ceil(ts / h - 1e-9))
    return RunKey(
        "fig8",
        (
            ("plant.Ts_min", float(ts)),
            ("plant.n_sub", n_sub),
            ("estimator.dead_zone", float(dead_zone)),
        ),
    )


def keys() -> list[RunKey]:
    """Every run of C6: the noise-free default (A18: one run stands for every seed), with
    measurement noise (and without the dead zone), and the Ts × dead-zone grid."""
    grid = [cstr_sweep_key(ts, dz) for ts in CSTR_TS for dz in CSTR_DEAD_ZONES]
    return [RunKey("fig8"), cstr_noise_key(), cstr_noise_key(dead_zone=0.0), *grid]


ROWS: tuple[Row, ...] = (
    *(
        Row(
            rid,
            "C6",
            statement,
            Q_C6,
            runs,
            "post-start-up max |offset|, K",
            "cstr",
            "stable, Fi in bounds, <= {threshold_value:.3g} K, settling <= {settle_max:g} samples",
            CSTR_SOURCE,
            reason,
            counted=counted,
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
)


def cstr_evidence(
    df: pd.DataFrame, settle_max: float, j: Judge, measured_std: float = 0.0, **facts: Any
) -> Evidence:
    """C6's compound criterion on ``df``; ``measured_std``: the measurement noise of its runs (K),
    whose window mean's standard error is the noise of the power model (the offset part of
    the criterion only: the settling and the bounds are not modelled)."""
    offsets = j.offsets(df)
    tau = j.tau(df)
    args = (
        stable(df),
        df["in_bounds"].astype(bool).to_numpy(),
        offsets,
        np.full(len(df), tau),
        df["max_settling"].to_numpy(),
        settle_max,
    )
    return Evidence(
        offsets,
        stable(df),
        tau,
        tau,
        {
            "settle_max": settle_max,
            "median_settling": med(df["max_settling"]),
            "median_iae_post": med(df["iae_post"]),
            "n_in_bounds": int(df["in_bounds"].sum()),
            "median_sat_pct": 100 * med(df["sat_frac"]),
            "median_skips": med(df["dead_zone_skips"]),
            "median_skips_at_bound": med(df["skips_at_bound"]),
            "median_x_clips": med(df["x_clips"]),
            **facts,
        },
        passed=crit.cstr_ok(*args),
        deterministic=all_deterministic(df),
        noise=Noise(
            OFFSET_WITHIN,
            0.0 if all_deterministic(df) else measured_std / math.sqrt(j.analysis.window),
            measured_windows(df, j.analysis),
        ),
    )


def c6(f: Frames, j: Judge) -> Evaluated:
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
            stable(df),
            df["in_bounds"].astype(bool).to_numpy(),
            j.offsets(df),
            np.full(len(df), j.tau(df)),
            df["max_settling"].to_numpy(),
            settle_max,
        )
        return "; ".join(out) or "none"

    ev = {
        "C6a": cstr_evidence(det, settle_max, j),
        "C6b": cstr_evidence(noisy, settle_max, j, CSTR_NOISE_STD, noise_std=CSTR_NOISE_STD),
        "C6c": cstr_evidence(noisy_dz0, settle_max, j, CSTR_NOISE_STD),
        "C6d": cstr_evidence(
            ts_rows, settle_max, j, ts_grid=list(CSTR_TS), failures=failures(ts_rows, "Ts_min")
        ),
        "C6e": cstr_evidence(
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
        sw[front + list(cols(sw).columns)].sort_values(front, kind="stable").reset_index(drop=True)
    )
    per_seed = pd.concat(
        [
            cols(det).assign(noise_std=0.0, dead_zone=RLSConfig.dead_zone),
            cols(noisy).assign(noise_std=CSTR_NOISE_STD, dead_zone=RLSConfig.dead_zone),
            cols(noisy_dz0).assign(noise_std=CSTR_NOISE_STD, dead_zone=0.0),
        ],
        ignore_index=True,
    )
    return ev, {"c6_cstr": per_seed, "cstr_ts_dead_zone": sweep}


CLAIM = Claim(
    id="C6",
    statement="CSTR: NLGPC controls To well with a simple Hammerstein model, Fi within its bounds",
    quote=Q_C6,
    short="CSTR: To well controlled, Fi in bounds",
    rows=ROWS,
    keys=lambda scope: keys(),
    evaluate=lambda f, j, scope: c6(f, j),
    runs=lambda k: k.experiment == "fig8" and k.group != DISTURBANCE_GROUP,
)
