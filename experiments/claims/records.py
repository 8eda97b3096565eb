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

import numpy as np
from omegaconf import DictConfig

from experiments.claims.thresholds import thresholds
from nlgpc.loop import Result
from nlgpc.metrics import OffsetWindow, at_bound, segment_offsets, segments


def window_metrics(cfg: DictConfig, result: Result) -> dict[str, float]:
    """Post-start-up metrics of one run (module docstring: Windows)."""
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


def run_record(cfg: DictConfig, result: Result, row: dict[str, Any]) -> dict[str, Any]:
    """The SPEC §13 metrics row of one run, plus its windowed metrics and thresholds."""
    rec = dict(row)
    rec["lam"] = float(cfg.controller.lam)
    rec["forgetting"] = float(cfg.estimator.forgetting)
    rec["orders"] = str(cfg.controller.orders) if cfg.controller.kind == "gpc" else ""
    rec.update(window_metrics(cfg, result))
    rec.update(thresholds(cfg))
    return rec
