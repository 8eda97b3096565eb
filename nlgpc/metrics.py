"""Per-run metrics of SPEC §13.

Error metrics are sums over samples of the setpoint error ``e = w − y`` in
plant units. A run stopped by the envelope rule has ``iae = ise = +inf`` (an
explicit infinity, never NaN) and ``unstable = True``.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from nlgpc.loop import Result

Array = NDArray[np.float64]

OFFSET_WINDOW = 10  # samples over which a segment's steady-state offset is averaged
SETTLE_BAND = 0.05  # settling band, fraction of the step


def segments(w: Array) -> list[tuple[int, int]]:
    """``(start, end)`` of each constant-setpoint segment (end exclusive); none for empty ``w``."""
    if w.size == 0:  # a run stopped at t = 0 has no samples, hence no segment
        return []
    change = np.flatnonzero(np.diff(w) != 0) + 1
    edges = [0, *change.tolist(), w.size]
    return list(itertools.pairwise(edges))


def offset_window_end(start: int, end: int, total: int, lead: int) -> int:
    """Where a segment's offset window ends: ``lead`` samples before the next change.

    With setpoint preview the controller starts acting ``N2`` samples before a
    change and the output moves ``d + 1`` samples after, so the segment is
    undisturbed up to ``end − (N2 − d − 1)``; the last segment runs to the end.
    """
    if end >= total:
        return end
    return max(start + 1, end - lead)


def compute_metrics(result: Result, *, d: int = 0, preview: bool = True) -> dict[str, float]:
    """SPEC §13 metrics of one run as a flat dict (one CSV row).

    Parameters
    ----------
    result
        The closed-loop run.
    d
        Dead time of the controller's model (for the offset window).
    preview
        Whether the setpoint was previewed (A17).
    """
    N2 = result.horizon[1]
    lead = (N2 - d - 1) if preview else 0
    w_full = result.w
    y, u = result.y, result.u
    n_run = y.size
    out: dict[str, float] = {}
    e = w_full[:n_run] - y
    if result.unstable:
        out["iae"] = out["ise"] = np.inf
    else:
        out["iae"] = float(np.abs(e).sum())
        out["ise"] = float((e**2).sum())
    offsets, overs, settles = [], [], []
    total = result.samples
    w_sched = w_full
    for start, end in segments(w_sched):
        if end > n_run:
            break
        stop = offset_window_end(start, end, total, lead)
        win = slice(max(start, stop - OFFSET_WINDOW), stop)
        offsets.append(float(np.mean(e[win])))
        if start == 0:
            continue
        step = w_sched[start] - w_sched[start - 1]
        seg = y[start:stop] - w_sched[start]
        overs.append(float(max(0.0, np.max(seg * np.sign(step))) / abs(step)))
        outside = np.flatnonzero(np.abs(seg) > SETTLE_BAND * abs(step))
        settles.append(0.0 if outside.size == 0 else float(outside[-1] + 1))
        if outside.size and outside[-1] == seg.size - 1:
            settles[-1] = np.inf
    if result.unstable or not offsets:
        out["max_abs_offset"] = np.inf
        out["mean_abs_offset"] = np.inf
    else:
        out["max_abs_offset"] = float(np.max(np.abs(offsets)))
        out["mean_abs_offset"] = float(np.mean(np.abs(offsets)))
    out["max_overshoot"] = float(max(overs)) if overs and not result.unstable else np.inf
    out["max_settling"] = float(max(settles)) if settles and not result.unstable else np.inf
    du = np.diff(u)
    out["tv_u"] = float(np.abs(du).sum())
    out["max_abs_u"] = float(np.max(np.abs(u))) if u.size else 0.0
    lo, hi = result.bounds
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    at_bound = (u <= lo + tol) | (u >= hi - tol)
    out["sat_frac"] = float(at_bound.mean()) if u.size else 0.0
    out["unstable"] = float(result.unstable)
    out["unstable_at"] = float(result.unstable_at)
    out["samples_run"] = float(n_run)
    if result.true_theta is not None and result.theta.shape[0]:
        out["theta_err"] = float(np.linalg.norm(result.theta[-1] - result.true_theta))
    else:
        out["theta_err"] = np.nan
    for key, val in result.counters.items():
        out[key] = float(val)
    return out
