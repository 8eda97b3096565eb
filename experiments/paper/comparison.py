"""The comparison figures: NLGPC and GPC on the same axes, model by model.

:func:`draw_comparison` draws, for one of models 1–4, the runs of
:data:`experiments.paper.registry.COMPARISONS` on the same axes
(``figures/compare_model<k>.png``): NLGPC, GPC at Table 1's tuning and, where that
leaves the envelope, GPC at the best λ of the sweep.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from .draw import first_change, held, mark_preview, time_axis, zoom_limits
from .stored import Run
from .style import LABELS, RUN_COLORS, STYLE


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
    y_label, u_label, _ = LABELS[first.kind]
    with plt.style.context(STYLE, after_reset=True):
        fig, (ax_y, ax_u) = plt.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": (3, 2)})
        t0, step, x_label = time_axis(first)
        w = first.data["w"].to_numpy()
        mark_preview(first, ax_y, step)
        w_t, w_h = held(t0, w, step)
        ax_y.step(w_t, w_h, where="post", ls="--", lw=0.9, color="0.35", label="setpoint w")
        finished = []
        for run, color in zip(runs, RUN_COLORS, strict=False):
            t, _, _ = time_axis(run)
            y = run.data["y"].to_numpy()
            ax_y.plot(t, y, color=color, lw=1.0, label=_run_label(run))
            u_t, u = held(t, run.data["u"].to_numpy(), step)
            ax_u.step(u_t, u, where="post", color=color, lw=0.8)
            if run.stopped_at is None:
                finished.append((t, y, run.data["u"].to_numpy()))
            else:
                for ax in (ax_y, ax_u):
                    ax.axvline(run.stopped_at * step, color=color, lw=0.8, ls="-.")
        if finished:  # the axes show the runs that finished; a blow-up would squash them
            t_post = first_change(first) * step
            ts = np.concatenate([t for t, _, _ in finished])
            for ax, k, ref in ((ax_y, 1, w), (ax_u, 2, None)):
                v = np.concatenate([f[k] for f in finished])
                ref_v = v[ts >= t_post] if ref is None else ref
                lim = zoom_limits(ts, v, ref_v, t_post)
                if lim is None:
                    lo = float(min(v.min(), ref_v.min()))
                    hi = float(max(v.max(), ref_v.max()))
                    pad = 0.06 * ((hi - lo) or 1.0)
                    lim = (lo - pad, hi + pad)
                else:
                    ax.text(
                        0.005,
                        0.03,
                        f"zoomed on the tracking after t = {t_post:g}; the start-up reaches "
                        f"{v.min():.3g} to {v.max():.3g}",
                        transform=ax.transAxes,
                        fontsize=7,
                        color="0.3",
                        gid="zoom-note",
                    )
                ax.set_ylim(*lim)
        ax_u.set_xlim(0, first.samples * step)
        ax_u.set_xlabel(x_label)
        ax_y.set_ylabel(y_label)
        ax_u.set_ylabel(u_label)
        ax_y.legend(
            loc="lower left", bbox_to_anchor=(0.0, 1.0), ncols=2, borderaxespad=0.2, fontsize=7
        )
        number = plant.replace("model", "")
        fig.suptitle(f"Model {number}: NLGPC and GPC on the same axes", x=0.5, y=0.985)
        seeds = sorted({str(r.settings.seed) for r in runs})
        noises = sorted({r.noise() for r in runs})
        c = first.settings
        fig.text(
            0.5,
            0.945,
            f"N1={c.N1}, N2={c.N2}, Nu={c.Nu} (λ in the legend); {'; '.join(noises)}; "
            f"seed {', '.join(seeds)}; setpoint preview (A17): {'on' if first.preview else 'off'}",
            ha="center",
            va="top",
            fontsize=7.5,
            gid="subtitle",
        )
        fig.subplots_adjust(top=0.80)
    return fig
