"""The yardsticks' true limit (method §10.2): the full-horizon optimal control of the
known, noise-free plant, solved from several starts (:func:`nlgpc.optimal.solve`),
replayed through the plant itself, and the solver's stages as the rows of
``results/yardsticks_limit.csv`` (:mod:`experiments.studies.yardsticks`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from nlgpc.optimal import Limit, dynamics_of, solve, static_start

from ..app.build import build
from ..app.compose import compose_config
from ..app.post import t_post
from .yardsticks_runs import DE_MODELS, PRESETS, Measured, paired_ratio

LIMIT = "optimal"  # the limit: the post-start-up IAE minimised
LIMIT_WHOLE = "optimal_whole"  # the whole run's IAE minimised
ZERO_IAE = 1e-6  # a limit below this is zero (deadbeat): ratios to it are inf
LIMITS = {  # the limit's row name → the first sample of the IAE it minimises
    LIMIT: "post",  # the issue's: the post-start-up IAE, the start-up inputs free
    LIMIT_WHOLE: "whole",  # the whole run's IAE, from the first sample an input moves
}


def limit_ratio(iae: np.ndarray, limit: float) -> np.ndarray:
    """Per seed ``iae / limit`` (:func:`paired_ratio` with the one noise-free limit).

    An IAE below :data:`ZERO_IAE` is zero to the solver's precision: over a zero limit
    the ratio is 1 for a zero IAE (the limit's own row) and inf for any other.
    """
    iae = np.asarray(iae, dtype=float)
    if not math.isfinite(limit):
        return np.full(iae.shape, np.nan)
    if limit >= ZERO_IAE:
        return paired_ratio(iae, np.full(iae.shape, limit))
    return np.where(iae < ZERO_IAE, 1.0, np.inf)


@dataclass
class LimitRun:
    """One limit of one model: the solver's result and its replay through the plant."""

    limit: Limit
    runs: Measured  # the replay, as one "seed"
    replay_error: float  # max |y(replay) − y(solver)|, plant units


def limit_setup(model: str) -> tuple[object, np.ndarray, tuple[float, float]]:
    """The noise-free plant, the setpoint schedule and the input bounds of ``model``'s
    paper experiment (the adaptive NLGPC preset's)."""
    nl, _ = PRESETS[model]
    noise = ["plant.noise_var=0.0"] if model in DE_MODELS else []
    exp = build(compose_config([*nl, *noise]))
    return exp.plant, exp.w, exp.bounds


def solve_limit(
    model: str,
    nlgpc_u: np.ndarray,
    window: str = "post",
    starts: Sequence[str] | None = None,
    nmpc_u: np.ndarray | None = None,
) -> LimitRun:
    """A limit of ``model`` (module docstring): solve, then replay through the plant.

    ``nlgpc_u`` is the noise-free adaptive NLGPC run's input, one of the starts, and
    ``nmpc_u`` (models 1–4) the noise-free NMPC's at the sweep's longest horizon, another;
    ``window`` is ``"post"`` (:data:`LIMIT`) or ``"whole"`` (:data:`LIMIT_WHOLE`);
    ``starts`` keeps only the named starts (default all: ``nlgpc``, ``static``, ``rest``
    and ``nmpc`` when given).
    """
    plant, w, bounds = limit_setup(model)
    dyn = dynamics_of(plant)
    t0 = t_post(w)
    first = {"post": t0, "whole": dyn.delay}[window]
    every = {
        "nlgpc": np.asarray(nlgpc_u, dtype=float),
        "static": static_start(dyn, w, bounds),
        "rest": np.full(w.size, float(plant.u_rest)),  # type: ignore[attr-defined]
    }
    if nmpc_u is not None:
        every["nmpc"] = np.asarray(nmpc_u, dtype=float)
    chosen = {k: v for k, v in every.items() if starts is None or k in starts}
    lim = solve(dyn, w, first, bounds, chosen)
    y = _replay(plant, lim.u)
    stopped = y.size < w.size
    err = math.inf if stopped else float(np.max(np.abs(y - lim.y)))
    post = np.arange(w.size) >= t0
    if stopped:
        row = dict.fromkeys(("iae_post", "iae_high", "iae_low", "iae_whole"), math.inf)
    else:
        e = np.abs(w - y)
        row = {
            "iae_post": float(e[post].sum()),
            "iae_high": float(e[post & (w == w.max())].sum()),
            "iae_low": float(e[post & (w == w.min())].sum()),
            "iae_whole": float(e[dyn.delay :].sum()),
        }
    # No offset: a limit anticipates each change by as many samples as pays, so the
    # samples before a change are no steady window (NaN).
    df = pd.DataFrame([{**row, "offset_post": math.nan, "unstable": stopped}])
    nan = math.nan
    return LimitRun(lim, Measured(df, 0.0, (nan, nan, nan), lim.u), err)


def _replay(plant: object, u: np.ndarray) -> np.ndarray:
    """The plant's own outputs for the inputs ``u`` (noise-free, from rest); shorter than
    ``u`` if the output left the envelope (the loop would have stopped there)."""
    lo, hi = plant.envelope  # type: ignore[attr-defined]
    y = [float(plant.reset(np.random.default_rng(0)))]  # type: ignore[attr-defined]
    for t in range(u.size - 1):
        v = float(plant.step(float(u[t])))  # type: ignore[attr-defined]
        if not (math.isfinite(v) and lo <= v <= hi):
            break
        y.append(v)
    return np.asarray(y)


def limit_rows(model: str, name: str, lr: LimitRun) -> list[dict[str, object]]:
    """Rows of ``results/yardsticks_limit.csv`` for the limit ``name`` of ``model``: per
    start its starting inputs (stage 0) and every solver stage (1, 2, …)."""
    rows: list[dict[str, object]] = []
    for run in lr.limit.runs:
        best = run.name == lr.limit.start
        base = {
            "model": model,
            "controller": name,
            "window_first": lr.limit.first,
            "start": run.name,
            "best": best,
        }
        rows.append(
            {
                **base,
                "stage": 0,
                "eps": math.nan,
                "status": math.nan,
                "message": "the starting inputs",
                "nit": 0,
                "nfev": 1,
                "smoothed": math.nan,
                "iae": run.iae_start,
                "replay_error": math.nan,
            }
        )
        for k, st in enumerate(run.stages, start=1):
            last = best and k == len(run.stages)
            rows.append(
                {
                    **base,
                    "stage": k,
                    "eps": st.eps,
                    "status": st.status,
                    "message": st.message,
                    "nit": st.nit,
                    "nfev": st.nfev,
                    "smoothed": st.smoothed,
                    "iae": st.iae,
                    "replay_error": lr.replay_error if last else math.nan,
                }
            )
    return rows
