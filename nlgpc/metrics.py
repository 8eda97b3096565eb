"""Per-run metrics of method §13 (docs/method.md).

Error metrics are sums over samples of the setpoint error ``e = w − y`` in
plant units. A run stopped by the envelope rule has ``iae = ise = +inf`` (an
explicit infinity, never NaN) and ``unstable = True``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nlgpc.loop import Result
from nlgpc.noise import NOISE_K, OFFSET_FLOOR

Array = NDArray[np.float64]

OFFSET_WINDOW = 10  # samples over which a segment's steady-state offset is averaged
SETTLE_ALLOWANCE = 10  # samples after a change's effect (d + 1) before its offset window may open
SETTLE_BAND = 0.05  # settling band, fraction of the step ...
SETTLE_NOISE_K = 4.0  # ... or this many noise standard deviations, whichever is wider

NO_STEADY_WINDOW = "no steady window"


def segments(w: Array) -> list[tuple[int, int]]:
    """``(start, end)`` of each constant-setpoint segment (end exclusive); none for empty ``w``."""
    if w.size == 0:  # a run stopped at t = 0 has no samples, hence no segment
        return []
    change = np.flatnonzero(np.diff(w) != 0) + 1
    edges = [0, *change.tolist(), w.size]
    return list(itertools.pairwise(edges))


def offset_lead(N2: int, d: int, preview: bool) -> int:
    """Samples between the end of a segment's offset window and the next change.

    With setpoint preview (A17) the controller first sees a change ``N2`` samples
    ahead, and its input moves the output ``d + 1`` samples later.
    """
    return (N2 - d - 1) if preview else 0


@dataclass(frozen=True)
class OffsetWindow:
    """Where each setpoint segment's steady-state offset is measured (method §13).

    The window holds the ``length`` samples that end where the controller's
    anticipation of the next change can first reach the output (``lead``
    samples before the change; the last segment runs to the end of the
    schedule). It is *steady* only if it opens at least ``settle`` samples
    after the segment's own change (its effect arrives ``d + 1`` samples after
    it, then ``SETTLE_ALLOWANCE`` samples of settling). A segment too short
    for that, e.g. a horizon ``N2`` near the setpoint period with preview on,
    has no steady window: its offset is not measured (NaN), never a
    transient value passed off as an offset.

    Attributes
    ----------
    lead
        Samples between the window's end and the next change (:func:`offset_lead`).
    settle
        Samples after a change before a window may open (``d + 1 + SETTLE_ALLOWANCE``).
    length
        Samples averaged.
    """

    lead: int = 0
    settle: int = 1 + SETTLE_ALLOWANCE
    length: int = OFFSET_WINDOW

    @classmethod
    def for_loop(cls, N2: int, d: int, preview: bool) -> OffsetWindow:
        """The window of a controller with horizon ``N2``, dead time ``d`` and preview."""
        return cls(lead=offset_lead(N2, d, preview), settle=d + 1 + SETTLE_ALLOWANCE)

    @classmethod
    def of(cls, result: Result) -> OffsetWindow:
        """The window of the controller behind ``result``."""
        return cls.for_loop(result.horizon[1], result.d, result.preview)

    def span(self, start: int, end: int, total: int) -> tuple[int, int] | None:
        """``(begin, stop)`` of the segment ``[start, end)``'s window, or None if not steady.

        ``total`` is the length of the whole schedule: the segment that reaches it
        has no next change, so its window ends with it.
        """
        stop = end if end >= total else end - self.lead
        begin = stop - self.length
        if begin < start + self.settle:
            return None
        return begin, stop

    def reason(self, start: int, end: int) -> str:
        """Why the segment ``[start, end)`` has no steady window (for the metrics' note)."""
        return (
            f"{NO_STEADY_WINDOW}: the segment at t = {start} has {end - start} samples, "
            f"fewer than the {self.settle} of settling + {self.length} of window + {self.lead} "
            "of preview lead"
        )


def segment_offsets(
    e: Array, w: Array, samples: int, window: OffsetWindow, first: int = 0
) -> list[tuple[int, float]]:
    """``(start, offset)`` of each setpoint segment of ``w`` starting at or after ``first``.

    The offset is the mean of the error ``e`` over the segment's steady
    :class:`OffsetWindow`; a segment without one is left out (see
    :func:`unmeasured_segments`). ``samples`` is the length of the whole schedule.
    """
    out = []
    for start, end in segments(w):
        if start < first:
            continue
        span = window.span(start, end, samples)
        if span is not None:
            out.append((start, float(np.mean(e[span[0] : span[1]]))))
    return out


def unmeasured_segments(
    w: Array, samples: int, window: OffsetWindow, first: int = 0
) -> list[tuple[int, int]]:
    """``(start, end)`` of the segments at or after ``first`` that have no steady window."""
    return [
        (start, end)
        for start, end in segments(w)
        if start >= first and window.span(start, end, samples) is None
    ]


def noise_std(e: Array, w: Array, samples: int, window: OffsetWindow) -> float:
    """Pooled standard deviation of the error about each steady window's mean.

    The noise level behind the settling band: within a steady window the error
    is offset plus noise, so its spread about the window mean is the noise
    (ddof = 1 per window). 0 if no window has two samples.
    """
    ss, dof = 0.0, 0
    for start, end in segments(w):
        span = window.span(start, end, samples)
        if span is None or span[1] > e.size:
            continue
        seg = e[span[0] : span[1]]
        if seg.size > 1:
            ss += float(np.sum((seg - seg.mean()) ** 2))
            dof += seg.size - 1
    return math.sqrt(ss / dof) if dof else 0.0


def settling_band(step: float, sigma: float) -> float:
    """Half-width of the settling band: ``max(SETTLE_BAND·|step|, SETTLE_NOISE_K·σ)``.

    A fixed 5 % band is as narrow as the paper's noise, so no noisy run would
    ever settle; ``SETTLE_NOISE_K = 4`` standard deviations leave a settled
    sample outside the band with probability ~6e-5 (Gaussian).
    """
    return max(SETTLE_BAND * abs(step), SETTLE_NOISE_K * sigma)


def at_bound(u: Array, bounds: tuple[float, float]) -> NDArray[np.bool_]:
    """Samples where the input sits on a bound (to a relative 1e-9 of the bounds' size)."""
    lo, hi = bounds
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    return (u <= lo + tol) | (u >= hi - tol)


def locked_at_bound(u: Array, bounds: tuple[float, float], schedule: Array) -> bool:
    """Whether the input ends locked on one bound: saturated and unmoved through the last
    setpoint change to the end of the run (every sample of the last two segments; with a
    single segment, the last half of the run).

    A loop whose input stays on a bound while the setpoint changes under it is no
    longer controlling (e.g. an estimator frozen by the dead zone while Δu = 0 on the
    bound, method §4); an input that only rests on a bound for part of a segment, as
    the CSTR's Fi does at 473 K, is not locked.
    """
    n = u.size
    if n == 0 or n < schedule.size:  # a run stopped early is unstable, not locked
        return False
    segs = segments(schedule)
    first = segs[-2][0] if len(segs) > 1 else n // 2
    tail = u[first:]
    if tail.size == 0:
        return False
    lo, hi = bounds
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    return bool(np.all(tail <= lo + tol) or np.all(tail >= hi - tol))


def compute_metrics(
    result: Result,
    *,
    d: int | None = None,
    preview: bool | None = None,
    offset_threshold: float | None = None,
    adaptive: bool | None = None,
) -> dict[str, Any]:
    """Method §13 metrics of one run as a flat dict (one CSV row), with its status.

    Parameters
    ----------
    result
        The closed-loop run.
    d, preview
        Override the run's own controller dead time and setpoint preview (A17),
        which place the offset windows; ``None`` takes them from ``result``.
    offset_threshold
        The offset the run may keep and still count as tracking, for its status:
        :func:`nlgpc.noise.offset_threshold` of the plant's ``A``, noise variance
        and setpoint span (what the experiments use). ``None`` takes
        :func:`measured_offset_threshold`, a figure from the run alone.
    adaptive
        Whether the run estimated its model (for the ``frozen`` status); ``None``:
        whether it has an estimator's dead-zone record (``result.dead_zone``).

    Returns
    -------
    dict
        Numbers, plus ``offset_note`` (a string: empty, or which segments had no
        steady window), then ``offset_threshold`` and ``status``
        (:func:`run_status`, one word of :data:`STATUSES`). ``max_abs_offset`` is
        ``inf`` for an unstable run and NaN when no segment has a steady window.
    """
    d = result.d if d is None else d
    preview = result.preview if preview is None else preview
    window = OffsetWindow.for_loop(result.horizon[1], d, preview)
    w = result.w
    y, u = result.y, result.u
    n_run = y.size
    out: dict[str, Any] = {}
    e = w - y
    if result.unstable:
        out["iae"] = out["ise"] = np.inf
    else:
        out["iae"] = float(np.abs(e).sum())
        out["ise"] = float((e**2).sum())
    offsets = segment_offsets(e, w, result.samples, window)
    sigma = noise_std(e, w, result.samples, window)
    overs, settles = [], []
    for start, end in segments(w):
        if start == 0:
            continue
        span = window.span(start, end, result.samples)
        if span is None:
            continue
        stop = span[1]
        step = w[start] - w[start - 1]
        seg = y[start:stop] - w[start]
        overs.append(float(max(0.0, np.max(seg * np.sign(step))) / abs(step)))
        outside = np.flatnonzero(np.abs(seg) > settling_band(step, sigma))
        settles.append(0.0 if outside.size == 0 else float(outside[-1] + 1))
        if outside.size and outside[-1] == seg.size - 1:
            settles[-1] = np.inf
    missing = unmeasured_segments(w, result.samples, window)
    if result.unstable:
        out["max_abs_offset"] = out["mean_abs_offset"] = np.inf
    elif not offsets:
        out["max_abs_offset"] = out["mean_abs_offset"] = np.nan
    else:
        mags = [abs(o) for _, o in offsets]
        out["max_abs_offset"] = float(np.max(mags))
        out["mean_abs_offset"] = float(np.mean(mags))
    out["offset_segments"] = float(len(offsets))
    out["offset_unmeasured"] = 0.0 if result.unstable else float(len(missing))
    if result.unstable:
        out["offset_note"] = ""
    elif missing:
        s0, e0 = missing[0]
        out["offset_note"] = (
            f"{len(missing)} of {len(missing) + len(offsets)} segments unmeasured, "
            + window.reason(s0, e0)
        )
    else:
        out["offset_note"] = ""
    out["noise_std"] = sigma
    if result.unstable:
        out["max_overshoot"] = out["max_settling"] = np.inf
    else:
        out["max_overshoot"] = float(max(overs)) if overs else np.nan
        out["max_settling"] = float(max(settles)) if settles else np.nan
    du = np.diff(u)
    out["tv_u"] = float(np.abs(du).sum())
    out["max_abs_u"] = float(np.max(np.abs(u))) if u.size else 0.0
    out["sat_frac"] = float(at_bound(u, result.bounds).mean()) if u.size else 0.0
    out["locked"] = float(locked_at_bound(u, result.bounds, result.schedule))
    out["unstable"] = float(result.unstable)
    out["unstable_at"] = float(result.unstable_at)
    out["samples_run"] = float(n_run)
    if result.true_theta is not None and result.theta.shape[0]:
        with np.errstate(over="ignore", invalid="ignore"):  # a huge θ gives inf, not a warning
            out["theta_err"] = float(np.linalg.norm(result.theta[-1] - result.true_theta))
    else:
        out["theta_err"] = np.nan
    for key, val in result.counters.items():
        out[key] = float(val)
    if offset_threshold is None:
        offset_threshold = measured_offset_threshold(result.schedule, sigma, window.length)
    out["offset_threshold"] = float(offset_threshold)
    out["status"] = run_status(
        out,
        offset_threshold=float(offset_threshold),
        adaptive=result.dead_zone is not None if adaptive is None else adaptive,
        trouble=result.reason.startswith("estimator"),
    )
    return out


def measured_offset_threshold(schedule: Array, sigma: float, window: int = OFFSET_WINDOW) -> float:
    """An offset threshold from the run alone, when the plant's noise model is not given.

    ``max(NOISE_K · σ̂ / √window, OFFSET_FLOOR · span)``: the white-noise bound of
    :func:`nlgpc.noise.offset_threshold` (a lower bound of the open-loop figure)
    with the measured noise σ̂ (:func:`noise_std`), and the floor that keeps a
    noise-free run from being flagged for round-off (``span``: highest minus
    lowest setpoint of ``schedule``; for a constant one, ``max(1, |w|)``, as the
    experiments take it).
    """
    w = np.asarray(schedule, dtype=float)
    span = (float(np.ptp(w)) or max(1.0, abs(float(w[0])))) if w.size else 1.0
    return max(NOISE_K * sigma / math.sqrt(window), OFFSET_FLOOR * span)


STATUSES = ("ok", "unstable", "estimator", "frozen", "saturated", "unsettled", "offset")
"""The words of :func:`run_status` (``ok``, then the others most severe first)."""


def run_status(
    metrics: dict[str, Any],
    *,
    offset_threshold: float,
    adaptive: bool,
    trouble: bool = False,
) -> str:
    """One word for what a run did (method §13), the first that applies of:

    ``unstable``
        stopped: the output left the envelope or the numbers went non-finite;
    ``estimator``
        the estimator rejected an update (covariance or numerical trouble);
    ``frozen``
        adaptive, but the estimator never updated (e.g. every update fell in the
        dead zone): the loop never learnt its model;
    ``saturated``
        the input ended locked on one bound, unmoved through the last setpoint
        change (:func:`locked_at_bound`): the loop no longer controls;
    ``unsettled``
        a segment had no steady window, so its offset could not be measured;
    ``offset``
        the largest steady-state offset exceeds ``offset_threshold``
        (:func:`nlgpc.noise.offset_threshold`: what the noise explains);
    ``ok``
        none of these.
    """
    if metrics["unstable"]:
        return "unstable"
    if trouble or metrics.get("rejected_updates", 0.0) > 0:
        return "estimator"
    if adaptive and metrics.get("updates", 0.0) == 0:
        return "frozen"
    if metrics.get("locked", 0.0) > 0:
        return "saturated"
    off = metrics["max_abs_offset"]
    if math.isnan(off) or metrics.get("offset_unmeasured", 0.0) > 0:
        return "unsettled"
    if off > offset_threshold:
        return "offset"
    return "ok"


# --- Windowed metrics of the claims (appended; method §11) ----------------------------------


def window_metrics(result: Result) -> dict[str, float]:
    """Post-start-up metrics of one run, for the claims (method §11, §13).

    The post-start-up window is every sample from the first setpoint change on
    (the first segment is dominated by identification). Returns ``t_post``,
    ``iae_post``, ``offset_post`` (largest |segment offset| after the start-up,
    :class:`OffsetWindow` windows), ``mean_offset_post``, ``excursion_post``
    (how far y leaves the setpoint range, in ranges), ``max_abs_y``, the input
    activity near and between post-start-up changes (``act_change``,
    ``act_between``: mean |Δu| per sample in [c − N2, c + N2) and elsewhere),
    the dead-zone skips (``skips_counted``, ``skips_at_bound``: with u(t−d−1) on
    a bound) and ``in_bounds``. An unstable run, or one without a measurable
    post-start-up segment, has infinite error metrics.
    """
    w_sched = result.schedule  # the whole schedule, also for a run stopped early
    segs = segments(w_sched)
    t_post = segs[1][0] if len(segs) > 1 else 0
    y, u, n_run = result.y, result.u, result.y.size
    e = result.w - y
    d = result.d
    N2 = result.horizon[1]
    window = OffsetWindow.of(result)
    levels = np.asarray(sorted(set(w_sched.tolist())), dtype=float)
    span = float(levels[-1] - levels[0]) if levels.size > 1 else 1.0
    out: dict[str, float] = {"t_post": float(t_post)}

    offsets = [o for _, o in segment_offsets(e, result.w, result.samples, window, first=t_post)]
    if result.unstable or not offsets:
        out.update(iae_post=math.inf, offset_post=math.inf, excursion_post=math.inf)
        out["mean_offset_post"] = math.nan
    else:
        post = slice(t_post, n_run)
        out["iae_post"] = float(np.abs(e[post]).sum())
        out["offset_post"] = float(np.max(np.abs(offsets)))
        out["mean_offset_post"] = float(np.mean(offsets))
        above = y[post] - levels[-1]
        below = levels[0] - y[post]
        out["excursion_post"] = float(max(0.0, above.max(), below.max()) / span)
    out["max_abs_y"] = float(np.max(np.abs(y))) if n_run else math.nan

    # Input activity (C1): Σ|Δu| per sample in the 2·N2 samples around each post-start-up
    # change c, [c − N2, c + N2) (from when the preview first shows the change until the
    # horizon has passed it), and per sample everywhere else after the start-up.
    du = np.abs(np.diff(u, prepend=u[0] if n_run else 0.0))
    near = np.zeros(n_run, dtype=bool)
    for start, _ in segs:
        if start >= t_post and start > 0:
            near[max(t_post, start - N2) : min(n_run, start + N2)] = True
    far = np.zeros(n_run, dtype=bool)
    far[t_post:] = True
    far &= ~near
    out["act_change"] = float(du[near].mean()) if near.any() else math.nan
    out["act_between"] = float(du[far].mean()) if far.any() else math.nan

    # Dead zone (A8): the updates the estimator skipped (the loop records which), and how
    # many of them came while the input behind them, u(t−d−1), sat on a bound.
    lo, hi = result.bounds
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    skipped = np.zeros(n_run, dtype=bool) if result.dead_zone is None else result.dead_zone
    behind = np.zeros(n_run, dtype=bool)  # u(t−d−1) on a bound (at rest before t = 0)
    behind[d + 1 :] = at_bound(u, result.bounds)[: max(n_run - d - 1, 0)]
    out["skips_counted"] = float(skipped.sum())
    out["skips_at_bound"] = float((skipped & behind).sum())
    out["in_bounds"] = float(bool(n_run == 0 or (u.min() >= lo - tol and u.max() <= hi + tol)))
    return out
