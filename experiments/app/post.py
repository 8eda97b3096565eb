"""What a finished run gives: post-start-up metrics of each member of a batch (method §13)
and the trajectory written to ``trajectory.csv`` (:func:`trajectory_frame`).

The post-start-up window is every sample from the first setpoint change on. Per member:
``iae_post`` (Σ |w − y| there), ``offset_post`` (the largest |steady-state offset| of the
segments starting there, :func:`nlgpc.metrics.segment_offsets`; NaN when none has a
steady window), both ``inf`` for a member stopped early, which is ``unstable``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from nlgpc import BatchResult, Result, Scaling
from nlgpc.health import pole_radius_series
from nlgpc.metrics import OffsetWindow, segment_offsets, segments


def t_post(w: np.ndarray) -> int:
    """The first setpoint change (0 if the setpoint never changes)."""
    segs = segments(w)
    return segs[1][0] if len(segs) > 1 else 0


def post_metrics(res: BatchResult, first: int | None = None) -> pd.DataFrame:
    """One row per member: ``iae_post, offset_post, unstable`` (module docstring).

    ``first`` overrides the window's first sample (default: the first setpoint change).
    """
    w = res.w
    t0 = t_post(w) if first is None else int(first)
    window = OffsetWindow.for_loop(res.horizon[1], res.d, res.preview)
    rows = []
    for i in range(res.size):
        if res.stop[i] < res.samples:
            rows.append({"iae_post": math.inf, "offset_post": math.inf, "unstable": True})
            continue
        e = w - res.y[:, i]
        offs = [abs(o) for _, o in segment_offsets(e, w, res.samples, window, first=t0)]
        rows.append(
            {
                "iae_post": float(np.abs(e[t0:]).sum()),
                "offset_post": max(offs) if offs else math.nan,
                "unstable": False,
            }
        )
    return pd.DataFrame(rows)


def finite_median(x: pd.Series | np.ndarray) -> float:
    """Median with ``inf`` counted as the largest value (an unstable run is the worst)."""
    a = np.asarray(x, dtype=float)
    a = a[~np.isnan(a)]
    return float(np.median(a)) if a.size else math.nan


def trajectory_frame(result: Result, scaling: Scaling, controller: Any = None) -> pd.DataFrame:
    """``result.to_frame()`` with its signals in plant units, and ``pole_radius``.

    ``pole_radius`` is the largest closed-loop pole modulus with the frozen θ̂(t) of
    ``controller`` (method §14; NaN without one or for NMPC). ``yhat_<i>`` are mapped back
    to plant units; ``x`` becomes ``x_dev`` in scaled units (A12); θ̂ stays in the
    controller's units (docs/data.md).
    """
    df = result.to_frame()
    if controller is None:
        df["pole_radius"] = float("nan")
    else:
        df["pole_radius"] = pole_radius_series(controller, result.theta)
    if scaling == Scaling():
        return df
    yhat = [c for c in df.columns if c.startswith("yhat_")]
    df[yhat] = df[yhat] * scaling.y_scale + scaling.y_offset
    return df.rename(columns={"x": "x_dev"})
