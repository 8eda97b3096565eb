"""A plot of any run folder: ``plot.png`` and ``plot.pdf`` beside its CSV files.

    python -m experiments.plot RUN_DIR [--metric iae] [--key controller.lam] [--by controller]

What is drawn depends on what the folder holds:

- a run (``trajectory.csv``, ``metrics.csv``, ``config.yaml``): y and the setpoint
  w over t; u with its bounds; x when it is not u itself (NLGPC's pseudo-input);
  the parameter estimates θ̂ where the run estimated them; the estimator's health
  and the frozen loop's largest pole modulus (method §14); drawn by the one run
  plotter of every run figure (:func:`experiments.paper.draw.draw_run`);
- an ``n_seeds`` run (also ``bands.csv``): the median and 10–90 % band of y and u
  over the seeds, the first seed drawn over it;
- a sweep folder (``summary.csv`` at a multirun's root): the summary's metric
  (``--metric``, default ``iae``) against the swept key (``--key``, default the
  first swept override other than ``seed``): every job a point, the median over
  the other keys a line; jobs whose metric is not finite (an unstable run) are
  counted in the legend and drawn on the top edge. ``--by KEY`` (any column of the
  summary, e.g. ``controller``) draws one colour and one median line per value of KEY.

``plot=true`` on a run's command line draws it at the end of the run. Anything
else as RUN_DIR is refused with one line and status 2. Figures are drawn under
the project's style and saved without timestamps (:mod:`experiments.paper.style`),
so the same folder gives the same files.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..paper.draw import ABOVE, SMALL_LEGEND, Trace, run_panels, time_axis
from ..paper.draw import draw_run as draw_plot
from ..paper.style import LABELS, STYLE, save
from .console import IAE_WHOLE, METRIC_LABELS
from .csvfile import BadFile, read_csv
from .post import finite_median
from .progress import stage
from .rules import check_trajectory_length

EXIT_REFUSED = 2
STEM = "plot"  # plot.png, plot.pdf
RUN_FILES = ("trajectory.csv", "metrics.csv", "config.yaml")
SUMMARY = "summary.csv"
BANDS = "bands.csv"
DEFAULT_METRIC = "iae"


class PlotError(ValueError):
    """RUN_DIR cannot be plotted; the message is one line naming the folder and why."""


def kind_of(run_dir: Path) -> str:
    """``"sweep"``, ``"bands"`` or ``"run"``: what :func:`plot_dir` draws for ``run_dir``."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        what = "does not exist" if not run_dir.exists() else "is not a folder"
        raise PlotError(f"RUN_DIR: {run_dir} {what}")
    if (run_dir / SUMMARY).is_file():
        return "sweep"
    missing = [f for f in RUN_FILES if not (run_dir / f).is_file()]
    if missing:
        raise PlotError(
            f"RUN_DIR: {run_dir} is neither a complete run ({', '.join(missing)} missing) "
            f"nor a sweep ({SUMMARY} missing)"
        )
    return "bands" if (run_dir / BANDS).is_file() else "run"


def _read(path: Path) -> pd.DataFrame:
    """``path`` read and checked by its schema (:mod:`.tables`); a bad one is a PlotError."""
    try:
        df = read_csv(path, rows=False)
    except BadFile as exc:
        raise PlotError(str(exc)) from None
    if df.empty:
        raise PlotError(f"{path}: holds no rows")
    return df


def _need(df: pd.DataFrame, columns: Sequence[str], path: Path) -> None:
    """Refuse ``path`` unless it has every one of ``columns``, each of numbers."""
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise PlotError(f"{path}: column(s) {', '.join(missing)} missing")
    text = [c for c in columns if not pd.api.types.is_numeric_dtype(df[c])]
    if text:
        raise PlotError(f"{path}: column(s) {', '.join(text)} do not hold numbers")


def _config(run_dir: Path) -> dict[str, Any]:
    from omegaconf import OmegaConf

    path = run_dir / "config.yaml"
    try:
        cfg = OmegaConf.to_container(OmegaConf.load(path))
    except Exception as exc:  # a YAML or OmegaConf error of any kind: the file is unusable
        raise PlotError(f"{path}: not a readable config ({type(exc).__name__})") from None
    if not isinstance(cfg, dict) or not isinstance(cfg.get("plant"), dict):
        raise PlotError(f"{path}: no plant section")
    return cfg


def plot_dir(
    run_dir: Path, *, metric: str = DEFAULT_METRIC, key: str | None = None, by: str | None = None
) -> list[Path]:
    """Draw ``run_dir`` (:func:`kind_of`) into ``run_dir/plot.png`` and ``plot.pdf``.

    Every file is read and checked before anything is drawn; a :class:`PlotError`
    says what is wrong. Returns the two paths.
    """
    run_dir = Path(run_dir)
    kind = kind_of(run_dir)
    if kind == "sweep":
        table = _read(run_dir / SUMMARY)
        x_key = swept_key(table, run_dir / SUMMARY, metric, key)
        group = group_key(table, run_dir / SUMMARY, by, x_key)
        with stage(f"plot: drawing the sweep {run_dir}"):  # every file checked: no refusal now
            return save(draw_sweep(table, x_key, metric, run_dir.name, group), STEM, run_dir)
    cfg = _config(run_dir)
    traj = _read(run_dir / "trajectory.csv")
    x_cols = [c for c in ("x", "x_dev") if c in traj.columns]
    thetas = [c for c in traj.columns if c.startswith("theta_")]
    _need(traj, ("t", "w", "y", "u", *x_cols, *thetas), run_dir / "trajectory.csv")
    metrics = _read(run_dir / "metrics.csv")
    try:  # a trajectory cut short is not plotted as if it were the whole run
        check_trajectory_length(
            run_dir / "trajectory.csv",
            len(traj),
            cfg.get("samples"),
            run_dir / "config.yaml",
            metrics.iloc[0],
        )
    except BadFile as exc:
        raise PlotError(str(exc)) from None
    bands = None
    if kind == "bands":
        bands = _read(run_dir / BANDS)
        quantiles = [f"{v}_q{q}" for v in ("y", "u") for q in (10, 50, 90)]
        _need(bands, ("t", "w", *quantiles), run_dir / BANDS)
    return save(draw_run(traj, metrics, cfg, bands), STEM, run_dir)


# --- a run, or the seeds of an n_seeds run ------------------------------------------------------


def _titles(metrics: pd.DataFrame, cfg: dict[str, Any], n_seeds: int) -> tuple[str, str]:
    """The title (run, plant, controller) and the subtitle (seed, IAE, status)."""
    row = metrics.iloc[0]
    plant = cfg["plant"].get("name", cfg["plant"].get("kind", "?"))
    ctl = cfg.get("controller", {}).get("kind", "?")
    head = f"{row.get('name', 'run')}: {plant} / {ctl}"
    if n_seeds > 1:
        counts = metrics["status"].value_counts() if "status" in metrics else pd.Series()
        return head, f"{n_seeds} seeds: " + ", ".join(f"{k} {v}" for k, v in counts.items())
    return head, (
        f"seed {row.get('seed', cfg.get('seed', 0))}: {IAE_WHOLE} "
        f"{float(row.get('iae', math.nan)):.4g}, status {row.get('status', '?')}"
    )


def draw_run(
    traj: pd.DataFrame,
    metrics: pd.DataFrame,
    cfg: dict[str, Any],
    bands: pd.DataFrame | None = None,
) -> Figure:
    """y and w, u and its bounds, x, θ̂ and the estimator's health where the run has them,
    by the one run plotter (:func:`experiments.paper.draw.draw_run`); ``bands``: the
    median and band over the seeds, the first seed drawn over it."""
    plant, ctl = cfg["plant"], cfg.get("controller", {})
    kind = "cstr" if plant.get("kind") == "cstr" else "hammerstein"
    minutes = plant.get("Ts_min") if kind == "cstr" else None
    t, step, x_label = time_axis(traj["t"].to_numpy(float), minutes)
    first_seed = int(metrics["seed"].iloc[0]) if "seed" in metrics else int(cfg.get("seed", 0))
    seed = f"seed {first_seed} " if bands is not None else ""
    u = traj["u"].to_numpy(float)
    u_all = u if bands is None else np.r_[u, bands["u_q10"], bands["u_q90"]].astype(float)
    stop = None  # a band shows the seeds that stopped by thinning
    if bands is None and "unstable" in metrics and metrics["unstable"].iloc[0]:
        stop = float(metrics["unstable_at"].iloc[0] if "unstable_at" in metrics else t.size - 1)
    y_label = seed + LABELS[kind][2]
    at = None if stop is None else stop * step
    trace = Trace(t, traj["y"].to_numpy(float), u, y_label, u_label=seed + "input u", stop=at)
    w_src = bands if bands is not None else traj
    title, subtitle = _titles(metrics, cfg, len(metrics) if bands is not None else 1)
    panels = run_panels(traj, t, seed.strip())
    height = 0.65 * (5 + 2 * len(panels)) + 1.3
    return draw_plot(
        [trace],
        (w_src["t"].to_numpy(float) * step, w_src["w"].to_numpy(float)),
        kind=kind,
        step=step,
        x_label=x_label,
        x_max=max(float(cfg.get("samples") or t.size), float(t.size)) * step,
        title=title,
        subtitle=subtitle,
        legend={**ABOVE, "ncols": 3, "fontsize": 7},
        bands=bands,
        panels=panels,
        preview=int(ctl["N2"]) if ctl.get("preview") and "N2" in ctl else None,
        bounds=None if plant.get("u_bounds") is None else (plant["u_bounds"], "input", u_all),
        stop_note=None if stop is None else f"run stopped at t = {stop:g}",
        u_legend=SMALL_LEGEND,
        figsize=(7.0, height),
        top=1 - 1.2 / height,
    )


# --- a sweep ------------------------------------------------------------------------------------


def swept_key(table: pd.DataFrame, path: Path, metric: str, key: str | None = None) -> str:
    """The key to draw ``metric`` against: ``key``, or the first swept one other than ``seed``.

    A swept key is an override column (before the metrics columns of ``summary.csv``)
    that takes more than one value; a sweep over ``seed`` alone is drawn against it.
    """
    _need(table, (metric,), path)
    first_metric = "name" if "name" in table.columns else metric
    overrides = list(table.columns[: list(table.columns).index(first_metric)])
    swept = [c for c in overrides if table[c].nunique(dropna=False) > 1]
    if key is not None:
        if key not in table.columns:
            raise PlotError(f"--key: {key} is not a column of {path}; swept: {', '.join(swept)}")
        return key
    choice = [c for c in swept if c != "seed"] or swept
    if not choice:
        raise PlotError(f"{path}: no override takes more than one value, nothing to draw against")
    return choice[0]


def group_key(table: pd.DataFrame, path: Path, by: str | None, key: str) -> str | None:
    """``--by``: a column of the summary other than the x key, or None (no grouping)."""
    if by is None:
        return None
    if by not in table.columns:
        cols = [c for c in table.columns if table[c].nunique(dropna=False) > 1]
        raise PlotError(f"--by: {by} is not a column of {path}; varying: {', '.join(cols)}")
    if by == key:
        raise PlotError(f"--by: {by} is the key drawn against (--key); choose another column")
    return by


def draw_sweep(
    table: pd.DataFrame, key: str, metric: str, name: str = "sweep", by: str | None = None
) -> Figure:
    """``metric`` of every job against ``key``; the median over the other keys as a line
    (one per value of ``by``, each in its own colour, when ``by`` is given)."""
    x_num = pd.to_numeric(table[key], errors="coerce")
    numeric = bool(x_num.notna().all())
    labels = sorted(table[key].astype(str).unique(), key=lambda s: s)
    xs = (
        x_num.to_numpy(float)
        if numeric
        else np.array([labels.index(s) for s in table[key].astype(str)], float)
    )
    ys = pd.to_numeric(table[metric], errors="coerce").to_numpy(float)
    finite = np.isfinite(ys)
    with plt.style.context(STYLE, after_reset=True):
        fig, ax = plt.subplots(figsize=(6.0, 3.8))
        if by is None:
            ax.plot(xs[finite], ys[finite], "o", color="C1", ms=4, alpha=0.6, label="a job")
            levels = np.unique(xs)
            med = np.array([finite_median(ys[xs == v]) for v in levels])  # inf: the worst
            ax.plot(
                levels,
                med,
                "-s",
                ms=3,
                color="C0",
                lw=1.2,
                label="median over the other keys (an unstable job counts as the worst)",
            )
        else:
            groups = table[by].astype(str).to_numpy()
            for i, g in enumerate(sorted(set(groups))):
                sel = groups == g
                color = f"C{i % 10}"
                ax.plot(xs[sel & finite], ys[sel & finite], "o", color=color, ms=4, alpha=0.5)
                levels = np.unique(xs[sel])
                med = np.array([finite_median(ys[sel & (xs == v)]) for v in levels])
                ax.plot(levels, med, "-s", ms=3, color=color, lw=1.2, label=f"{by} = {g}")
        if (~finite).any():
            top = np.nanmax(ys[finite]) if finite.any() else 1.0
            ax.plot(
                xs[~finite],
                np.full((~finite).sum(), top),
                "x",
                color="#b2182b",
                ms=7,
                clip_on=False,
                label=f"{(~finite).sum()} of {len(ys)} not finite ({metric} = inf/NaN)",
            )
        if numeric and (xs > 0).all() and xs.max() / xs.min() >= 10:
            ax.set_xscale("log")
        if not numeric:
            ax.set_xticks(range(len(labels)), labels)
        if finite.any() and (ys[finite] > 0).all() and ys[finite].max() / ys[finite].min() >= 100:
            ax.set_yscale("log")
        ax.margins(x=0.05)
        ax.set_xlabel(key)
        ax.set_ylabel(METRIC_LABELS.get(metric, metric))
        fig.subplots_adjust(bottom=0.14)
        ax.legend(**SMALL_LEGEND)
        per = f", by {by}" if by is not None else ""
        ax.set_title(
            f"{name}: {METRIC_LABELS.get(metric, metric)} of {len(table)} rows against {key}{per}",
            fontsize="small",
        )
    return fig


def draw_after_run(run_dir: Path, say: Callable[[str], None] | None = None) -> list[Path]:
    """``plot=true``: draw the run that just finished; a failure is a warning, never an error.

    The run's results are written and complete by then; a figure that cannot be drawn
    (a font, a backend) must not turn a finished run into a failed one. ``say``
    prints the line (default: the ``nlgpc`` logger, so that it goes into run.log).
    """
    if say is None:
        import logging

        say = logging.getLogger("nlgpc").info
    try:
        paths = plot_dir(run_dir)
    except Exception as exc:  # the run is complete: report, do not fail it
        say(f"warning: plot not drawn ({type(exc).__name__}: {exc})")
        return []
    say(f"plot: {', '.join(str(p) for p in paths)}")
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="a run's folder or a sweep's (summary.csv)")
    parser.add_argument("--metric", default=DEFAULT_METRIC, help="a sweep's metric (iae)")
    parser.add_argument("--key", default=None, help="a sweep's key to draw against")
    parser.add_argument(
        "--by", default=None, help="a sweep's column to group by (one line per value)"
    )
    args = parser.parse_args(argv)
    try:
        paths = plot_dir(args.run_dir, metric=args.metric, key=args.key, by=args.by)
    except PlotError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_REFUSED
    print(f"plot: {', '.join(str(p) for p in paths)}")
    return 0
