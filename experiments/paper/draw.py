"""The paper's layout for one stored run: the setpoint and the output above, the input below.

:func:`draw` draws a :class:`~experiments.paper.stored.Run` as the paper does: the
setpoint (dashed) and the output above, the input below (a zero-order-hold step plot).
The subtitle states the tuning, the noise and the seed; the samples in which the
controller already sees the next setpoint (A17 preview) are shaded. Where the
start-up transient would squash the tracking, the panel is zoomed on the tracking
and a small panel shows the whole run. The CSTR's time axis is in minutes. A run
that stopped (the plant left its envelope) is marked with a vertical line and the
reason; the axis still spans the full run. The helpers here (the time axis, the
held signals, the marks, the zoom rule) serve the comparison and band figures too.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from .registry import EXPERIMENTS
from .stored import Run, stop_annotation
from .style import LABELS, PREVIEW_COLOR, STOP_COLOR, STYLE

# The tracking panel is zoomed when the whole run's output range exceeds the range after the
# start-up (setpoints included) by this factor; the inset then shows the whole run.
ZOOM_FACTOR = 3.0


def title(run: Run) -> str:
    """The figure's title: the caption with its figure number."""
    return EXPERIMENTS[run.name].heading


def held(t: np.ndarray, v: np.ndarray, step: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Step-plot data of a zero-order-hold signal: each value held until the next sample."""
    if t.size == 0:
        return t, v
    return np.append(t, t[-1] + step), np.append(v, v[-1])


def time_axis(run: Run) -> tuple[np.ndarray, float, str]:
    """The time axis of ``run``: values, the length of one sample on it, and its label."""
    t = run.data["t"].to_numpy(dtype=float)
    ts = run.minutes_per_sample
    if ts is None:
        return t, 1.0, "sample"
    return t * ts, ts, "time [min]"


def _mark_stop(run: Run, ax_y: plt.Axes, ax_u: plt.Axes, scale: float) -> None:
    """A vertical line at the sample where the run stopped, and the reason beside it."""
    note = stop_annotation(run)
    if note is None or run.stopped_at is None:
        return
    x = run.stopped_at * scale
    for ax in (ax_y, ax_u):
        ax.axvline(x, color=STOP_COLOR, lw=1.0, ls="-.")
    late = run.stopped_at > 0.6 * run.samples  # put the text where there is room
    ax_y.text(
        x + (-2 if late else 2) * scale,
        0.96,
        note,
        transform=ax_y.get_xaxis_transform(),
        ha="right" if late else "left",
        va="top",
        fontsize=8,
        color=STOP_COLOR,
        gid="stop-annotation",
    )


def setpoint_changes(w: np.ndarray) -> list[int]:
    """Sample indices at which the setpoint changes."""
    return (np.flatnonzero(np.diff(w) != 0) + 1).tolist()


def mark_preview(run: Run, ax: plt.Axes, scale: float) -> None:
    """Shade the N2 samples before each change, where the controller already sees it (A17)."""
    if not run.preview:
        return
    w = run.data["w"].to_numpy()
    for i, c in enumerate(setpoint_changes(w)):
        ax.axvspan(
            (c - run.horizon) * scale,
            c * scale,
            color=PREVIEW_COLOR,
            alpha=0.15,
            lw=0,
            label=f"next setpoint known (preview, N2 = {run.horizon})" if i == 0 else None,
            gid="preview",
        )


def zoom_limits(
    t: np.ndarray, v: np.ndarray, w: np.ndarray, t_post: float
) -> tuple[float, float] | None:
    """y limits on the tracking after ``t_post`` if the start-up would squash it, else None.

    The tracking range is that of ``v`` and the setpoints from ``t_post`` on; the
    whole run's range has to exceed it by :data:`ZOOM_FACTOR` for a zoom.
    """
    post = t >= t_post
    if not post.any() or not np.isfinite(v).all():
        return None
    lo = float(min(v[post].min(), w.min()))
    hi = float(max(v[post].max(), w.max()))
    span = hi - lo or 1.0
    if float(v.max() - v.min()) <= ZOOM_FACTOR * span:
        return None
    pad = 0.08 * span
    return lo - pad, hi + pad


def draw_bounds(ax_u: plt.Axes, bounds: tuple[float, float]) -> None:
    """The CSTR's feed-flow bounds as thin lines, both in view."""
    lo, hi = bounds
    ax_u.axhline(
        lo, color="0.2", lw=0.8, ls=(0, (1, 1)), zorder=1, label=f"Fi bounds {lo:.0f}, {hi:.0f}"
    )
    ax_u.axhline(hi, color="0.2", lw=0.8, ls=(0, (1, 1)), zorder=1)
    pad = 0.05 * (hi - lo)
    ax_u.set_ylim(lo - pad, hi + pad)
    ax_u.ticklabel_format(axis="y", style="plain")


def first_change(run: Run) -> float:
    changes = setpoint_changes(run.data["w"].to_numpy())
    return float(changes[0]) if changes else 0.0


def draw(run: Run) -> Figure:
    """The paper's layout for one run: setpoint and output above, the input below.

    When the start-up would squash the tracking (:func:`zoom_limits`), a small
    panel on top shows the whole run's output and the two panels below are
    zoomed on the tracking after the first setpoint change.
    """
    y_label, u_label, out_label = LABELS[run.kind]
    t, step, x_label = time_axis(run)
    w = run.data["w"].to_numpy()
    y = run.data["y"].to_numpy()
    u_raw = run.data["u"].to_numpy()
    t_post = first_change(run) * step
    zoom_y = zoom_limits(t, y, w, t_post) if run.stopped_at is None else None
    zoom_u = zoom_limits(t, u_raw, u_raw[t >= t_post], t_post) if zoom_y else None
    with plt.style.context(STYLE, after_reset=True):
        if zoom_y is None:
            fig, (ax_y, ax_u) = plt.subplots(
                2, 1, sharex=True, gridspec_kw={"height_ratios": (3, 2)}
            )
        else:
            fig, (ax_all, ax_y, ax_u) = plt.subplots(
                3, 1, sharex=True, gridspec_kw={"height_ratios": (1.2, 3, 2)}
            )
            ax_all.plot(t, y, color="C0", lw=0.7)
            ax_all.axhspan(*zoom_y, color="0.5", alpha=0.12, lw=0)
            ax_all.set_ylabel("whole run", fontsize=7.5)
            ax_all.tick_params(labelsize=7)
            ax_all.set_gid("startup-panel")
        w_t, w_h = held(t, w, step)
        mark_preview(run, ax_y, step)
        ax_y.step(w_t, w_h, where="post", ls="--", lw=0.9, color="0.35", label="setpoint w")
        ax_y.plot(t, y, color="C0", label=out_label)
        u_t, u = held(t, u_raw, step)
        ax_u.step(u_t, u, where="post", color="C1", lw=0.9, label="input Fi")
        if run.kind == "cstr":
            draw_bounds(ax_u, run.u_bounds)
            ax_u.legend(loc="upper right", ncols=2)
        if zoom_y is not None:
            ax_y.set_ylim(*zoom_y)
            ax_y.text(
                0.005,
                0.02,
                f"zoomed on the tracking after t = {t_post:g}; the panel above shows the "
                "start-up (shaded: this panel's range)",
                transform=ax_y.transAxes,
                fontsize=7,
                color="0.3",
                gid="zoom-note",
            )
        if zoom_u is not None:
            ax_u.set_ylim(*zoom_u)
            ax_u.text(
                0.005,
                0.03,
                f"start-up input from {u_raw.min():.3g} to {u_raw.max():.3g}, cut off here",
                transform=ax_u.transAxes,
                fontsize=7,
                color="0.3",
                gid="zoom-note",
            )
        _mark_stop(run, ax_y, ax_u, step)
        ax_u.set_xlim(0, run.samples * step)  # the full run, even when it stopped early
        ax_u.set_xlabel(x_label)
        ax_y.set_ylabel(y_label)
        ax_u.set_ylabel(u_label)
        # the legend sits above the panel, so it never covers the data
        legend_ax = ax_y if zoom_y is None else fig.axes[0]
        handles, labels = ax_y.get_legend_handles_labels()
        legend_ax.legend(
            handles,
            labels,
            loc="lower right",
            bbox_to_anchor=(1.0, 1.0),
            ncols=3,
            borderaxespad=0.2,
        )
        fig.suptitle(title(run), x=0.5, y=0.985)
        fig.text(0.5, 0.945, run.subtitle(), ha="center", va="top", fontsize=7.5, gid="subtitle")
    return fig
