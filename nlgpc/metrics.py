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


def offset_lead(N2: int, d: int, preview: bool) -> int:
    """Samples between the end of a segment's offset window and the next change.

    With setpoint preview (A17) the controller first sees a change ``N2`` samples
    ahead, and its input moves the output ``d + 1`` samples later.
    """
    return (N2 - d - 1) if preview else 0


def segment_offsets(
    e: Array, w: Array, samples: int, lead: int, first: int = 0
) -> list[tuple[int, float]]:
    """``(start, offset)`` of each setpoint segment of ``w`` starting at or after ``first``.

    The offset is the mean of the error ``e`` over the ``OFFSET_WINDOW`` samples
    that end :func:`offset_window_end` (SPEC §13). ``samples`` is the length of
    the whole schedule (the last segment runs to its end).
    """
    out = []
    for start, end in segments(w):
        if start < first:
            continue
        stop = offset_window_end(start, end, samples, lead)
        out.append((start, float(np.mean(e[max(start, stop - OFFSET_WINDOW) : stop]))))
    return out


def at_bound(u: Array, bounds: tuple[float, float]) -> NDArray[np.bool_]:
    """Samples where the input sits on a bound (to a relative 1e-9 of the bounds' size)."""
    lo, hi = bounds
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    return (u <= lo + tol) | (u >= hi - tol)


def compute_metrics(
    result: Result, *, d: int | None = None, preview: bool | None = None
) -> dict[str, float]:
    """SPEC §13 metrics of one run as a flat dict (one CSV row).

    Parameters
    ----------
    result
        The closed-loop run.
    d, preview
        Override the run's own controller dead time and setpoint preview (A17),
        which place the offset windows; ``None`` takes them from ``result``.
    """
    d = result.d if d is None else d
    preview = result.preview if preview is None else preview
    lead = offset_lead(result.horizon[1], d, preview)
    w = result.w
    y, u = result.y, result.u
    n_run = y.size
    out: dict[str, float] = {}
    e = w - y
    if result.unstable:
        out["iae"] = out["ise"] = np.inf
    else:
        out["iae"] = float(np.abs(e).sum())
        out["ise"] = float((e**2).sum())
    offsets = segment_offsets(e, w, result.samples, lead)
    overs, settles = [], []
    for start, end in segments(w):
        if start == 0:
            continue
        stop = offset_window_end(start, end, result.samples, lead)
        step = w[start] - w[start - 1]
        seg = y[start:stop] - w[start]
        overs.append(float(max(0.0, np.max(seg * np.sign(step))) / abs(step)))
        outside = np.flatnonzero(np.abs(seg) > SETTLE_BAND * abs(step))
        settles.append(0.0 if outside.size == 0 else float(outside[-1] + 1))
        if outside.size and outside[-1] == seg.size - 1:
            settles[-1] = np.inf
    if result.unstable or not offsets:
        out["max_abs_offset"] = np.inf
        out["mean_abs_offset"] = np.inf
    else:
        mags = [abs(o) for _, o in offsets]
        out["max_abs_offset"] = float(np.max(mags))
        out["mean_abs_offset"] = float(np.mean(mags))
    out["max_overshoot"] = float(max(overs)) if overs and not result.unstable else np.inf
    out["max_settling"] = float(max(settles)) if settles and not result.unstable else np.inf
    du = np.diff(u)
    out["tv_u"] = float(np.abs(du).sum())
    out["max_abs_u"] = float(np.max(np.abs(u))) if u.size else 0.0
    out["sat_frac"] = float(at_bound(u, result.bounds).mean()) if u.size else 0.0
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
