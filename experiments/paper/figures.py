"""The paper's figures and the comparison figures, redrawn from the stored results.

    python -m experiments.paper.figures            # figures/ from results/

One function per run of the registry (:data:`experiments.paper.registry.EXPERIMENTS`):
:func:`fig1` … :func:`fig8`, and the runs beside the paper. Each reads
``results/trajectories/<name>.csv``, its row of ``results/metrics.csv`` and the
run's own resolved config ``results/configs/<name>.yaml`` (bounds, samples,
tuning, noise, seed, preview, sampling interval; composed from the preset when a
results folder predates the stored configs), and draws the paper's layout: the
setpoint (dashed) and the output above, the input below (a zero-order-hold step
plot). The subtitle states the tuning, the noise and the seed; the samples in
which the controller already sees the next setpoint (A17 preview) are shaded.
Where the start-up transient would squash the tracking, the panel is zoomed on
the tracking and an inset shows the whole run. The CSTR's time axis is in
minutes. A run that stopped (the plant left its envelope) is marked with a
vertical line and the reason; the axis still spans the full run.

:func:`compare` draws, for each of models 1–4, NLGPC and GPC on the same axes
(``figures/compare_model<k>.png``), with GPC also at the best λ of the sweep
where Table 1's tuning leaves the envelope.

:func:`draw_bands` draws each run's band companion ``<stem>_bands.png`` from
``results/bands/<name>.csv``: per sample the median and the 10–90 % band of y
and u over the seeds (the claims' seeds, run as one batch), seed 0's own run
drawn over it, and how many seeds left the plant's envelope.

Every figure uses the one style file ``experiments/paper/nlgpc.mplstyle`` and is
saved without timestamps, so the same CSV gives byte-identical PNG and PDF.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from omegaconf import OmegaConf

from ..app.io import FIGURES, RESULTS, atomic_write
from .registry import COMPARISONS, EXPERIMENTS

STYLE = Path(__file__).with_name("nlgpc.mplstyle")
FORMATS = ("png", "pdf")
# The tracking panel is zoomed when the whole run's output range exceeds the range after the
# start-up (setpoints included) by this factor; the inset then shows the whole run.
ZOOM_FACTOR = 3.0

# Savefig metadata that would otherwise carry the date or the matplotlib version.
PNG_METADATA = {"Software": None}
PDF_METADATA = {"Creator": None, "Producer": None, "CreationDate": None, "ModDate": None}

# y label, u label, output legend label, per kind of plant
LABELS: dict[str, tuple[str, str, str]] = {
    "hammerstein": ("output y [–]", "input u [–]", "output y"),
    "cstr": ("outlet temperature To [K]", "feed flow Fi [kg/h]", "output To"),
}
STOP_COLOR = "#b2182b"
PREVIEW_COLOR = "#1b7837"
RUN_COLORS = ("C0", "C3", "C2")  # NLGPC, GPC (Table 1), GPC (best λ) on the comparison figures


@dataclass(frozen=True)
class Run:
    """One stored run, as the figures need it."""

    name: str  # experiment preset (experiments.paper.registry.EXPERIMENTS)
    figure: int | None  # the paper's figure number, None for a run beside the paper
    caption: str  # the caption (experiments.paper.registry.EXPERIMENTS)
    plant: str  # plant name: model1 … model4, cstr
    controller: str  # nlgpc | gpc
    samples: int  # intended length of the run, samples
    stopped_at: int | None  # sample at which the run stopped, None if it ran to the end
    reason: str  # why it stopped (or the loop's note), '' if nothing
    data: pd.DataFrame  # the trajectory: t, w, y, u, x, yhat_*, theta_*
    config: dict[str, Any] = field(default_factory=dict)  # the run's resolved config

    @property
    def kind(self) -> str:
        """``cstr`` or ``hammerstein``: which units the axes carry."""
        return "cstr" if self.plant == "cstr" else "hammerstein"

    @property
    def stem(self) -> str:
        """The figure's file name without extension."""
        return output_stem(self.name, self.controller, self.plant)

    @property
    def u_bounds(self) -> tuple[float, float]:
        """The input bounds the run used."""
        lo, hi = self.config["plant"]["u_bounds"]
        return float(lo), float(hi)

    @property
    def minutes_per_sample(self) -> float | None:
        """The CSTR's sampling interval in minutes (None for a difference-equation plant)."""
        return float(self.config["plant"]["Ts_min"]) if self.kind == "cstr" else None

    @property
    def preview(self) -> bool:
        """Whether the controller knew the future setpoint over its horizon (A17)."""
        return bool(self.config["controller"]["preview"])

    @property
    def horizon(self) -> int:
        """N2, the samples ahead the controller sees the setpoint when previewing."""
        return int(self.config["controller"]["N2"])

    def tuning(self) -> str:
        """``GPC, N1=2, N2=3, Nu=1, λ=0.0001`` from the run's config."""
        c = self.config["controller"]
        return f"{c['kind'].upper()}, N1={c['N1']}, N2={c['N2']}, Nu={c['Nu']}, λ={c['lam']:g}"

    def noise(self) -> str:
        """The noise the run had, from its config."""
        p = self.config["plant"]
        if self.kind == "cstr":
            s = float(p["noise_std"])
            return f"measurement noise σ = {s:g} K" if s > 0 else "no measurement noise"
        v = float(p["noise_var"])
        return f"noise variance {v:g}" if v > 0 else "no noise"

    def subtitle(self) -> str:
        """Tuning, noise, seed (and the preview) in one line."""
        preview = ", setpoint preview (A17)" if self.preview else ", no setpoint preview (A17)"
        return f"{self.tuning()}; {self.noise()}; seed {self.config['seed']}{preview}"


def output_stem(name: str, controller: str, plant: str) -> str:
    """``fig3`` → ``fig3_nlgpc_model2``; an extra run → ``extra_<name>`` (``extra_model4_gpc``)."""
    number = EXPERIMENTS[name].figure
    return f"fig{number}_{controller}_{plant}" if number is not None else f"extra_{name}"


def read_metrics(results_dir: Path = RESULTS) -> pd.DataFrame:
    """``results/metrics.csv`` indexed by experiment name (``reason`` as text)."""
    path = Path(results_dir) / "metrics.csv"
    if not path.exists():
        raise FileNotFoundError(
            f"{path} not found: run `python -m experiments.paper.reproduce` first"
        )
    df = pd.read_csv(path, dtype={"reason": str})
    df["reason"] = df["reason"].fillna("")
    return df.set_index("name")


def read_config(name: str, results_dir: Path = RESULTS) -> dict[str, Any]:
    """The run's resolved config ``results/configs/<name>.yaml`` as plain containers.

    A results folder written before the configs were stored falls back to the
    composed preset (what ``reproduce`` runs without overrides).
    """
    path = Path(results_dir) / "configs" / f"{name}.yaml"
    if path.exists():
        cfg = OmegaConf.load(path)
    else:
        from ..app.compose import compose_config

        cfg = compose_config([f"experiment={name}"])
    out = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(out, dict)
    return out  # type: ignore[return-value]


def load_run(name: str, results_dir: Path = RESULTS, metrics: pd.DataFrame | None = None) -> Run:
    """Read one run's trajectory, metrics row and config from ``results_dir``."""
    results_dir = Path(results_dir)
    metrics = read_metrics(results_dir) if metrics is None else metrics
    if name not in metrics.index:
        raise KeyError(f"{name}: no row in {results_dir / 'metrics.csv'}")
    row = metrics.loc[name]
    data = pd.read_csv(results_dir / "trajectories" / f"{name}.csv")
    config = read_config(name, results_dir)
    samples = max(int(config["samples"]), len(data))
    unstable_at = int(row.get("unstable_at", -1))
    stopped_at: int | None = None
    if int(row.get("unstable", 0)) or len(data) < samples:
        stopped_at = unstable_at if unstable_at >= 0 else len(data)
    exp = EXPERIMENTS[name]
    return Run(
        name=name,
        figure=exp.figure,
        caption=exp.caption,
        plant=str(row["plant"]),
        controller=str(row["controller"]),
        samples=samples,
        stopped_at=stopped_at,
        reason=str(row["reason"]),
        data=data,
        config=config,
    )


def stop_annotation(run: Run) -> str | None:
    """The text marking a stopped run on its figure, or None if it ran to the end."""
    if run.stopped_at is None:
        return None
    text = f"run stopped at t = {run.stopped_at}"
    return f"{text}: {run.reason}" if run.reason else text


def title(run: Run) -> str:
    """The figure's title: the caption with its figure number."""
    return EXPERIMENTS[run.name].heading


def _held(t: np.ndarray, v: np.ndarray, step: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Step-plot data of a zero-order-hold signal: each value held until the next sample."""
    if t.size == 0:
        return t, v
    return np.append(t, t[-1] + step), np.append(v, v[-1])


def _time(run: Run) -> tuple[np.ndarray, float, str]:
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


def _mark_preview(run: Run, ax: plt.Axes, scale: float) -> None:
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


def _draw_bounds(ax_u: plt.Axes, bounds: tuple[float, float]) -> None:
    """The CSTR's feed-flow bounds as thin lines, both in view."""
    lo, hi = bounds
    ax_u.axhline(
        lo, color="0.2", lw=0.8, ls=(0, (1, 1)), zorder=1, label=f"Fi bounds {lo:.0f}, {hi:.0f}"
    )
    ax_u.axhline(hi, color="0.2", lw=0.8, ls=(0, (1, 1)), zorder=1)
    pad = 0.05 * (hi - lo)
    ax_u.set_ylim(lo - pad, hi + pad)
    ax_u.ticklabel_format(axis="y", style="plain")


def _first_change(run: Run) -> float:
    changes = setpoint_changes(run.data["w"].to_numpy())
    return float(changes[0]) if changes else 0.0


def draw(run: Run) -> Figure:
    """The paper's layout for one run: setpoint and output above, the input below.

    When the start-up would squash the tracking (:func:`zoom_limits`), a small
    panel on top shows the whole run's output and the two panels below are
    zoomed on the tracking after the first setpoint change.
    """
    y_label, u_label, out_label = LABELS[run.kind]
    t, step, x_label = _time(run)
    w = run.data["w"].to_numpy()
    y = run.data["y"].to_numpy()
    u_raw = run.data["u"].to_numpy()
    t_post = _first_change(run) * step
    zoom_y = zoom_limits(t, y, w, t_post) if run.stopped_at is None else None
    zoom_u = zoom_limits(t, u_raw, u_raw[t >= t_post], t_post) if zoom_y else None
    with plt.style.context(STYLE):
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
        w_t, w_h = _held(t, w, step)
        _mark_preview(run, ax_y, step)
        ax_y.step(w_t, w_h, where="post", ls="--", lw=0.9, color="0.35", label="setpoint w")
        ax_y.plot(t, y, color="C0", label=out_label)
        u_t, u = _held(t, u_raw, step)
        ax_u.step(u_t, u, where="post", color="C1", lw=0.9, label="input Fi")
        if run.kind == "cstr":
            _draw_bounds(ax_u, run.u_bounds)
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


def _run_label(run: Run) -> str:
    c = run.config["controller"]
    label = f"{run.controller.upper()} λ = {c['lam']:g} ({run.name})"
    if run.stopped_at is not None:
        label += f", stopped at t={run.stopped_at}"
    return label


def draw_comparison(plant: str, runs: Sequence[Run]) -> Figure:
    """NLGPC and GPC on ``plant`` on the same axes (and GPC at the best λ, if registered)."""
    if not runs:
        raise ValueError(f"{plant}: no runs to compare")
    first = runs[0]
    y_label, u_label, _ = LABELS[first.kind]
    with plt.style.context(STYLE):
        fig, (ax_y, ax_u) = plt.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": (3, 2)})
        t0, step, x_label = _time(first)
        w = first.data["w"].to_numpy()
        _mark_preview(first, ax_y, step)
        w_t, w_h = _held(t0, w, step)
        ax_y.step(w_t, w_h, where="post", ls="--", lw=0.9, color="0.35", label="setpoint w")
        finished = []
        for run, color in zip(runs, RUN_COLORS, strict=False):
            t, _, _ = _time(run)
            y = run.data["y"].to_numpy()
            ax_y.plot(t, y, color=color, lw=1.0, label=_run_label(run))
            u_t, u = _held(t, run.data["u"].to_numpy(), step)
            ax_u.step(u_t, u, where="post", color=color, lw=0.8)
            if run.stopped_at is None:
                finished.append((t, y, run.data["u"].to_numpy()))
            else:
                for ax in (ax_y, ax_u):
                    ax.axvline(run.stopped_at * step, color=color, lw=0.8, ls="-.")
        if finished:  # the axes show the runs that finished; a blow-up would squash them
            t_post = _first_change(first) * step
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
        seeds = sorted({str(r.config["seed"]) for r in runs})
        noises = sorted({r.noise() for r in runs})
        c = first.config["controller"]
        fig.text(
            0.5,
            0.945,
            f"N1={c['N1']}, N2={c['N2']}, Nu={c['Nu']} (λ in the legend); {'; '.join(noises)}; "
            f"seed {', '.join(seeds)}; setpoint preview (A17): {'on' if first.preview else 'off'}",
            ha="center",
            va="top",
            fontsize=7.5,
            gid="subtitle",
        )
        fig.subplots_adjust(top=0.80)
    return fig


def read_bands(name: str, results_dir: Path = RESULTS) -> pd.DataFrame | None:
    """``results/bands/<name>.csv`` (None if the results folder has no bands)."""
    path = Path(results_dir) / "bands" / f"{name}.csv"
    return pd.read_csv(path) if path.exists() else None


@dataclass(frozen=True)
class BandFacts:
    """What a bands CSV says about its seeds."""

    n_seeds: int  # seeds in the batch (all run at t = 0)
    n_left: int  # seeds whose run left the plant's envelope before the end
    first_left: int | None  # the first sample at which one had left, None if none did

    def sentence(self) -> str:
        """``3 of 200 seeds left the plant's envelope (the first by t = 41).``"""
        if self.n_left == 0:
            return f"None of the {self.n_seeds} seeds left the plant's envelope."
        return (
            f"{self.n_left} of {self.n_seeds} seeds left the plant's envelope (the first by "
            f"t = {self.first_left}); the band is over the seeds still running."
        )


def band_facts(q: pd.DataFrame) -> BandFacts:
    """Seeds, and how many left the envelope, from a bands frame's ``n_running``."""
    running = q["n_running"].to_numpy(dtype=int)
    n = int(running[0]) if running.size else 0
    below = np.flatnonzero(running < n)
    first = int(q["t"].to_numpy()[below[0]]) if below.size else None
    return BandFacts(
        n_seeds=n, n_left=n - int(running[-1]) if running.size else 0, first_left=first
    )


def band_subtitle(run: Run, q: pd.DataFrame) -> str:
    """Tuning, noise, the seeds and what the band is, in one line."""
    facts = band_facts(q)
    seeds = f"seeds 0–{facts.n_seeds - 1}" if facts.n_seeds > 1 else "seed 0"
    return (
        f"{run.tuning()}; {run.noise()}\n{seeds}: median and 10–90 % band, "
        f"seed {run.config['seed']} drawn over it"
    )


def draw_bands(run: Run, q: pd.DataFrame) -> Figure:
    """The band companion of ``run``: median and 10–90 % band of y and u, the run over it."""
    y_label, u_label, out_label = LABELS[run.kind]
    _, step, x_label = _time(run)
    t_b = q["t"].to_numpy(dtype=float) * step
    t, _, _ = _time(run)
    facts = band_facts(q)
    with plt.style.context(STYLE):
        fig, (ax_y, ax_u) = plt.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": (3, 2)})
        w_t, w_h = _held(t_b, q["w"].to_numpy(), step)
        ax_y.step(w_t, w_h, where="post", ls="--", lw=0.9, color="0.35", label="setpoint w")
        for ax, sig, color, own in (
            (ax_y, "y", "C0", out_label),
            (ax_u, "u", "C1", "input"),
        ):
            lo, mid, hi = (q[f"{sig}_q{k}"].to_numpy() for k in (10, 50, 90))
            ax.fill_between(
                t_b,
                lo,
                hi,
                step="post" if sig == "u" else None,
                color=color,
                alpha=0.25,
                lw=0,
                label="10–90 % of seeds",
            )
            ax.plot(
                t_b,
                mid,
                color=color,
                lw=0.9,
                ls=":",
                drawstyle="steps-post" if sig == "u" else "default",
                label="median",
            )
            ax.plot(
                t,
                run.data[sig].to_numpy(),
                color="k",
                lw=0.6,
                drawstyle="steps-post" if sig == "u" else "default",
                label=f"seed {run.config['seed']} {own}",
            )
        if run.kind == "cstr":
            _draw_bounds(ax_u, run.u_bounds)
        ax_u.set_xlim(0, run.samples * step)
        ax_u.set_xlabel(x_label)
        ax_y.set_ylabel(y_label)
        ax_u.set_ylabel(u_label)
        handles, labels = ax_y.get_legend_handles_labels()
        ax_y.legend(
            handles,
            labels,
            loc="lower right",
            bbox_to_anchor=(1.0, 1.0),
            ncols=4,
            borderaxespad=0.2,
            fontsize=7,
        )
        ax_u.text(
            0.005,
            0.03,
            facts.sentence(),
            transform=ax_u.transAxes,
            fontsize=7,
            color="0.3",
            gid="band-note",
        )
        fig.suptitle(f"{title(run)}: {facts.n_seeds} seeds", x=0.5, y=0.985)
        fig.text(
            0.5, 0.945, band_subtitle(run, q), ha="center", va="top", fontsize=7.5, gid="subtitle"
        )
        fig.subplots_adjust(top=0.80)
    return fig


def save(fig: Figure, stem: str, figures_dir: Path = FIGURES) -> list[Path]:
    """Write ``<stem>.png`` and ``<stem>.pdf`` atomically, with no timestamps; close ``fig``."""
    paths = []
    try:
        for ext in FORMATS:
            path = Path(figures_dir) / f"{stem}.{ext}"
            metadata = PNG_METADATA if ext == "png" else PDF_METADATA
            with plt.style.context(STYLE):
                atomic_write(
                    path, lambda p, ext=ext, md=metadata: fig.savefig(p, format=ext, metadata=md)
                )
            paths.append(path)
    finally:
        plt.close(fig)
    return paths


def _figure(name: str) -> Callable[[Path], Figure]:
    def fn(results_dir: Path = RESULTS) -> Figure:
        return draw(load_run(name, results_dir))

    exp = EXPERIMENTS[name]
    fn.__name__ = name
    fn.__qualname__ = name
    which = f"Figure {exp.figure}" if exp.figure is not None else "A run beside the paper"
    fn.__doc__ = f"{which}: {exp.caption}, from ``results/trajectories/{name}.csv``."
    return fn


for _name in EXPERIMENTS:
    globals()[_name] = _figure(_name)


def compare(plant: str, results_dir: Path = RESULTS, metrics: pd.DataFrame | None = None) -> Figure:
    """The comparison figure of ``plant`` (model1 … model4) from ``results_dir``."""
    metrics = read_metrics(results_dir) if metrics is None else metrics
    runs = [load_run(e.name, results_dir, metrics) for e in COMPARISONS[plant]]
    return draw_comparison(plant, runs)


def draw_all(results_dir: Path = RESULTS, figures_dir: Path = FIGURES) -> list[Path]:
    """Draw every figure from ``results_dir`` into ``figures_dir``; the files written."""
    metrics = read_metrics(results_dir)
    paths: list[Path] = []
    for name in EXPERIMENTS:
        run = load_run(name, results_dir, metrics)
        paths += save(draw(run), run.stem, figures_dir)
        q = read_bands(name, results_dir)
        if q is not None:
            paths += save(draw_bands(run, q), f"{run.stem}_bands", figures_dir)
    for plant in COMPARISONS:
        paths += save(compare(plant, results_dir, metrics), f"compare_{plant}", figures_dir)
    return paths


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=RESULTS, help="results folder to read")
    parser.add_argument("--figures", type=Path, default=FIGURES, help="folder to write")
    args = parser.parse_args(argv)
    try:
        paths = draw_all(args.results, args.figures)
    except (KeyError, FileNotFoundError, pd.errors.EmptyDataError) as exc:
        msg = str(exc.args[0]) if exc.args else str(exc)
        print(
            f"error: --results: {args.results} is not a results folder of `make figures` "
            f"(metrics.csv with one row per paper run and trajectories/<name>.csv): {msg}",
            file=sys.stderr,
        )
        sys.exit(2)
    print(f"{len(paths)} files in {args.figures}")


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
