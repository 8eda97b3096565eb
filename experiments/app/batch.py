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
        **exp.loop_args(),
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
    """``seeds`` as a list, or ``cfg.seed … cfg.seed + cfg.n_seeds − 1`` (checked by
    :func:`~experiments.app.build.build`)."""
    if seeds is None:
        seeds = range(int(cfg.seed), int(cfg.seed) + int(cfg.get("n_seeds", 1)))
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
        row = measure(exp, res.member(i))
        row["seed"] = seed
        rows.append(row)
    res.extra["seeds"] = list(seeds)
    return res, pd.DataFrame(rows)


member_row = measure
"""The metrics row of one member: the single run's (:func:`experiments.app.build.measure`)."""


def write_run(cfg: DictConfig, out_dir: Path) -> dict[str, Any]:
    """Build, warn, simulate and measure ``cfg``; write its files into ``out_dir``.

    Everything is built (and so validated) before anything is simulated or written.
    ``metrics.csv`` (written last: it marks the run complete) holds the run's row, or with
    ``n_seeds > 1`` one row per seed (a ``seed`` column) of one batch; then ``bands.csv``
    holds the per-sample quantiles (:func:`bands`), ``trajectory.csv`` the first seed and
    ``trajectories.csv`` every seed in long format when ``all_trajectories``. Returns the
    run's row; for a batch the first seed's with ``iae`` the seeds' median, the one number
    the summary line shows and a sweeper minimises.
    """
    exp = build(cfg)
    for msg in [*exp.warnings, *plant_warnings(cfg, exp)]:
        log.warning("warning: %s", msg)
    if cfg.n_seeds == 1:
        result = exp.run()
        row = measure(exp, result)
        metrics = pd.DataFrame([row])
        files = {"trajectory.csv": trajectory_frame(result, exp.scaling, exp.controller)}
    else:
        res, metrics = measure_batch(exp, config_seeds(cfg), health=True)
        files = {
            "trajectory.csv": trajectory_frame(res.member(0), exp.scaling, exp.controller),
            "bands.csv": bands(res),
        }
        if cfg.all_trajectories:
            files["trajectories.csv"] = trajectories(res, list(metrics["seed"]))
    out_dir.mkdir(parents=True, exist_ok=True)
    for name, frame in files.items():
        write_csv(frame, out_dir / name)
    write_text(OmegaConf.to_yaml(cfg, resolve=True), out_dir / "config.yaml")
    write_csv(metrics, out_dir / "metrics.csv")  # last: it marks the run complete
    if cfg.n_seeds == 1:
        return row
    row = metrics.iloc[0].to_dict()
    status = ", ".join(f"{k} {v}" for k, v in metrics["status"].value_counts().items())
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
