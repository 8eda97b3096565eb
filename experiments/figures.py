"""The paper's figures, redrawn from the stored CSVs (no simulation here).

    python -m experiments.figures            # figures/ from results/

One function per figure of the paper (:func:`fig1` … :func:`fig8`, plus
:func:`model4_gpc` for the extra GPC run on model 4, which has no figure in the
paper). Each reads ``results/trajectories/<name>.csv`` and its row of
``results/metrics.csv`` and draws the paper's layout: the setpoint (dashed) and
the output over time above, the input below (a zero-order-hold step plot), one
shared ``sample`` axis. A run that stopped (the plant left its envelope) is
marked with a vertical line and the reason; the axis still spans the full run.

Every figure uses the one style file ``experiments/nlgpc.mplstyle`` and is
saved without timestamps, so the same CSV gives byte-identical PNG and PDF.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from experiments.io import FIGURES, RESULTS, atomic_write
from experiments.paper import EXPERIMENTS
from experiments.schemas import Config, CSTRConfig

STYLE = Path(__file__).with_name("nlgpc.mplstyle")
SAMPLES: int = Config.samples  # length of every paper run (SPEC §10), samples
FI_BOUNDS: tuple[float, float] = tuple(CSTRConfig().u_bounds)  # CSTR feed bounds, kg/h
FORMATS = ("png", "pdf")

# Savefig metadata that would otherwise carry the date or the matplotlib version.
PNG_METADATA = {"Software": None}
PDF_METADATA = {"Creator": None, "Producer": None, "CreationDate": None, "ModDate": None}

# y label, u label, output legend label, per kind of plant
LABELS: dict[str, tuple[str, str, str]] = {
    "hammerstein": ("output y [–]", "input u [–]", "output y"),
    "cstr": ("outlet temperature To [K]", "feed flow Fi [kg/h]", "output To"),
}
STOP_COLOR = "#b2182b"


@dataclass(frozen=True)
class Run:
    """One stored run, as the figures need it."""

    name: str  # experiment preset: fig1 … fig8, model4_gpc
    figure: int | None  # the paper's figure number, None for the extra run
    caption: str  # the paper's caption (experiments.paper.EXPERIMENTS)
    plant: str  # plant name: model1 … model4, cstr
    controller: str  # nlgpc | gpc
    samples: int  # intended length of the run, samples
    stopped_at: int | None  # sample at which the run stopped, None if it ran to the end
    reason: str  # why it stopped (or the loop's note), '' if nothing
    data: pd.DataFrame  # the trajectory: t, w, y, u, x, yhat_*, theta_*

    @property
    def kind(self) -> str:
        """``cstr`` or ``hammerstein``: which units the axes carry."""
        return "cstr" if self.plant == "cstr" else "hammerstein"

    @property
    def stem(self) -> str:
        """The figure's file name without extension."""
        return output_stem(self.name, self.controller, self.plant)


def output_stem(name: str, controller: str, plant: str) -> str:
    """``fig3`` → ``fig3_nlgpc_model2``; an extra run → ``extra_<name>`` (``extra_model4_gpc``)."""
    number = EXPERIMENTS[name][0]
    return f"fig{number}_{controller}_{plant}" if number is not None else f"extra_{name}"


def read_metrics(results_dir: Path = RESULTS) -> pd.DataFrame:
    """``results/metrics.csv`` indexed by experiment name (``reason`` as text)."""
    path = Path(results_dir) / "metrics.csv"
    if not path.exists():
        raise FileNotFoundError(f"{path} not found: run `python -m experiments.reproduce` first")
    df = pd.read_csv(path, dtype={"reason": str})
    df["reason"] = df["reason"].fillna("")
    return df.set_index("name")


def load_run(name: str, results_dir: Path = RESULTS, metrics: pd.DataFrame | None = None) -> Run:
    """Read one run's trajectory and metrics row from ``results_dir``."""
    results_dir = Path(results_dir)
    metrics = read_metrics(results_dir) if metrics is None else metrics
    if name not in metrics.index:
        raise KeyError(f"{name}: no row in {results_dir / 'metrics.csv'}")
    row = metrics.loc[name]
    data = pd.read_csv(results_dir / "trajectories" / f"{name}.csv")
    samples = max(SAMPLES, len(data))
    unstable_at = int(row.get("unstable_at", -1))
    stopped_at: int | None = None
    if int(row.get("unstable", 0)) or len(data) < samples:
        stopped_at = unstable_at if unstable_at >= 0 else len(data)
    figure, caption = EXPERIMENTS[name]
    return Run(
        name=name,
        figure=figure,
        caption=caption,
        plant=str(row["plant"]),
        controller=str(row["controller"]),
        samples=samples,
        stopped_at=stopped_at,
        reason=str(row["reason"]),
        data=data,
    )


def stop_annotation(run: Run) -> str | None:
    """The text marking a stopped run on its figure, or None if it ran to the end."""
    if run.stopped_at is None:
        return None
    text = f"run stopped at t = {run.stopped_at}"
    return f"{text}: {run.reason}" if run.reason else text


def title(run: Run) -> str:
    """The figure's title: the paper's caption with its number."""
    if run.figure is None:
        return f"Extra run. {run.caption}"
    return f"Figure {run.figure}. {run.caption}"


def _held(t: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Step-plot data of a zero-order-hold signal: each value held until the next sample."""
    if t.size == 0:
        return t, v
    return np.append(t, t[-1] + 1), np.append(v, v[-1])


def _mark_stop(run: Run, ax_y: plt.Axes, ax_u: plt.Axes) -> None:
    """A vertical line at the sample where the run stopped, and the reason beside it."""
    note = stop_annotation(run)
    if note is None:
        return
    for ax in (ax_y, ax_u):
        ax.axvline(run.stopped_at, color=STOP_COLOR, lw=1.0, ls="-.")
    late = run.stopped_at > 0.6 * run.samples  # put the text where there is room
    ax_y.text(
        run.stopped_at + (-2 if late else 2),
        0.96,
        note,
        transform=ax_y.get_xaxis_transform(),
        ha="right" if late else "left",
        va="top",
        fontsize=8,
        color=STOP_COLOR,
        gid="stop-annotation",
    )


def _draw_bounds(ax_u: plt.Axes) -> None:
    """The CSTR's feed-flow bounds as thin lines, both in view."""
    lo, hi = FI_BOUNDS
    ax_u.axhline(
        lo, color="0.2", lw=0.8, ls=(0, (1, 1)), zorder=1, label=f"Fi bounds {lo:.0f}, {hi:.0f}"
    )
    ax_u.axhline(hi, color="0.2", lw=0.8, ls=(0, (1, 1)), zorder=1)
    pad = 0.05 * (hi - lo)
    ax_u.set_ylim(lo - pad, hi + pad)
    ax_u.ticklabel_format(axis="y", style="plain")


def draw(run: Run) -> Figure:
    """The paper's layout for one run: setpoint and output above, the input below."""
    y_label, u_label, out_label = LABELS[run.kind]
    t = run.data["t"].to_numpy(dtype=float)
    with plt.style.context(STYLE):
        fig, (ax_y, ax_u) = plt.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": (3, 2)})
        w_t, w = _held(t, run.data["w"].to_numpy())
        ax_y.step(w_t, w, where="post", ls="--", lw=0.9, color="0.35", label="setpoint w")
        ax_y.plot(t, run.data["y"].to_numpy(), color="C0", label=out_label)
        u_t, u = _held(t, run.data["u"].to_numpy())
        ax_u.step(u_t, u, where="post", color="C1", lw=0.9, label="input Fi")
        if run.kind == "cstr":
            _draw_bounds(ax_u)
            ax_u.legend(loc="upper right", ncols=2)
        _mark_stop(run, ax_y, ax_u)
        ax_u.set_xlim(0, run.samples)  # the full run, even when it stopped early
        ax_u.set_xlabel("sample")
        ax_y.set_ylabel(y_label)
        ax_u.set_ylabel(u_label)
        # the legend sits above the panel, so it never covers the data
        ax_y.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=2, borderaxespad=0.2)
        fig.suptitle(title(run), x=0.5, y=0.985)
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

    figure, caption = EXPERIMENTS[name]
    fn.__name__ = name
    fn.__qualname__ = name
    which = f"Figure {figure}" if figure is not None else "The extra run (no figure in the paper)"
    fn.__doc__ = f"{which}: {caption}, from ``results/trajectories/{name}.csv``."
    return fn


fig1 = _figure("fig1")
fig2 = _figure("fig2")
fig3 = _figure("fig3")
fig4 = _figure("fig4")
fig5 = _figure("fig5")
fig6 = _figure("fig6")
fig7 = _figure("fig7")
fig8 = _figure("fig8")
model4_gpc = _figure("model4_gpc")
model2_gpc_lam1 = _figure("model2_gpc_lam1")
model3_gpc_lam1 = _figure("model3_gpc_lam1")


def draw_all(results_dir: Path = RESULTS, figures_dir: Path = FIGURES) -> list[Path]:
    """Draw every figure from ``results_dir`` into ``figures_dir``; the files written."""
    metrics = read_metrics(results_dir)
    paths: list[Path] = []
    for name in EXPERIMENTS:
        run = load_run(name, results_dir, metrics)
        paths += save(draw(run), run.stem, figures_dir)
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
    main()
