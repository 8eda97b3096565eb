"""The yardsticks' measurements: one configuration's per-seed post-start-up numbers, an
NMPC's solve record, the noise floor of a noisy run, and the paired ratios of a
controller to a floor (:mod:`experiments.studies.yardsticks`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from nlgpc.floor import iae_floor
from nlgpc.loop import BatchResult

from ..app.batch import run_experiment_batch
from ..app.build import build
from ..app.compose import compose_config
from ..app.post import finite_median, post_metrics, t_post
from ..app.settings import settings
from ..claims.rows import quantile

PRESETS = {  # model → (adaptive NLGPC, adaptive GPC) overrides, Table 1's tuning
    "model1": (["experiment=fig1"], ["experiment=fig2"]),
    "model2": (["experiment=fig3"], ["experiment=fig4"]),
    "model3": (["experiment=fig5"], ["experiment=fig6"]),
    "model4": (["experiment=fig7"], ["experiment=model4_gpc"]),
    "cstr": (["experiment=fig8"], ["plant=cstr", "controller=gpc"]),
}
DE_MODELS = ("model1", "model2", "model3", "model4")  # difference equations: floors, noise
FLOORS = ("nmpc_local", "nlgpc_fixed")
HORIZONS = (3, 5, 10, 20, 50)  # the NMPC horizon sweep, N2 = Nu, N1 = 1
MULTISTART_HORIZONS = (5, 10, 20)  # the sweep's horizons that also get a multistart row
ADAPTIVE = {  # the controllers measured against the floors, and their figure labels
    "nlgpc_adaptive": "NLGPC",
    "gpc_adaptive": "GPC λ=1e-4",
    "gpc_adaptive_lam1": "GPC λ=1",
}


def sweep_name(N2: int, kind: str = "local") -> str:
    """The controller name of the horizon sweep's NMPC at ``N2`` (``nmpc_local_N<N2>``,
    ``kind = "multistart"``: ``nmpc_multistart_N<N2>``)."""
    return f"nmpc_{kind}_N{N2}"


@dataclass
class Measured:
    """The per-seed post-start-up numbers of one configuration, and how it was run."""

    post: pd.DataFrame  # per seed: iae_post, offset_post, unstable, iae_high, _low, _whole
    lam: float  # controller.lam as run
    horizon: tuple[float, float, float]  # (N1, N2, Nu) as run (NaN for the limit)
    u: np.ndarray = field(repr=False)  # the first seed's inputs (plant units)
    solves: dict[str, float] = field(default_factory=dict)  # NMPC: :func:`solve_record`
    floor: tuple[float, float] = (math.nan, math.nan)  # noise floor, post and whole (NaN: none)


def solve_record(log: object) -> dict[str, float]:
    """An NMPC's :class:`~nlgpc.controllers.nmpc.SolveLog` over all its seeds: the number
    of IPOPT solves, how many stopped at the iteration cap, and the median and largest
    CPU milliseconds of one step (all its starts); empty for another controller."""
    if log is None:
        return {}
    steps = np.asarray(log.step_seconds, dtype=float) * 1e3
    return {
        "solves": float(len(log.capped)),
        "solves_capped": float(sum(log.capped)),
        "solve_ms_median": float(np.median(steps)) if steps.size else math.nan,
        "solve_ms_max": float(steps.max()) if steps.size else math.nan,
    }


def noise_floor(plant: object, res: BatchResult, first: int) -> tuple[float, float]:
    """The expected-IAE noise floor (:func:`nlgpc.floor.iae_floor`) of a noisy
    difference-equation plant over the post-start-up window (from ``first``) and the
    whole run (t ≥ d + 1); NaN for a noise-free run or another plant."""
    structure, nv = getattr(plant, "structure", None), float(getattr(plant, "noise_var", 0.0))
    if structure is None or not nv > 0.0:
        return math.nan, math.nan
    A = [1.0, *np.asarray(plant.theta, dtype=float)[: structure.nA]]  # type: ignore[attr-defined]
    d = structure.d
    return (
        iae_floor(A, d, nv, res.samples - first),
        iae_floor(A, d, nv, res.samples - d - 1),
    )


def level_iae(res: BatchResult, first: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per member the post-start-up IAE over the samples at the schedule's highest and at
    its lowest setpoint level, and the whole run's IAE from the first output an input
    moves (t ≥ d + 1); ``inf`` for a member stopped early."""
    w = res.w
    t = np.arange(w.size)
    post = t >= first
    hi_mask, lo_mask = post & (w == w.max()), post & (w == w.min())
    high, low, whole = (np.full(res.size, np.inf) for _ in range(3))
    for i in range(res.size):
        if res.stop[i] < res.samples:
            continue
        e = np.abs(w - res.y[:, i])
        high[i], low[i] = float(e[hi_mask].sum()), float(e[lo_mask].sum())
        whole[i] = float(e[res.d + 1 :].sum())
    return high, low, whole


def iae_runs(overrides: Sequence[str], seeds: Sequence[int]) -> Measured:
    """Post-start-up metrics per seed of one configuration (one batch)."""
    cfg = compose_config(list(overrides))
    exp = build(cfg)
    res = run_experiment_batch(exp, seeds)
    df = post_metrics(res)
    first = t_post(res.w)
    df["iae_high"], df["iae_low"], df["iae_whole"] = level_iae(res, first)
    s = settings(cfg)
    return Measured(
        df,
        s.lam,
        (float(s.N1), float(s.N2), float(s.Nu)),
        np.asarray(res.u[:, 0], dtype=float).copy(),
        solve_record(getattr(exp.controller, "log", None)),
        noise_floor(exp.plant, res, first),
    )


def paired_ratio(iae: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """Per seed ``iae / floor``: inf where the controller was unstable (``iae`` inf),
    NaN where the floor was (no yardstick on that seed)."""
    iae, floor = np.asarray(iae, dtype=float), np.asarray(floor, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = iae / floor
    return np.where(np.isfinite(floor), r, np.nan)


def spread(ratio: np.ndarray) -> tuple[float, float, float]:
    """Median, q10 and q90 of per-seed ratios (inf kept, NaN left out)."""
    return finite_median(ratio), quantile(list(ratio), 0.1), quantile(list(ratio), 0.9)
