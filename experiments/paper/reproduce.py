"""Reproduce the paper: its runs, the GPC order selection, the claims, the figures.

    python -m experiments.paper.reproduce [--no-figures] [--no-claims] [--seeds 200] [--workers 2]

Writes ``results/metrics.csv`` (one row per experiment), ``results/trajectories/
<name>.csv``, each run's resolved config ``results/configs/<name>.yaml`` (what the
figures and the report read the run's bounds, samples and tuning from),
``results/gpc_order_selection.csv``, ``results/claims.csv`` (the claims and the
disturbance sub-claims of :mod:`experiments.claims.disturbance`, each row's
robustness label from ``results/multiverse.csv``, both written by
:mod:`experiments.claims.assemble`; the sweeps behind it, and
``results/claims_seeds.json``: the seeds it was run with, which
``experiments.checks.compare`` re-runs), ``results/bands/<name>.csv`` (each paper run
over the same seeds as one batch: per sample the median and 10–90 % band of y
and u, :func:`experiments.app.batch.bands`), ``results/run_statuses.csv`` (the run
status of every seed of those batches, counted) and ``figures/*.png|pdf``. Every
file is written whole or not at all.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

import pandas as pd
from omegaconf import DictConfig, OmegaConf

from nlgpc.metrics import STATUSES

from ..app import cache
from ..app.batch import bands, run_config_batch
from ..app.build import build, measure
from ..app.compose import compose_config
from ..app.entry import ConfigError, command
from ..app.io import FIGURES, RESULTS, write_csv, write_text
from ..app.models import order_selection
from ..app.post import trajectory_frame
from ..app.progress import progress
from ..app.provenance import write_provenance
from ..claims.assemble import claims_table, write_claims, write_claims_seeds
from ..claims.records import is_deterministic
from ..claims.robust import NOT_RUN
from ..studies.constraints import constraints_study
from .figures import draw_all
from .registry import EXPERIMENTS

ORDER_SELECTION_PLANTS = ("model1", "model2", "model3", "model4")
# = experiments.claims.evaluate.DEFAULT_SEEDS (tests/experiments/test_claims.py)
DEFAULT_SEEDS = 200


RUN_STATUSES = "run_statuses.csv"  # results/<this>: the status of each seed of the bands


def write_bands(
    configs: dict[str, DictConfig], seeds: Sequence[int], results_dir: Path = RESULTS
) -> dict[str, pd.DataFrame]:
    """Each paper run over ``seeds`` as one batch: ``<results_dir>/bands/<name>.csv``.

    Per sample ``t, w, n_running`` and the 10/50/90 % quantiles of y and u across
    the seeds still running (:func:`experiments.app.batch.bands`); ``n_running`` falls
    where a seed's run left the plant's envelope. Beside them
    ``<results_dir>/run_statuses.csv``: per run and status (method §13) the number of
    seeds and which (:func:`status_counts`), so that a seed that ends locked on an
    input bound (``saturated``) is counted, not only one that left the envelope; a
    noise-free run (every seed the same) counts once.
    """
    out, statuses = {}, []
    seeds = [int(s) for s in seeds]
    for name, cfg in configs.items():
        out[name], status = cache.cached(
            "bands", [_resolved(cfg), seeds], lambda c=cfg: _bands(c, seeds)
        )
        write_csv(out[name], Path(results_dir) / "bands" / f"{name}.csv")
        k = 1 if is_deterministic(cfg) else len(status)  # a noise-free run counts once
        statuses.append(status_counts(name, seeds[:k], status[:k]))
    write_csv(pd.concat(statuses, ignore_index=True), Path(results_dir) / RUN_STATUSES)
    return out


def _bands(cfg: DictConfig, seeds: Sequence[int]) -> tuple[pd.DataFrame, list[str]]:
    """The bands of ``cfg`` over ``seeds`` and each seed's run status."""
    res, metrics = run_config_batch(cfg, seeds)
    return bands(res), list(metrics["status"])


def status_counts(name: str, seeds: Sequence[int], status: Sequence[str]) -> pd.DataFrame:
    """One row per status of run ``name`` over ``seeds``: ``run, status, seeds, which``
    (``which``: the seeds, space-separated, when at most 20 have that status)."""
    rows = []
    for st in STATUSES:
        which = [s for s, x in zip(seeds, status, strict=True) if x == st]
        if which:
            listed = " ".join(str(s) for s in which) if len(which) <= 20 else ""
            rows.append({"run": name, "status": st, "seeds": len(which), "which": listed})
    return pd.DataFrame(rows, columns=["run", "status", "seeds", "which"])


def run_paper(
    overrides: Sequence[str] = (), configs: dict[str, DictConfig] | None = None
) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """Every run of ``EXPERIMENTS``: metrics (one row each) and trajectories by name.

    ``configs``, if given, receives each run's composed config by name.
    """
    rows, trajectories = [], {}
    for name in progress(list(EXPERIMENTS), desc="paper runs"):
        cfg = compose_config([f"experiment={name}", *overrides])
        row, trajectories[name] = cache.cached("paper-run", _resolved(cfg), lambda c=cfg: _run(c))
        rows.append(row)
        if configs is not None:
            configs[name] = cfg
    return pd.DataFrame(rows), trajectories


def _run(cfg: DictConfig) -> tuple[dict, pd.DataFrame]:
    """One paper run: its metrics row and its trajectory (plant units or ``*_dev``)."""
    exp = build(cfg)
    result = exp.run()
    return measure(exp, result), trajectory_frame(result, exp.scaling, exp.controller)


def _resolved(cfg: DictConfig) -> str:
    """The config as text: what a run depends on besides the code (the cache's key)."""
    return OmegaConf.to_yaml(cfg, resolve=True)


def write_runs(
    metrics: pd.DataFrame,
    trajectories: dict[str, pd.DataFrame],
    configs: dict[str, DictConfig],
    results_dir: Path = RESULTS,
) -> None:
    """Write :func:`run_paper`'s output into ``results_dir``: ``metrics.csv``,
    ``trajectories/<name>.csv`` and each run's resolved config ``configs/<name>.yaml``."""
    results_dir = Path(results_dir)
    write_csv(metrics, results_dir / "metrics.csv")
    for name, df in trajectories.items():
        write_csv(df, results_dir / "trajectories" / f"{name}.csv")
        write_text(_resolved(configs[name]), results_dir / "configs" / f"{name}.yaml")


def order_selection_table(order_seed: int = 0) -> pd.DataFrame:
    """method §8 / A15: the "best-fitting CARMA" order table for each paper model."""
    tables = []
    for plant_name in ORDER_SELECTION_PLANTS:
        over = [f"plant={plant_name}", "controller=gpc", f"controller.order_seed={order_seed}"]
        table = order_selection(build(compose_config(over)).plant, order_seed)[1].copy()
        table.insert(0, "plant", plant_name)
        tables.append(table)
    return pd.concat(tables, ignore_index=True)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    parser.add_argument("--no-claims", action="store_true", help="skip the claim verdicts")
    parser.add_argument("--seeds", type=int, default=DEFAULT_SEEDS,
                        help="noise seeds 0 … N-1 of the claims and of the bands")  # fmt: skip
    parser.add_argument("--workers", type=int, default=2, help="processes of the claims")
    parser.add_argument("--cache", type=Path, default=None, metavar="DIR",
                        help="keep each run in DIR and give it again while code and config are "
                        "unchanged (experiments.app.cache; make figures: .cache/runs)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.seeds < 1:
        raise ConfigError(f"--seeds: must be >= 1, got {args.seeds}")
    if args.cache is not None and args.cache.exists() and not args.cache.is_dir():
        raise ConfigError(
            f"--cache: {args.cache} is a file; give a directory (make figures: .cache/runs)"
        )
    with cache.enabled(args.cache):
        reproduce(args)


def reproduce(args: argparse.Namespace) -> None:
    """:func:`main` with its arguments parsed."""
    t0 = time.perf_counter()
    configs: dict[str, DictConfig] = {}
    metrics, trajectories = run_paper(configs=configs)
    write_runs(metrics, trajectories, configs)
    print(f"{len(EXPERIMENTS)} paper runs: {time.perf_counter() - t0:.2f} s -> results/metrics.csv")
    t1 = time.perf_counter()
    write_csv(
        cache.cached("order-selection", [], order_selection_table),
        RESULTS / "gpc_order_selection.csv",
    )
    print(
        f"GPC order selection: {time.perf_counter() - t1:.2f} s -> results/gpc_order_selection.csv"
    )
    t1 = time.perf_counter()
    write_bands(configs, range(args.seeds))
    print(
        f"bands: {len(configs)} runs x {args.seeds} seeds, {time.perf_counter() - t1:.2f} s "
        "-> results/bands/"
    )
    if not args.no_claims:
        t1 = time.perf_counter()
        table, out = claims_table(range(args.seeds), workers=args.workers)
        if (table["robust"] == NOT_RUN).all() or table["robust"].str.startswith("unknown").any():
            print("claims: robustness labels not current; run `make multiverse` to label them")
        write_claims(table, out)
        write_claims_seeds(range(args.seeds))
        print(
            f"claims C1-C7 and disturbances: {out.n_runs} runs, "
            f"{time.perf_counter() - t1:.2f} s -> "
            f"results/claims.csv, {len(out.sweeps)} files in results/sweeps/"
        )
        print(table[["claim", "verdict"]].to_string(index=False))
    t1 = time.perf_counter()
    constraints_study(RESULTS, None if args.no_figures else FIGURES)
    print(
        f"constraints beyond the paper: {time.perf_counter() - t1:.2f} s -> results/constraints.csv"
    )
    if not args.no_figures:
        t1 = time.perf_counter()
        paths = draw_all()
        print(f"figures: {time.perf_counter() - t1:.2f} s -> {len(paths)} files in figures/")
    write_provenance()  # results/provenance.json: versions, platform, config hashes, seeds
    if cache.active() is not None:
        hit, miss = cache.counts()
        print(
            f"cache {cache.active()}: {hit} of {hit + miss} results given again, {miss} made "
            "(make figures CACHE= makes every one)"
        )
    print(f"total: {time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    command(main)
