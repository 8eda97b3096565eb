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

import math
from typing import Any

from omegaconf import DictConfig

from experiments.claims.thresholds import thresholds
from nlgpc.loop import Result
from nlgpc.metrics import window_metrics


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
    return rec


def config_fields(cfg: DictConfig) -> tuple[dict[str, Any], dict[str, float]]:
    """The record's fields that come from the configuration alone: the tuning
    (``lam``, ``forgetting``, ``orders``) and the thresholds of the run's plant."""
    tuning = {
        "lam": float(cfg.controller.lam),
        "forgetting": float(cfg.estimator.get("forgetting", math.nan)),  # nan: fixed model
        "orders": str(cfg.controller.orders) if cfg.controller.kind == "gpc" else "",
    }
    return tuning, thresholds(cfg)
