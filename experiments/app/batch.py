"""Many seeds of one experiment at once: the batched engine behind ``n_seeds``.

    results, metrics = run_config_batch(cfg, seeds=range(1000))
    q = bands(results)   # per-sample 10/50/90 % quantiles of y and u across seeds

Member with seed s is the single run with ``seed=s`` (tests/experiments/test_batch.py).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from nlgpc import BatchResult, run_batch
from nlgpc.loop import Result

from .build import ConfigError, Experiment, build, measure
from .console import IAE_WHOLE
from .io import write_csv, write_text
from .post import trajectory_frame
from .prerun import plant_warnings

log = logging.getLogger("nlgpc")

QUANTILES = (0.1, 0.5, 0.9)


def run_experiment_batch(
    exp: Experiment,
    seeds: Sequence[int],
    *,
    lam: Sequence[float] | None = None,
    forgetting: Sequence[float] | None = None,
    health: bool = False,
) -> BatchResult:
    """Run a built experiment once per seed, all seeds in one batch.

    ``lam`` and ``forgetting`` optionally give each member its own controller weight λ
    and estimator forgetting factor (one per seed, see :func:`nlgpc.run_batch`);
    ``health`` records the covariance's condition number per sample.
    """
    return run_batch(
        exp.plant,
        exp.controller,
        exp.w,
        rngs=[np.random.default_rng(int(s)) for s in seeds],
        bounds=exp.bounds,
        estimator=exp.estimator,
        theta=exp.theta,
        scaling=exp.scaling,
        u_init=exp.u_init,
        y_init=exp.y_init,
        true_theta=exp.true_theta,
        lam=lam,
        forgetting=forgetting,
        health=health,
    )


def run_config_batch(
    cfg: DictConfig, seeds: Sequence[int] | None = None
) -> tuple[BatchResult, pd.DataFrame]:
    """Build ``cfg`` and run it for every seed: ``(batch, metrics with a seed column)``.

    ``seeds`` defaults to ``cfg.seed … cfg.seed + cfg.n_seeds − 1``.
    """
    return measure_batch(build(cfg), config_seeds(cfg, seeds))


def config_seeds(cfg: DictConfig, seeds: Sequence[int] | None = None) -> list[int]:
    """``seeds`` as a list, or ``cfg.seed … cfg.seed + cfg.n_seeds − 1``."""
    if seeds is None:
        n = int(cfg.get("n_seeds", 1))
        if n < 1:
            raise ConfigError(f"n_seeds: must be >= 1, got {n}")
        if int(cfg.seed) < 0:
            raise ConfigError(f"seed: must be >= 0, got {cfg.seed}")
        seeds = range(int(cfg.seed), int(cfg.seed) + n)
    out = [int(s) for s in seeds]
    if not out or min(out) < 0:  # a caller's list (a study's seeds), not a config key
        raise ConfigError(f"seeds: must be one or more integers >= 0, got {out[:5]}")
    return out


def measure_batch(
    exp: Experiment, seeds: Sequence[int], *, health: bool = False
) -> tuple[BatchResult, pd.DataFrame]:
    """Run a built experiment for every seed; the metrics rows as the single runs' (+ seed)."""
    res = run_experiment_batch(exp, seeds, health=health)
    rows = []
    for i, seed in enumerate(seeds):
        row = member_row(exp, res.member(i))
        row["seed"] = seed
        rows.append(row)
    res.extra["seeds"] = list(seeds)
    return res, pd.DataFrame(rows)


def member_row(exp: Experiment, result: Result) -> dict[str, Any]:
    """The metrics row of one member: what :func:`experiments.app.build.run_config` gives the
    single run (labels, method §13 metrics, offset threshold, status, reason)."""
    return measure(exp, result)


def write_seeds(cfg: DictConfig, out_dir: Path) -> dict[str, Any]:
    """``n_seeds`` > 1: run the seeds as one batch and write the run's files into ``out_dir``.

    ``metrics.csv`` holds one row per seed (a ``seed`` column), ``bands.csv`` the
    per-sample quantiles (:func:`bands`), ``trajectory.csv`` the first seed, and
    ``trajectories.csv`` every seed in long format when ``all_trajectories``.
    Returns the first seed's row with ``iae`` replaced by the seeds' median, the one
    number the summary line shows and a sweeper minimises.
    """
    if cfg.n_seeds < 1:
        raise ConfigError(f"n_seeds: must be >= 1, got {cfg.n_seeds}")
    exp = build(cfg)
    for msg in [*exp.warnings, *plant_warnings(cfg, exp)]:
        log.warning("warning: %s", msg)
    res, metrics = measure_batch(exp, config_seeds(cfg), health=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(
        trajectory_frame(res.member(0), exp.scaling, exp.controller), out_dir / "trajectory.csv"
    )
    write_csv(bands(res), out_dir / "bands.csv")
    if cfg.all_trajectories:
        write_csv(trajectories(res, list(metrics["seed"])), out_dir / "trajectories.csv")
    write_text(OmegaConf.to_yaml(cfg, resolve=True), out_dir / "config.yaml")
    write_csv(metrics, out_dir / "metrics.csv")  # last: it marks the run complete
    row = metrics.iloc[0].to_dict()
    counts = metrics["status"].value_counts()
    status = ", ".join(f"{k} {v}" for k, v in counts.items())
    log.info(
        "%s: %s / %s / %d seeds from %d: median %s %.4g, status %s",
        row["name"],
        row["plant"],
        row["controller"],
        len(metrics),
        row["seed"],
        IAE_WHOLE,
        metrics["iae"].median(),
        status,
    )
    return {**row, "iae": float(metrics["iae"].median())}


def bands(res: BatchResult, quantiles: Sequence[float] = QUANTILES) -> pd.DataFrame:
    """Per sample, the quantiles of y and u across the members still running.

    Columns ``t, w, n_running, y_q10, y_q50, y_q90, u_q10, …``; a sample where no
    member runs any more has NaN quantiles.
    """
    out: dict[str, Any] = {"t": np.arange(res.samples), "w": res.w}
    running = np.isfinite(res.y)
    out["n_running"] = running.sum(axis=1)
    for name, arr in (("y", res.y), ("u", res.u)):
        qs = _nanquantiles(arr, quantiles)
        for q, col in zip(quantiles, qs, strict=True):
            out[f"{name}_q{round(100 * q):d}"] = col
    return pd.DataFrame(out)


def _nanquantiles(arr: np.ndarray, quantiles: Sequence[float]) -> list[np.ndarray]:
    """Quantiles along the member axis ignoring NaN (frozen members); NaN rows stay NaN."""
    ok = np.isfinite(arr).any(axis=1)
    out = [np.full(arr.shape[0], np.nan) for _ in quantiles]
    if ok.any():
        qs = np.nanquantile(arr[ok], list(quantiles), axis=1)
        for j in range(len(quantiles)):
            out[j][ok] = qs[j]
    return out


def trajectories(res: BatchResult, seeds: Sequence[int]) -> pd.DataFrame:
    """Every member's trajectory in long format: ``seed, t, w, y, u, x`` (samples it ran)."""
    frames = []
    for i, seed in enumerate(seeds):
        n = int(res.stop[i])
        frames.append(
            pd.DataFrame(
                {
                    "seed": seed,
                    "t": np.arange(n),
                    "w": res.w[:n],
                    "y": res.y[:n, i],
                    "u": res.u[:n, i],
                    "x": res.x[:n, i],
                }
            )
        )
    return pd.concat(frames, ignore_index=True)
