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

from nlgpc.bounds import Lifted, Problem, relax
from nlgpc.optimal import DifferenceEquation, Limit, dynamics_of, solve, static_start

from ..app.build import build
from ..app.compose import compose_config
from ..app.post import t_post
from .yardsticks_runs import DE_MODELS, PRESETS, Measured, paired_ratio

LIMIT = "optimal"  # the limit: the post-start-up IAE minimised
LIMIT_WHOLE = "optimal_whole"  # the whole run's IAE minimised
ZERO_IAE = 1e-6  # a limit below this is zero (deadbeat): ratios to it are inf
N_STARTS = 30  # starts per limit at least: the named ones, then random ones up to this
KEEP = 3  # random starts screened by their first stage: the best KEEP go on (optimal.solve)
RANDOM_SEED = 25  # random start i draws from default_rng([RANDOM_SEED, i])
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


def random_start(i: int, base: np.ndarray, bounds: tuple[float, float]) -> np.ndarray:
    """Random start ``i``: ``base`` plus white noise of standard deviation half its range
    (plus 0.1 % of the bounds' width), clipped into the bounds; reproducible by ``i``
    alone (:data:`RANDOM_SEED`)."""
    rng = np.random.default_rng([RANDOM_SEED, i])
    lo, hi = bounds
    sigma = 0.5 * float(np.ptp(base)) + 1e-3 * (hi - lo)
    return np.clip(base + sigma * rng.standard_normal(base.size), lo, hi)


def relaxation_start(dyn: object, w: np.ndarray, first: int, bounds: tuple[float, float]):
    """The inputs of the convex relaxation's LP (:func:`nlgpc.bounds.relax`) over the
    input bounds, the last one held; ``None`` for a plant the relaxation does not lift
    (bilinear, the CSTR)."""
    if not isinstance(dyn, DifferenceEquation) or dyn.c is not None or len(dyn.B) > 2:
        return None
    lifted = Lifted.of(dyn, w.size)
    prob = Problem(lifted, dyn, w, first)
    lo, hi = np.full(lifted.m, bounds[0]), np.full(lifted.m, bounds[1])
    u = relax(prob, lo, hi).u
    return np.concatenate([u, np.full(w.size - u.size, u[-1])])


def solve_limit(
    model: str,
    nlgpc_u: np.ndarray,
    window: str = "post",
    starts: Sequence[str] | None = None,
    nmpc_u: np.ndarray | None = None,
    best_u: np.ndarray | None = None,
) -> LimitRun:
    """A limit of ``model`` (module docstring): solve, then replay through the plant.

    ``nlgpc_u`` is the noise-free adaptive NLGPC run's input, one of the starts, and
    ``nmpc_u`` (models 1–4) the noise-free NMPC's at the sweep's longest horizon, another;
    ``best_u`` the noise-free controller's with the lowest IAE on the window
    (``best_controller``: the limit is then at most every controller's IAE);
    ``window`` is ``"post"`` (:data:`LIMIT`) or ``"whole"`` (:data:`LIMIT_WHOLE`);
    ``starts`` keeps only the named starts (default all: ``nlgpc``, ``static``, ``rest``,
    ``nmpc`` and ``best_controller`` when given, ``relaxation`` on models 1–3
    (:func:`relaxation_start`), then ``random<i>`` up to :data:`N_STARTS`
    (:func:`random_start`, around ``static`` for even i and ``nlgpc`` for odd), the
    random ones screened by their first stage with the best :data:`KEEP` carried on
    (:func:`nlgpc.optimal.solve`).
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
    if best_u is not None and np.shape(best_u) == w.shape:  # a run stopped early: none
        every["best_controller"] = np.asarray(best_u, dtype=float)
    if starts is None or "relaxation" in starts:
        rel = relaxation_start(dyn, w, first, bounds)
        if rel is not None:
            every["relaxation"] = rel
    named = len(every)
    bases = (every["static"], every["nlgpc"])
    for i in range(max(N_STARTS - named, 0)):
        every[f"random{i:02d}"] = random_start(i, bases[i % 2], bounds)
    chosen = {k: v for k, v in every.items() if starts is None or k in starts}
    randoms = [k for k in chosen if k.startswith("random")]
    lim = solve(dyn, w, first, bounds, chosen, screened=randoms, keep=KEEP)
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
