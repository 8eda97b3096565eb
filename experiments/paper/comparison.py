"""The comparison figures: NLGPC and GPC on the same axes, model by model.

:func:`draw_comparison` draws, for one of models 1–4, the runs of
:data:`experiments.paper.registry.COMPARISONS` on the same axes
(``figures/compare_model<k>.png``): NLGPC, GPC at Table 1's tuning and, where that
leaves the envelope, GPC at the best λ of the sweep.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from .draw import ABOVE, Trace, draw_run, first_change, time_axis, zoom_limits
from .stored import Run
from .style import RUN_COLORS


def _run_label(run: Run) -> str:
    label = f"{run.controller.upper()} λ = {run.settings.lam:g} ({run.name})"
    if run.stopped_at is not None:
        label += f", stopped at t={run.stopped_at}"
    return label


def draw_comparison(plant: str, runs: Sequence[Run]) -> Figure:
    """NLGPC and GPC on ``plant`` on the same axes (and GPC at the best λ, if registered)."""
    if not runs:
        raise ValueError(f"{plant}: no runs to compare")
    first = runs[0]
    t0, step, x_label = time_axis(first)
    w = first.data["w"].to_numpy()
    traces = []
    for run, color in zip(runs, RUN_COLORS, strict=False):
        t, _, _ = time_axis(run)
        y, u = run.data["y"].to_numpy(), run.data["u"].to_numpy()
        stop = None if run.stopped_at is None else run.stopped_at * step
        traces.append(Trace(t, y, u, _run_label(run), color, 1.0, color, 0.8, stop=stop))
    limits, notes = {}, []
    finished = [tr for tr in traces if tr.stop is None]
    if finished:  # the axes show the runs that finished; a blow-up would squash them
        t_post = first_change(w) * step
        ts = np.concatenate([tr.t for tr in finished])
        for name, ref in (("y", w), ("u", None)):
            v = np.concatenate([getattr(tr, name) for tr in finished])
            ref_v = v[ts >= t_post] if ref is None else ref
            lim = zoom_limits(ts, v, ref_v, t_post)
            if lim is None:
                lo = float(min(v.min(), ref_v.min()))
                hi = float(max(v.max(), ref_v.max()))
                pad = 0.06 * ((hi - lo) or 1.0)
                lim = (lo - pad, hi + pad)
            else:
                text = (
                    f"zoomed on the tracking after t = {t_post:g}; the start-up reaches "
                    f"{v.min():.3g} to {v.max():.3g}"
                )
                notes.append((name, 0.03, text, "zoom-note"))
            limits[name] = lim
    number = plant.replace("model", "")
    seeds = sorted({str(r.settings.seed) for r in runs})
    noises = sorted({r.noise() for r in runs})
    c = first.settings
    return draw_run(
        traces,
        (t0, w),
        kind=first.kind,
        step=step,
        x_label=x_label,
        x_max=first.samples * step,
        title=f"Model {number}: NLGPC and GPC on the same axes",
        subtitle=(
            f"N1={c.N1}, N2={c.N2}, Nu={c.Nu} (λ in the legend); {'; '.join(noises)}; "
            f"seed {', '.join(seeds)}; setpoint preview (A17): {'on' if first.preview else 'off'}"
        ),
        legend={
            **ABOVE,
            "loc": "lower left",
            "bbox_to_anchor": (0.0, 1.0),
            "ncols": 2,
            "fontsize": 7,
        },
        preview=first.horizon if first.preview else None,
        limits=limits,
        notes=notes,
        top=0.80,
    )
