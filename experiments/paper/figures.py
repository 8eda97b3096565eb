"""The paper's figures and the comparison figures, redrawn from the stored results.

    python -m experiments.paper.figures [--jobs 2]      # figures/ from results/

One function per run of the registry (:data:`experiments.paper.registry.EXPERIMENTS`):
:func:`fig1` … :func:`fig8`, and the runs beside the paper. Each reads
``results/trajectories/<name>.csv``, its row of ``results/metrics.csv`` and the
run's own resolved config ``results/configs/<name>.yaml`` (bounds, samples,
tuning, noise, seed, preview, sampling interval; composed from the preset when a
results folder predates the stored configs; :mod:`experiments.paper.stored`) and
draws the paper's layout (:func:`experiments.paper.draw.draw`). :func:`compare`
draws, for each of models 1–4, NLGPC and GPC on the same axes
(``figures/compare_model<k>.png``, :mod:`experiments.paper.comparison`), and each run
with stored bands gets its band companion ``<stem>_bands.png``
(:mod:`experiments.paper.band_figure`).

:func:`draw_all` draws them all, :data:`JOBS` figures at a time in worker processes
(a figure is independent of the others; saving is most of the time). Every figure
uses the one style file and is saved without timestamps
(:mod:`experiments.paper.style`), so the same CSV gives byte-identical PNG and PDF
whichever process drew it.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from ..app import cache
from ..app.entry import ConfigError, worker_pool
from ..app.io import FIGURES, RESULTS
from ..app.progress import progress
from .band_figure import draw_bands
from .comparison import draw_comparison
from .draw import draw
from .registry import COMPARISONS, EXPERIMENTS
from .stored import load_run, read_bands, read_metrics
from .style import save

__all__ = ["JOBS", "compare", "draw_all"]

JOBS = 2  # worker processes of draw_all (the machine's cores); the files do not depend on it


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


def _draw_run(name: str, results_dir: Path, figures_dir: Path) -> list[Path]:
    """One run's figure and, where its bands are stored, its band companion; the files."""
    run = load_run(name, results_dir)
    paths = save(draw(run), run.stem, figures_dir)
    q = read_bands(name, results_dir)
    if q is not None:
        paths += save(draw_bands(run, q), f"{run.stem}_bands", figures_dir)
    return paths


def _draw_comparison(plant: str, results_dir: Path, figures_dir: Path) -> list[Path]:
    return save(compare(plant, results_dir), f"compare_{plant}", figures_dir)


def _draw(task: tuple[str, str, Path, Path]) -> list[Path]:
    """A task of :func:`draw_all`: ``("run", name, …)`` or ``("compare", plant, …)``."""
    what, which, results_dir, figures_dir = task
    fn = _draw_run if what == "run" else _draw_comparison
    return fn(which, results_dir, figures_dir)


def draw_all(
    results_dir: Path = RESULTS, figures_dir: Path = FIGURES, jobs: int = JOBS
) -> list[Path]:
    """Draw every figure from ``results_dir`` into ``figures_dir``; the files written.

    ``jobs`` figures are drawn at a time, each in a worker process (1: all in this
    one). The files, and their order in the list, do not depend on ``jobs``.
    """
    metrics = read_metrics(results_dir)  # a missing or incomplete table fails here, at once
    for name in EXPERIMENTS:
        if name not in metrics.index:
            raise KeyError(f"{name}: no row in {Path(results_dir) / 'metrics.csv'}")
    tasks = [("run", name, Path(results_dir), Path(figures_dir)) for name in EXPERIMENTS]
    tasks += [("compare", plant, Path(results_dir), Path(figures_dir)) for plant in COMPARISONS]
    # With the cache on (make figures), a figure whose inputs and code are unchanged is
    # written from the bytes it had; the others are drawn.
    inputs = _inputs(results_dir) if cache.active() is not None else ""
    parts = [[what, which, inputs] for what, which, _, _ in tasks]
    stored = [cache.load("figure", p) for p in parts]
    done = [None if cache.is_missing(v) else cache.put_files(v, figures_dir) for v in stored]
    todo = [i for i, paths in enumerate(done) if paths is None]
    if jobs <= 1 or len(todo) <= 1:
        drawn = [_draw(tasks[i]) for i in progress(todo, desc="figures")]
    else:
        with worker_pool(jobs) as pool:
            drawing = pool.map(_draw, [tasks[i] for i in todo])
            drawn = list(progress(drawing, total=len(todo), desc="figures"))
    for i, paths in zip(todo, drawn, strict=True):
        done[i] = paths
        cache.store("figure", parts[i], cache.file_bytes(paths))
    return [p for paths in done for p in paths]


FIGURE_INPUTS = ("trajectories", "configs", "bands")  # with metrics.csv: what figures read


def _inputs(results_dir: Path) -> str:
    """sha256 of every results file a figure reads (any change redraws every figure)."""
    root = Path(results_dir)
    paths = [root / "metrics.csv"]
    paths += [p for name in FIGURE_INPUTS for p in sorted((root / name).glob("*")) if p.is_file()]
    return cache.digest(paths, root)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=RESULTS, help="results folder to read")
    parser.add_argument("--figures", type=Path, default=FIGURES, help="folder to write")
    parser.add_argument("--jobs", type=int, default=JOBS, help="figures drawn at a time")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        raise ConfigError(f"--jobs: must be >= 1, got {args.jobs}")
    try:
        paths = draw_all(args.results, args.figures, args.jobs)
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
