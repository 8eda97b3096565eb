"""A stored run of the paper, read back from ``results/``: what the figures and the report need.

Each run of the registry (:data:`experiments.paper.registry.EXPERIMENTS`) leaves
``results/trajectories/<name>.csv``, its row of ``results/metrics.csv``, its resolved
config ``results/configs/<name>.yaml`` and, over the claims' seeds,
``results/bands/<name>.csv``. :func:`load_run` reads the first three into a
:class:`Run`; :func:`read_bands` and :func:`band_facts` read the fourth. Nothing here
draws (no matplotlib): the report reads runs through this module too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from ..app.compose import compose_config
from ..app.csvfile import read_csv
from ..app.io import RESULTS
from ..app.rules import check_trajectory_length
from ..app.settings import Settings, settings
from .registry import EXPERIMENTS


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
    def settings(self) -> Settings:
        """The run's settings, read from its stored config (:mod:`experiments.app.settings`)."""
        return settings(self.config)

    @property
    def u_bounds(self) -> tuple[float, float]:
        """The input bounds the run used."""
        return self.settings.u_bounds

    @property
    def minutes_per_sample(self) -> float | None:
        """The CSTR's sampling interval in minutes (None for a difference-equation plant)."""
        return self.settings.Ts_min if self.kind == "cstr" else None

    @property
    def preview(self) -> bool:
        """Whether the controller knew the future setpoint over its horizon (A17)."""
        return self.settings.preview

    @property
    def horizon(self) -> int:
        """N2, the samples ahead the controller sees the setpoint when previewing."""
        return self.settings.N2

    def tuning(self) -> str:
        """``GPC, N1=2, N2=3, Nu=1, λ=0.0001`` from the run's config."""
        s = self.settings
        return f"{s.controller.upper()}, N1={s.N1}, N2={s.N2}, Nu={s.Nu}, λ={s.lam:g}"

    def noise(self) -> str:
        """The noise the run had, from its config."""
        s = self.settings
        if self.kind == "cstr":
            sd = s.noise_std
            return f"measurement noise σ = {sd:g} K" if sd > 0 else "no measurement noise"
        return f"noise variance {s.noise_var:g}" if s.noise_var > 0 else "no noise"

    def subtitle(self) -> str:
        """Tuning, noise, seed (and the preview) in one line."""
        preview = ", setpoint preview (A17)" if self.preview else ", no setpoint preview (A17)"
        return f"{self.tuning()}; {self.noise()}; seed {self.settings.seed}{preview}"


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
    return metrics_frame(read_csv(path, dtype={"reason": str}))


def metrics_frame(df: pd.DataFrame) -> pd.DataFrame:
    """A metrics table as read from its CSV, indexed by experiment name (``reason`` as text)."""
    df = df.copy()
    df["reason"] = df["reason"].fillna("")
    return df.set_index("name")


def read_config(name: str, results_dir: Path = RESULTS) -> dict[str, Any]:
    """The run's resolved config ``results/configs/<name>.yaml`` as plain containers.

    A results folder written before the configs were stored falls back to the
    composed preset (what ``reproduce`` runs without overrides).
    """
    path = Path(results_dir) / "configs" / f"{name}.yaml"
    cfg = OmegaConf.load(path) if path.exists() else compose_config([f"experiment={name}"])
    out = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(out, dict)
    return out  # type: ignore[return-value]


def run_from(name: str, row: pd.Series, data: pd.DataFrame, config: dict[str, Any]) -> Run:
    """The :class:`Run` of ``name`` from its metrics row, trajectory and resolved config."""
    samples = max(settings(config).samples, len(data))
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


def load_run(name: str, results_dir: Path = RESULTS, metrics: pd.DataFrame | None = None) -> Run:
    """Read one run's trajectory, metrics row and config from ``results_dir``."""
    results_dir = Path(results_dir)
    metrics = read_metrics(results_dir) if metrics is None else metrics
    if name not in metrics.index:
        raise KeyError(f"{name}: no row in {results_dir / 'metrics.csv'}")
    path = results_dir / "trajectories" / f"{name}.csv"
    data = read_csv(path, ("t", "y", "u"), rows=False)
    config = read_config(name, results_dir)
    row = metrics.loc[name]
    stored = results_dir / "configs" / f"{name}.yaml"
    check_trajectory_length(path, len(data), settings(config).samples, stored, row)  # whole
    return run_from(name, row, data, config)


def stop_annotation(run: Run) -> str | None:
    """The text marking a stopped run on its figure, or None if it ran to the end."""
    if run.stopped_at is None:
        return None
    text = f"run stopped at t = {run.stopped_at}"
    return f"{text}: {run.reason}" if run.reason else text


def read_bands(name: str, results_dir: Path = RESULTS) -> pd.DataFrame | None:
    """``results/bands/<name>.csv`` (None if the results folder has no bands)."""
    path = Path(results_dir) / "bands" / f"{name}.csv"
    return read_csv(path) if path.exists() else None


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
