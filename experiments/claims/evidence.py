"""What every claim's evidence uses: the per-seed columns written beside
``claims.csv``, the small reductions of a configuration's per-seed frame, and
:class:`Judge`, the analysis (method §11.1) with its offset thresholds."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from .analysis import (
    Analysis,
    Taus,
    level_iae,
    level_offsets,
    max_offsets,
    mean_offsets,
    measured_windows,
    window_noise,
)
from .keys import RunKey
from .power import OFFSET_ABOVE, OFFSET_WITHIN, RATIO_ABOVE, RATIO_WITHIN, Noise, log_spread
from .rows import Evidence, quantile

Frames = dict[RunKey, pd.DataFrame]
Evaluated = tuple[dict[str, Evidence], dict[str, pd.DataFrame]]  # evidence by row, sweeps


def med(x: Iterable[float]) -> float:
    return quantile(list(x), 0.5)


def g(v: float) -> str:
    return f"{v:.3g}"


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


def cols(df: pd.DataFrame, extra: Sequence[str] = ()) -> pd.DataFrame:
    return df[[c for c in [*PER_SEED, *extra] if c in df.columns]].reset_index(drop=True)


def all_deterministic(*dfs: pd.DataFrame) -> bool:
    """Whether every run behind these per-seed frames is deterministic (as each was run:
    under a ledger reading, the reading's configuration)."""
    return all(bool(df["deterministic"].astype(bool).all()) for df in dfs)


def stable(df: pd.DataFrame) -> np.ndarray:
    return ~df["unstable"].astype(bool).to_numpy()


def constant(df: pd.DataFrame, col: str) -> Any:
    """The one value of ``col`` in a configuration's frame (a threshold, the GPC orders)."""
    vals = df[col].unique()
    if len(vals) != 1:
        shown = ", ".join(str(v) for v in vals[:3])
        raise RuntimeError(f"{col}: one value per configuration expected, got {shown}")
    return vals[0]


def unstable_note(df: pd.DataFrame) -> str:
    """'k unstable (at samples …)' for a per-seed frame, and the seeds that ended locked on
    an input bound (status ``saturated``), if any."""
    at = df.loc[~stable(df), "unstable_at"].astype(int).tolist()
    text = f"{len(at)} unstable" + (f", at samples {at}" if at else "")
    return text + saturated_note(df)


def saturated_note(df: pd.DataFrame) -> str:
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

    def noise(self, df: pd.DataFrame, above: bool = False) -> Noise:
        """The noise model of an offset test on ``df`` (:mod:`experiments.claims.power`):
        ``above`` for "an offset remains", else "within the threshold"."""
        return Noise(
            OFFSET_ABOVE if above else OFFSET_WITHIN,
            window_noise(df, self.analysis),
            measured_windows(df, self.analysis),
        )


def ratio_noise(ratios: Sequence[float], deterministic: bool, within: bool = False) -> Noise:
    """The noise model of a ratio test (:mod:`experiments.claims.power`): the spread of the
    runs' log ratios (0 for deterministic runs)."""
    s = 0.0 if deterministic else log_spread(ratios)
    return Noise(RATIO_WITHIN if within else RATIO_ABOVE, s if math.isfinite(s) else 0.0)


def offset_evidence(df: pd.DataFrame, j: Judge) -> Evidence:
    tau = j.tau(df)
    return Evidence(
        j.offsets(df),
        stable(df),
        tau,
        tau,
        {
            "unstable_note": unstable_note(df),
            "median_iae_post": med(df["iae_post"]),
            "median_max_abs_u": med(df["max_abs_u"]),
        },
        deterministic=all_deterministic(df),
        noise=j.noise(df),
        levels=level_offsets(df, j.analysis),
    )


def level_ratios(num: pd.DataFrame, den: pd.DataFrame) -> dict[float, np.ndarray]:
    """Per setpoint level, per seed: the post-start-up IAE of ``num`` over ``den``'s
    (paired by seed), for ``claims_by_level.csv``."""
    a, b = level_iae(num), level_iae(den)
    with np.errstate(invalid="ignore", divide="ignore"):
        return {lev: a[lev] / b[lev] for lev in a if lev in b}


def sign_evidence(df: pd.DataFrame, j: Judge, **facts: Any) -> Evidence:
    st = stable(df)
    signed = j.means(df)[st]
    clips = df.loc[st, "x_clips"].to_numpy(dtype=float)
    neg = signed < 0
    return Evidence(
        signed,
        np.ones(signed.size, dtype=bool),
        facts={
            "n_x_clipped": int(np.sum(clips[neg] > 0)),
            "median_x_clips": med(clips),
            "n_positive": int(np.sum(signed > 0)),
            "n_runs": len(df),
            "n_unstable": int((~st).sum()),
            **facts,
        },
        deterministic=all_deterministic(df),
    )
