"""Size limits checked before a run allocates anything: its trajectory and all its arrays.

Before :func:`experiments.app.build.build` builds a controller: the stored trajectory
(times the seeds of a batch) against ``max_trajectory_mb``, and an estimate of every
float64 array the run allocates (:func:`memory_estimate`) against the physical memory,
naming the key whose term dominates (``controller.N2 = 100000``: four ``N2 × N2``
matrices of 75 GiB each).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

from omegaconf import DictConfig

from .entry import ConfigError

BYTES_PER_VALUE = 8  # float64
TRAJECTORY_FIXED_COLUMNS = 10  # t, w, y, u, x, p_trace, p_cond, dead_zone, dtheta, pole_radius
# N2 × N2 arrays, as measured with tracemalloc (tests/experiments/test_cli_warnings.py):
# per member of a batch the predictor's step-response Toeplitz G
# (nlgpc.prediction.toeplitz_response) and its Γ_i matrix Gm; once the cost's P-filter
# matrix Pm (nlgpc.controllers.base), the Γ_i list Gm is stacked from and the temporaries
# of the Diophantine recursion
HORIZON_SQUARES_PER_MEMBER = 2
HORIZON_SQUARES_SHARED = 5
LOOP_RECORDS = 3  # y, u, x per sample and member (nlgpc.loop)
LOOP_BUFFERS = 2  # the y and u history buffers, pre-history pad included (nlgpc.loop)
FRAME_COPIES = 2  # the trajectory's DataFrame and the arrays it is copied from
WRITER_BYTES = 16 * 2**20  # pandas formats a CSV ~100000 cells at a time, as Python strings


def trajectory_columns(cfg: DictConfig) -> int:
    """Columns of a run's stored trajectory: t, w, y, u, x, one ŷ per horizon step, θ̂.

    θ̂'s size is read off the plant's config (the controller's model may differ by
    a few entries; the estimate is for the size limit only).
    """
    pc, cc = cfg.plant, cfg.controller
    return TRAJECTORY_FIXED_COLUMNS + _n_yhat(cc) + _n_params(pc)


def _n_yhat(cc: DictConfig) -> int:
    return max(int(cc.N2) - int(cc.N1) + 1, 1)


def _n_params(pc: DictConfig) -> int:
    if pc.kind in ("cstr", "user"):
        return int(pc.model_nA) + sum(int(n) + 1 for n in pc.model_nB)
    n = len(pc.A) - 1 + sum(len(b) if isinstance(b, Sequence) else 1 for b in pc.B)
    return n + (len(pc.B_bl) if pc.B_bl is not None else 0)


@dataclass(frozen=True)
class MemoryEstimate:
    """Bytes of the float64 arrays of one run, by the config key that sizes them."""

    horizon: float  # the N2 × N2 matrices (controller.N2)
    history: float  # the pre-history pad of the buffers (controller.memory, controller.N2)
    records: float  # per-sample records and the trajectory frame (samples)

    @property
    def total(self) -> float:
        """All of it, bytes."""
        return self.horizon + self.history + self.records

    def dominant_key(self) -> str:
        """The config key to lower: the one whose arrays are the largest."""
        terms = {"controller.N2": self.horizon, "controller.memory": self.history}
        terms["samples"] = self.records
        return max(terms, key=lambda k: terms[k])


def memory_estimate(cfg: DictConfig) -> MemoryEstimate:
    """An upper estimate of the float64 arrays one run of ``cfg`` allocates (bytes).

    Per member of a batch: the loop's per-sample records, its two history buffers (the pad
    is :func:`nlgpc.controllers.base.history_pad`) and the predictor's ``N2 × N2``
    matrices; once: the cost's ``N2 × N2`` filter matrix, the trajectory frame(s) and the
    CSV writer's buffer. A test keeps it above the peak ``tracemalloc`` measures.
    """
    cc = cfg.controller
    S = max(int(cfg.n_seeds), 1)
    n = int(cfg.samples)
    N2 = max(int(cc.N2), 1)
    n_par = _n_params(cfg.plant)
    memory = int(cc.memory) if cc.get("memory") is not None else 0
    lags = n_par + len(cc.P) + len(cc.T)  # a generous bound on the model's lags and filters
    per_sample = LOOP_RECORDS + _n_yhat(cc) + n_par
    frames = S if cfg.get("all_trajectories") and S > 1 else 1
    records = (n * per_sample * S + FRAME_COPIES * n * trajectory_columns(cfg) * frames) + (
        LOOP_BUFFERS * (n + 1) * S
    )
    history = LOOP_BUFFERS * (memory + lags) * S
    horizon = N2 * N2 * (HORIZON_SQUARES_PER_MEMBER * S + HORIZON_SQUARES_SHARED)
    history += LOOP_BUFFERS * N2 * S
    return MemoryEstimate(
        horizon=float(horizon * BYTES_PER_VALUE),
        history=float(history * BYTES_PER_VALUE),
        records=float(records * BYTES_PER_VALUE + WRITER_BYTES),
    )


def physical_memory() -> float:
    """This machine's physical memory, bytes (inf where the system does not say)."""
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return math.inf


def _size(b: float) -> str:
    for unit, scale in (("GiB", 2**30), ("MiB", 2**20)):
        if b >= scale:
            return f"{b / scale:,.1f} {unit}"
    return f"{b / 2**10:,.1f} KiB"


def check_size(cfg: DictConfig, limit: float | None = None) -> None:
    """Refuse a run whose trajectory or arrays would not fit, before allocating any.

    ``limit`` is the memory the arrays may take (bytes; default this machine's
    physical memory).
    """
    mb_limit = cfg.max_trajectory_mb  # > 0 and n_seeds >= 1: checked by validate.check_config
    cols = trajectory_columns(cfg)
    seeds = int(cfg.n_seeds)
    mb = int(cfg.samples) * cols * seeds * BYTES_PER_VALUE / 1e6
    if mb > float(mb_limit):
        times = f" × {seeds} seeds" if seeds > 1 else ""
        raise ConfigError(
            f"samples: {cfg.samples} samples × {cols} columns{times} need {mb:,.0f} MB of "
            f"trajectory, above max_trajectory_mb = {mb_limit:g}; lower samples or raise "
            "max_trajectory_mb"
        )
    est = memory_estimate(cfg)
    limit = physical_memory() if limit is None else limit
    if est.total > limit:
        key = est.dominant_key()
        raise ConfigError(
            f"{key}: the run's arrays need about {_size(est.total)} ({key} = "
            f"{_value(cfg, key)}, samples = {cfg.samples}, n_seeds = {seeds}), more than this "
            "machine's "
            f"{_size(limit)} of memory; lower {key}"
        )


def _value(cfg: DictConfig, key: str) -> object:
    node: object = cfg
    for part in key.split("."):
        node = node[part]  # type: ignore[index]
    return node
