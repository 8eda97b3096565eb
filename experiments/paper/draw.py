"""The one run plotter: a run's output and setpoint above, its input below, more panels below.

:func:`draw_run` lays out and draws every figure of a run's trajectories, its arguments
choosing the layout (the traces drawn over each other, a band, the panels, limits and
notes, the legend, the titles): the paper's layout of one stored run (:func:`draw`,
Figures 1–8), NLGPC and GPC on the same axes (:mod:`.comparison`), the band over the
seeds (:mod:`.band_figure`) and the plot of a run folder (:mod:`experiments.app.plot`,
with :func:`run_panels`: the pseudo-input, the estimates, the estimator's health).

:func:`draw` draws a :class:`~experiments.paper.stored.Run` as the paper does: the
setpoint (dashed) and the output above, the input below (zero-order hold); the
subtitle states the tuning, the noise and the seed; the samples in which the
controller already sees the next setpoint (A17 preview) are shaded. Where the start-up
would squash the tracking, the panel is zoomed and a small panel shows the whole run.
The CSTR's time axis is in minutes. A run that stopped (the plant left its envelope) is
marked with a vertical line and the reason; the axis still spans the full run.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .registry import EXPERIMENTS
from .stored import Run, stop_annotation
from .style import LABELS, PREVIEW_COLOR, STOP_COLOR, STYLE

# The tracking panel is zoomed when the whole run's output range exceeds the range after the
# start-up (setpoints included) by this factor; the inset then shows the whole run.
ZOOM_FACTOR = 3.0
NOTE = {"fontsize": 7, "color": "0.3"}  # a note in a panel's corner (zoom, bands)
SMALL_LEGEND = {"fontsize": "x-small", "loc": "best"}  # the legend of a panel of its own
ABOVE = {"loc": "lower right", "bbox_to_anchor": (1.0, 1.0), "borderaxespad": 0.2}  # the top


@dataclass(frozen=True)
class Trace:
    """One run's output and input on the figure (a comparison draws several).

    ``lw`` None: the style's width. ``hold``: u held one sample past the last (the
    zero-order hold); else drawn as steps to the last sample. ``stop``: where the run
    stopped on the time axis (a vertical line on every panel).
    """

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    label: str | None = None
    color: str = "C0"
    lw: float | None = None
    u_color: str = "C1"
    u_lw: float = 0.9
    u_label: str | None = None
    hold: bool = True
    stop: float | None = None


def title(run: Run) -> str:
    """The figure's title: the caption with its figure number."""
    return EXPERIMENTS[run.name].heading


def held(t: np.ndarray, v: np.ndarray, step: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Step-plot data of a zero-order-hold signal: each value held until the next sample."""
    if t.size == 0:
        return t, v
    return np.append(t, t[-1] + step), np.append(v, v[-1])


def time_axis(t: np.ndarray | Run, minutes: float | None = None) -> tuple[np.ndarray, float, str]:
    """The time axis of samples ``t`` (or of a run): values, one sample's length, the label.

    With ``minutes`` per sample (the CSTR's; a run's own) the axis is in minutes.
    """
    if isinstance(t, Run):
        t, minutes = t.data["t"].to_numpy(dtype=float), t.minutes_per_sample
    if minutes is None:
        return t, 1.0, "sample"
    return t * minutes, minutes, "time [min]"


def setpoint_changes(w: np.ndarray) -> list[int]:
    """Sample indices at which the setpoint changes."""
    return (np.flatnonzero(np.diff(w) != 0) + 1).tolist()


def first_change(w: np.ndarray) -> float:
    """The first sample at which the setpoint changes (0 if it never does): the tracking's
    start, after the start-up."""
    return float(next(iter(setpoint_changes(w)), 0))


def mark_preview(ax: Axes, w: np.ndarray, horizon: int, scale: float) -> None:
    """Shade the N2 samples before each change, where the controller already sees it (A17)."""
    for i, c in enumerate(setpoint_changes(w)):
        ax.axvspan(
            (c - horizon) * scale,
            c * scale,
            color=PREVIEW_COLOR,
            alpha=0.15,
            lw=0,
            label=f"next setpoint known (preview, N2 = {horizon})" if i == 0 else None,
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


def draw_bounds(
    ax: Axes, bounds: Sequence[float | None], name: str, u: np.ndarray | None = None
) -> None:
    """The input bounds as thin dotted lines, the first named ``<name> bounds …``.

    Without ``u`` both bounds are drawn and the view spans them (the CSTR's feed flow).
    With ``u`` (the values the input took) a bound more than u's span beyond it would
    squash u to a line: it is named in the legend, not drawn, and the view keeps to u.
    """
    finite = [float(b) for b in bounds if b is not None and math.isfinite(float(b))]
    far: list[float] = []
    if u is not None:
        u = u[np.isfinite(u)]
        if u.size == 0:
            return
        reach = max(float(u.max() - u.min()), 1e-12)
        far = [b for b in finite if not u.min() - reach <= b <= u.max() + reach]
    shown = [b for b in finite if b not in far]
    text = ", ".join(f"{b:g}" for b in shown)
    for i, b in enumerate(shown):
        label = f"{name} bound{'s' if len(shown) > 1 else ''} {text}" if i == 0 else None
        ax.axhline(b, color="0.2", lw=0.8, ls=(0, (1, 1)), zorder=1, label=label)
    if far:
        text = ", ".join(f"{b:g}" for b in far)
        ax.plot([], [], " ", label=f"bound{'s' if len(far) > 1 else ''} {text} (off the view)")
    if u is None:
        lo, hi = finite
        pad = 0.05 * (hi - lo)
        ax.set_ylim(lo - pad, hi + pad)
        ax.ticklabel_format(axis="y", style="plain")


def draw_run(
    traces: Sequence[Trace],
    setpoint: tuple[np.ndarray, np.ndarray],
    *,
    kind: str,
    step: float,
    x_label: str,
    x_max: float,
    title: str,
    subtitle: str,
    legend: Mapping[str, Any],
    bands: pd.DataFrame | None = None,
    panels: Sequence[Callable[[Axes], None]] = (),
    preview: int | None = None,
    startup: tuple[float, float] | None = None,
    bounds: tuple[Any, ...] | None = None,
    limits: Mapping[str, tuple[float, float]] | None = None,
    notes: Sequence[tuple[str, float, str, str]] = (),
    stop_note: str | None = None,
    u_legend: Mapping[str, Any] | None = None,
    figsize: tuple[float, float] | None = None,
    top: float | None = None,
) -> Figure:
    """A run's figure: setpoint and output above, the input below, then ``panels``.

    Parameters
    ----------
    traces
        The runs drawn over each other (y above, u below), the first the reference.
    setpoint
        Time axis and setpoint w, drawn held; ``preview`` N2 shades the samples before
        each change (:func:`mark_preview`).
    kind, step, x_label, x_max
        The plant's kind (axis labels, :data:`~.style.LABELS`); one sample's length on
        the time axis, its label and its end (the full run).
    title, subtitle, legend
        The titles; keywords of the output panel's legend, drawn above the top panel
        (:data:`ABOVE`).
    bands
        Quantiles ``y_q10 … u_q90`` over the seeds at ``bands["t"] * step``: the
        10–90 % band and the median, under the traces.
    panels
        Functions drawing one panel each below the input (:func:`run_panels`).
    startup
        A small panel on top with the first trace's whole output, these y limits of
        the output panel shaded.
    bounds, limits, notes, stop_note
        Arguments of :func:`draw_bounds` on the input panel; y limits per panel
        ``"y"``/``"u"``; notes ``(panel, height, text, gid)`` in a panel's lower left
        corner; the reason beside the first trace's stop line.
    u_legend, figsize, top
        The input panel's legend keywords (None: no legend), the figure size and the
        top of the panels (None: the style's).
    """
    y_label, u_label, _ = LABELS[kind]
    names = ["startup"] * (startup is not None) + ["y", "u"] + [f"p{i}" for i in range(len(panels))]
    heights = {"startup": 1.2, "y": 3}
    with plt.style.context(STYLE, after_reset=True):
        ratios = {"height_ratios": [heights.get(n, 2) for n in names]}
        fig, axes = plt.subplots(len(names), 1, sharex=True, gridspec_kw=ratios, figsize=figsize)
        ax = dict(zip(names, axes, strict=True))
        ax_y, ax_u = ax["y"], ax["u"]
        first = traces[0]
        if startup is not None:
            a = ax["startup"]
            a.plot(first.t, first.y, color="C0", lw=0.7)
            a.axhspan(*startup, color="0.5", alpha=0.12, lw=0)
            a.set_ylabel("whole run", fontsize=7.5)
            a.tick_params(labelsize=7)
            a.set_gid("startup-panel")
        if preview is not None:
            mark_preview(ax_y, setpoint[1], preview, step)
        w_t, w_h = held(*setpoint, step)
        ax_y.step(w_t, w_h, where="post", ls="--", lw=0.9, color="0.35", label="setpoint w")
        if bands is not None:
            _draw_bands(ax_y, ax_u, bands, step)
        for tr in traces:
            ax_y.plot(tr.t, tr.y, color=tr.color, lw=tr.lw, label=tr.label)
            u_t, u = held(tr.t, tr.u, step) if tr.hold else (tr.t, tr.u)
            ax_u.step(u_t, u, where="post", color=tr.u_color, lw=tr.u_lw, label=tr.u_label)
            if tr.stop is not None:  # one run's stop in the stop colour, an overlay's in its own
                color, lw = (STOP_COLOR, 1.0) if len(traces) == 1 else (tr.color, 0.8)
                for a in (ax_y, ax_u):
                    a.axvline(tr.stop, color=color, lw=lw, ls="-.")
        if bounds is not None:
            draw_bounds(ax_u, *bounds)
        for name, (lo, hi) in (limits or {}).items():
            ax[name].set_ylim(lo, hi)
        for name, height, text, gid in notes:
            ax[name].text(0.005, height, text, transform=ax[name].transAxes, gid=gid, **NOTE)
        if stop_note is not None and first.stop is not None:
            late = first.stop > 0.6 * x_max  # put the text where there is room
            at = {"ha": "right" if late else "left", "va": "top", "fontsize": 8}
            x, on_x = first.stop + (-2 if late else 2) * step, ax_y.get_xaxis_transform()
            ax_y.text(
                x, 0.96, stop_note, transform=on_x, color=STOP_COLOR, gid="stop-annotation", **at
            )
        for i, draw_panel in enumerate(panels):
            draw_panel(ax[f"p{i}"])
            if first.stop is not None:
                ax[f"p{i}"].axvline(first.stop, color=STOP_COLOR, lw=1.0, ls="-.")
        if u_legend is not None:
            ax_u.legend(**u_legend)
        axes[-1].set_xlim(0, x_max)  # the full run, even when it stopped early
        axes[-1].set_xlabel(x_label)
        ax_y.set_ylabel(y_label)
        ax_u.set_ylabel(u_label)
        handles, labels = ax_y.get_legend_handles_labels()  # above the panels: it never
        axes[0].legend(handles, labels, **legend)  # covers the data
        fig.suptitle(title, x=0.5, y=0.985)
        fig.text(0.5, 0.945, subtitle, ha="center", va="top", fontsize=7.5, gid="subtitle")
        if top is not None:
            fig.subplots_adjust(top=top)
        if panels:
            fig.align_ylabels(axes)
    return fig


def _draw_bands(ax_y: Axes, ax_u: Axes, q: pd.DataFrame, step: float) -> None:
    """The 10–90 % band and the median of y and u over the seeds."""
    t = q["t"].to_numpy(dtype=float) * step
    for ax, sig, color in ((ax_y, "y", "C0"), (ax_u, "u", "C1")):
        lo, mid, hi = (q[f"{sig}_q{k}"].to_numpy() for k in (10, 50, 90))
        steps = sig == "u"
        band = {"step": "post" if steps else None, "alpha": 0.25, "lw": 0}
        ax.fill_between(t, lo, hi, color=color, label="10–90 % of seeds", **band)
        style = {"lw": 0.9, "ls": ":", "drawstyle": "steps-post" if steps else "default"}
        ax.plot(t, mid, color=color, label="median", **style)


# --- the paper's layout of one stored run ------------------------------------------------------


def draw(run: Run) -> Figure:
    """The paper's layout for one run: setpoint and output above, the input below.

    When the start-up would squash the tracking (:func:`zoom_limits`), a small
    panel on top shows the whole run's output and the two panels below are
    zoomed on the tracking after the first setpoint change.
    """
    t, step, x_label = time_axis(run)
    w, y, u = (run.data[c].to_numpy() for c in ("w", "y", "u"))
    t_post = first_change(w) * step
    zoom_y = zoom_limits(t, y, w, t_post) if run.stopped_at is None else None
    zoom_u = zoom_limits(t, u, u[t >= t_post], t_post) if zoom_y else None
    limits, notes = {}, []
    if zoom_y is not None:
        limits["y"] = zoom_y
        text = f"zoomed on the tracking after t = {t_post:g}; the panel above shows the "
        notes.append(("y", 0.02, text + "start-up (shaded: this panel's range)", "zoom-note"))
    if zoom_u is not None:
        limits["u"] = zoom_u
        text = f"start-up input from {u.min():.3g} to {u.max():.3g}, cut off here"
        notes.append(("u", 0.03, text, "zoom-note"))
    stop = None if run.stopped_at is None else run.stopped_at * step
    cstr = run.kind == "cstr"
    return draw_run(
        [Trace(t, y, u, label=LABELS[run.kind][2], u_label="input Fi", stop=stop)],
        (t, w),
        kind=run.kind,
        step=step,
        x_label=x_label,
        x_max=run.samples * step,
        title=title(run),
        subtitle=run.subtitle(),
        legend={
            "loc": "lower right",
            "bbox_to_anchor": (1.0, 1.0),
            "ncols": 3,
            "borderaxespad": 0.2,
        },
        preview=run.horizon if run.preview else None,
        startup=zoom_y,
        bounds=(run.u_bounds, "Fi") if cstr else None,
        limits=limits,
        notes=notes,
        stop_note=stop_annotation(run),
        u_legend={"loc": "upper right", "ncols": 2} if cstr else None,
    )


# --- the panels of a run folder's plot (experiments.app.plot) ---------------------------------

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


def run_panels(traj: pd.DataFrame, t: np.ndarray, seed: str = "") -> list[Callable[[Axes], None]]:
    """The panels below u of a run's plot (:func:`_panel`), those the trajectory has values
    for; ``seed`` (``"seed 3"``) names the seed whose trajectory a band plot draws."""
    x = "x_dev" if "x_dev" in traj.columns else "x"
    has_x = x in traj.columns and not np.allclose(traj[x], traj["u"], equal_nan=True)
    names = ["x"] * has_x + ["theta"] * any(c.startswith("theta_") for c in traj.columns)
    names += [p for p, cols in HEALTH_PANELS.items() if has_values(traj, cols)]
    return [lambda ax, p=p: _panel(ax, p, traj, t, seed) for p in names]


def _panel(ax: Axes, panel: str, traj: pd.DataFrame, t: np.ndarray, seed: str) -> None:
    """One panel below u: the pseudo-input x (or its deviation) where it is not u itself
    (NLGPC), the estimates θ̂, P's trace and condition (log), ‖Δθ̂‖ with the dead zone's
    skips, or the frozen loop's largest pole modulus against the unit circle (method §14)."""
    legend = dict(SMALL_LEGEND)
    if panel == "x":
        x = "x_dev" if "x_dev" in traj.columns else "x"
        label = f"{x}, {seed}" if seed else x
        ax.step(t, traj[x], where="post", color="C2", lw=1.0, label=label)
        ax.set_ylabel("pseudo-input x" + (" (dev.)" if x == "x_dev" else ""))
    elif panel == "theta":
        thetas = [c for c in traj.columns if c.startswith("theta_")]
        for i, c in enumerate(thetas):
            color = matplotlib.colormaps["tab10"](i % 10)
            ax.step(t, traj[c], where="post", lw=0.9, color=color, label=c[6:])
        ax.set_ylabel(f"estimates θ̂ ({seed})" if seed else "estimates θ̂")
        legend["ncol"] = min(len(thetas), 6)
    elif panel == "cov":
        for c, color, label in (("p_trace", "C0", "trace P"), ("p_cond", "C3", "cond P")):
            if c in traj.columns:
                ax.step(t, traj[c], where="post", color=color, lw=1.0, label=label)
        ax.set_yscale("log")
        ax.set_ylabel("covariance P")
    elif panel == "update":
        ax.step(t, traj["dtheta"], where="post", color="C4", lw=1.0, label="‖θ̂(t) − θ̂(t−1)‖")
        if "dead_zone" in traj.columns and (traj["dead_zone"] == 1).any():
            skip = t[traj["dead_zone"].to_numpy() == 1]
            ax.plot(skip, np.zeros(skip.size), "|", color="0.35", ms=6, label="dead zone skipped")
        ax.set_ylabel("update size")
    else:
        ax.step(t, traj["pole_radius"], where="post", color="C5", lw=1.0, label="max |pole|")
        ax.axhline(1.0, color=STOP_COLOR, lw=0.8, ls=":", label="unit circle")
        ax.set_ylabel("frozen loop ρ")
    ax.legend(**legend)
