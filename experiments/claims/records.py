"""One run → one record: the method §13 metrics row plus the claims' windowed metrics.

"Control quality" metrics use the *post-start-up* window: every sample from
the first setpoint change on (t >= 50 with the default schedule). The loops
start from θ̂0 = (b = 1, the rest 1e-3), so the first setpoint segment is
dominated by identification. Whole-run numbers (:func:`nlgpc.metrics.compute_metrics`)
are kept beside them. Steady-state offsets are the segment offsets of
:func:`nlgpc.metrics.segment_offsets` of the post-start-up segments; the metric
is their largest |value|.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from omegaconf import DictConfig

from nlgpc.loop import Result
from nlgpc.metrics import OffsetWindow, segments, window_metrics

from ..app.settings import settings
from ..app.steady import reachable
from .analysis import WINDOWS
from .thresholds import thresholds

Segment = tuple[int, float, tuple[float, ...]]  # start, setpoint level, offset per window


def run_record(
    cfg: DictConfig,
    result: Result,
    row: dict[str, Any],
    fields: tuple[dict[str, Any], dict[str, float]] | None = None,
) -> dict[str, Any]:
    """The method §13 metrics row of one run, plus its windowed metrics and thresholds.

    ``fields`` is :func:`config_fields` of ``cfg``, computed once for many seeds
    of one configuration (it does not depend on the seed).
    """
    tuning, limits = config_fields(cfg) if fields is None else fields
    rec = dict(row)
    rec.update(tuning)
    rec.update(window_metrics(result))
    rec.update(limits)
    rec["segs"] = segment_table(result)
    rec["iae_levels"] = level_iae(result, int(rec["t_post"]))
    return rec


def level_iae(result: Result, t_post: int) -> tuple[tuple[float, float], ...]:
    """``(level, IAE)`` per setpoint level: Σ|w − y| over the post-start-up samples whose
    setpoint is that level (``results/claims_by_level.csv``); inf for an unstable run."""
    levels = sorted(set(result.schedule.tolist()))
    if result.unstable:
        return tuple((float(lev), float("inf")) for lev in levels)
    e = np.abs(result.w - result.y)[t_post:]
    w = result.w[t_post:]
    return tuple((float(lev), float(e[w == lev].sum())) for lev in levels)


def segment_table(result: Result) -> tuple[Segment, ...]:
    """Every setpoint segment of a run that ran to the end: ``(start, level, offsets)``.

    ``offsets`` holds the segment's signed offset (mean of w − y over its
    :class:`~nlgpc.metrics.OffsetWindow`) for each window length of
    :data:`experiments.claims.analysis.WINDOWS` (X2), NaN where the segment has no
    steady window of that length. An unstable run has none (its offsets are inf).
    The claims re-judge these without new runs.
    """
    if result.unstable:
        return ()
    base = OffsetWindow.of(result)
    wins = [OffsetWindow(base.lead, base.settle, length) for length in WINDOWS]
    e = result.w - result.y
    out = []
    for start, end in segments(result.schedule):
        offs = []
        for win in wins:
            span = win.span(start, end, result.samples)
            offs.append(np.nan if span is None else float(np.mean(e[span[0] : span[1]])))
        out.append((int(start), float(result.schedule[start]), tuple(offs)))
    return tuple(out)


def is_deterministic(cfg: DictConfig) -> bool:
    """Whether a run's outcome cannot depend on its seed
    (:attr:`experiments.app.settings.Settings.deterministic`: no plant noise)."""
    return settings(cfg).deterministic


def config_fields(cfg: DictConfig, exp: Any = None) -> tuple[dict[str, Any], dict[str, float]]:
    """The record's fields that come from the configuration alone: the tuning
    (``lam``, ``forgetting``, ``orders``), whether the run is deterministic, the
    thresholds of the run's plant and, for a run with a disturbance (``exp``, the built
    experiment, given), the outputs a constant input can reach after it
    (``reach_lo``, ``reach_hi``: :func:`experiments.app.steady.reachable`)."""
    s = settings(cfg)
    tuning = {
        "lam": s.lam,
        "forgetting": s.forgetting,  # nan: fixed model
        "orders": s.orders,
        "deterministic": s.deterministic,
    }
    limits = thresholds(cfg)
    if exp is not None and s.disturbed:
        limits["reach_lo"], limits["reach_hi"] = reachable(exp, s.samples - 1)
    return tuning, limits
