"""The run plot's panels beyond y and u (:mod:`experiments.app.plot`): the input bounds and
the estimator's health (method §14)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

if TYPE_CHECKING:
    from matplotlib.axes import Axes


HEALTH_PANELS = {  # panel → the trajectory columns it draws (method §14)
    "cov": ("p_trace", "p_cond"),
    "update": ("dtheta",),
    "poles": ("pole_radius",),
}


def has_values(traj: pd.DataFrame, cols: Sequence[str]) -> bool:
    """The trajectory has one of ``cols`` with a finite value (a fixed model has no P)."""
    return any(
        c in traj.columns and np.isfinite(pd.to_numeric(traj[c], errors="coerce")).any()
        for c in cols
    )


def draw_health(ax: dict[str, Axes], traj: pd.DataFrame, t: np.ndarray) -> None:
    """The estimator's health panels: P's trace and condition (log), ‖Δθ̂‖ with the dead
    zone's skips, and the frozen loop's largest pole modulus against the unit circle."""
    if "cov" in ax:
        a = ax["cov"]
        for c, color, label in (("p_trace", "C0", "trace P"), ("p_cond", "C3", "cond P")):
            if c in traj.columns:
                a.step(t, traj[c], where="post", color=color, lw=1.0, label=label)
        a.set_yscale("log")
        a.set_ylabel("covariance P")
        a.legend(fontsize="x-small", loc="best")
    if "update" in ax:
        a = ax["update"]
        a.step(t, traj["dtheta"], where="post", color="C4", lw=1.0, label="‖θ̂(t) − θ̂(t−1)‖")
        if "dead_zone" in traj.columns and (traj["dead_zone"] == 1).any():
            skip = t[traj["dead_zone"].to_numpy() == 1]
            a.plot(skip, np.zeros(skip.size), "|", color="0.35", ms=6, label="dead zone skipped")
        a.set_ylabel("update size")
        a.legend(fontsize="x-small", loc="best")
    if "poles" in ax:
        a = ax["poles"]
        a.step(t, traj["pole_radius"], where="post", color="C5", lw=1.0, label="max |pole|")
        a.axhline(1.0, color="#b2182b", lw=0.8, ls=":", label="unit circle")
        a.set_ylabel("frozen loop ρ")
        a.legend(fontsize="x-small", loc="best")


def draw_bounds(
    ax: Axes, bounds: Sequence[float] | None, u: pd.Series, bands: pd.DataFrame | None
) -> None:
    """The input bounds as dotted lines; a bound far outside what u did is named, not drawn.

    A bound more than the span of u beyond it would squash u to a line: the view keeps
    to u and the legend gives the bound's value.
    """
    vals = u.to_numpy(float)
    if bands is not None:
        vals = np.r_[vals, bands["u_q10"].to_numpy(float), bands["u_q90"].to_numpy(float)]
    vals = vals[np.isfinite(vals)]
    if bounds is None or vals.size == 0:
        return
    lo_u, hi_u = float(vals.min()), float(vals.max())
    reach = max(hi_u - lo_u, 1e-12)
    shown, far = [], []
    for b in bounds:
        if b is None or not math.isfinite(float(b)):
            continue
        near = lo_u - reach <= float(b) <= hi_u + reach
        (shown if near else far).append(float(b))
    for i, b in enumerate(shown):
        ax.axhline(b, color="0.45", lw=0.8, ls=":", label="input bound" if i == 0 else None)
    if far:
        text = ", ".join(f"{b:g}" for b in far)
        ax.plot([], [], " ", label=f"bound{'s' if len(far) > 1 else ''} {text} (off the view)")
