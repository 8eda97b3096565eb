"""The evidence of C4, C6 and C7, NLGPC controls a plant well: on model 4 (bilinear)
NLGPC's offset, and GPC at Table 1's and the best λ; on the CSTR the compound criterion on
the default, with noise, without the dead zone, and over the Ts × dead-zone grid; on each
plant that is not in the paper NLGPC's offset."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ...app.schemas import Config, CSTRConfig, RLSConfig
from .. import criteria as crit
from ..analysis import measured_windows
from ..keys import RunKey
from ..plan import (
    CSTR_DEAD_ZONES,
    CSTR_NOISE_STD,
    CSTR_TS,
    GPC_LAMBDAS,
    NEW_PLANTS,
    cstr_noise_key,
    cstr_sweep_key,
    gpc_key,
    new_plant_key,
)
from ..power import OFFSET_WITHIN, Noise
from ..rows import Evidence
from ..thresholds import CSTR_SETTLE_FRACTION
from .common import (
    Evaluated,
    Frames,
    Judge,
    all_deterministic,
    cols,
    med,
    offset_evidence,
    sign_evidence,
    stable,
)
from .hammerstein import best_lambda


def c4(f: Frames, j: Judge) -> Evaluated:
    nl, gp = f[RunKey("fig7")], f[gpc_key("model4_gpc", GPC_LAMBDAS[0])]
    lam = best_lambda(f, "model4_gpc")
    best = f[gpc_key("model4_gpc", lam)]
    a = offset_evidence(nl, j)
    a.facts.update(
        n_unstable_gpc=int((~stable(gp)).sum()),
        n_gpc=len(gp),
        lam_gpc=lam,
        n_stable_gpc_best=int(stable(best).sum()),
        median_iae_post_gpc_best=med(best["iae_post"]),
    )
    per_seed = pd.concat(
        [cols(nl).assign(controller="nlgpc"), cols(gp).assign(controller="gpc")],
        ignore_index=True,
    )
    ev = {
        "C4a": a,
        "C4b": sign_evidence(nl, j),
        "C4c": sign_evidence(best, j, tuning=f"lam={lam:g}"),
    }
    return ev, {"c4_model4": per_seed}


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


def c7(f: Frames, j: Judge) -> Evaluated:
    ev, parts = {}, []
    for letter, (case, (text, _)) in zip("abcde", NEW_PLANTS.items(), strict=True):
        df = f[new_plant_key(case)]
        e = offset_evidence(df, j)
        e.facts["case_text"] = text
        ev[f"C7{letter}"] = e
        parts.append(cols(df).assign(case=case))
    return ev, {"c7_plants": pd.concat(parts, ignore_index=True)}
