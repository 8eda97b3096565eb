"""How tight the yardsticks' limit is: certified lower bounds, and the limit as a floor.

The limit of :mod:`experiments.studies.yardsticks` is the best IAE a local solver found
from its starts: an upper bound of the true minimum. For models 1–3 (linear dynamics
driven by ``u`` and ``u²``) :mod:`nlgpc.bounds` gives a certified lower bound, step by
step, each step's bound valid on its own (method §10.4):

- ``lp``: the LP relaxation with the three tangents (ends and middle of the input
  bounds) and the secant of each input, one solve;
- ``cuts``: tangent cuts added where the LP's point lies below ``v = u²``
  (:func:`nlgpc.bounds.relax`), converging to the convex relaxation;
- ``obbt``: one round of bound tightening with the limit as the objective's cap, on the
  inputs the relaxation exploits (``v − u² > GAPPED``) and their :data:`NEIGHBOURS`
  neighbours either side, then the cuts again;
- ``bnb``: spatial branch and bound from the tightened box, :data:`MAX_NODES` nodes.

Each row's ``lower`` is the best certified bound so far (a later step starts from the
earlier's box and cuts), ``gain`` what the step added, ``gap`` = (upper − lower) / lower.
Model 4 (bilinear) and the CSTR have no relaxation here: one row, ``multistart``, the
limit from its starts, ``certified`` false and ``lower`` empty.

:func:`floor_problems` is the check that the limit is a floor: on each model's
noise-free rows of ``results/yardsticks.csv`` the limit's IAE is at most every other
row's on the same window (the other limit's too), and each certified lower bound at most
the limit; the regression runs it on the committed files (``experiments.checks``).

    python -m experiments.studies.limit_bounds  # results/limit_bounds.csv (after yardsticks)
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from nlgpc.bounds import GRID, Lifted, Problem, branch_and_bound, obbt, relax
from nlgpc.optimal import dynamics_of

from ..app.io import RESULTS, write_csv
from ..app.post import t_post
from ..app.progress import progress
from .blas import one_blas_thread
from .yardsticks_limit import LIMIT, LIMIT_WHOLE, ZERO_IAE, limit_setup

CERTIFIED = ("model1", "model2", "model3")  # the models the relaxation lifts
UNCERTIFIED = ("model4", "cstr")
WINDOWS = {"post": LIMIT, "whole": LIMIT_WHOLE}  # window → the limit's row
MEASURE = {"post": "median_iae_post", "whole": "median_iae_whole"}  # the IAE it minimises
STEPS = ("lp", "cuts", "obbt", "bnb")
QUICK = ("lp", "cuts")  # the steps the regression re-runs by default (seconds, not minutes)
GAPPED = 1e-6  # an input the relaxation exploits: v − u² above this (plant units²)
NEIGHBOURS = 2  # obbt: inputs either side of an exploited one tightened as well
MAX_NODES = 40  # bnb: nodes per problem
NODE_ROUNDS = 6  # bnb: rounds of cuts per node (the root's cuts are pooled)
FLOOR_RTOL = 1e-9  # the floor check: a controller may tie the limit to this (relative)


def gap_of(upper: float, lower: float) -> float:
    """``(upper − lower) / lower``; 0 when both are zero to the solver's precision
    (:data:`ZERO_IAE`, model 1 is deadbeat), inf when only the lower is."""
    if not (math.isfinite(upper) and math.isfinite(lower)):
        return math.nan
    if lower < ZERO_IAE:
        return 0.0 if upper < ZERO_IAE else math.inf
    return (upper - lower) / lower


def limits_of(yard: pd.DataFrame) -> dict[tuple[str, str], float]:
    """``(model, window)`` → the limit's IAE on that window (noise-free rows)."""
    free = yard[~yard["noise"].astype(bool)].set_index(["model", "controller"])
    out = {}
    for model in free.index.get_level_values(0).unique():
        for window, name in WINDOWS.items():
            if (model, name) in free.index:
                out[model, window] = float(free.loc[(model, name), MEASURE[window]])
    return out


def starts_of(solver: pd.DataFrame | None, model: str, window: str) -> int:
    """How many starts the limit of ``(model, window)`` was solved from."""
    if solver is None:
        return 0
    s = solver[(solver["model"] == model) & (solver["controller"] == WINDOWS[window])]
    return int(s["start"].nunique())


def bound_rows(
    model: str, window: str, upper: float, starts: int, steps: Sequence[str] = STEPS
) -> list[dict[str, object]]:
    """The rows of one certified problem: one per step of ``steps`` (in :data:`STEPS`'
    order; a step needs the ones before it, which run whether listed or not)."""
    plant, w, bounds = limit_setup(model)
    dyn = dynamics_of(plant)
    first = {"post": t_post(w), "whole": dyn.delay}[window]
    lifted = Lifted.of(dyn, w.size)  # type: ignore[arg-type]
    prob = Problem(lifted, dyn, w, first)  # type: ignore[arg-type]
    lo, hi = np.full(lifted.m, bounds[0]), np.full(lifted.m, bounds[1])
    tangents = [list(np.linspace(lo[k], hi[k], GRID)) for k in range(lifted.m)]
    last = max(STEPS.index(s) for s in steps)
    rows: list[dict[str, object]] = []
    best = -math.inf

    def add(method: str, lower: float, nodes: int, width: float) -> None:
        nonlocal best
        gain = max(lower, best) - best if math.isfinite(best) else math.nan
        best = max(best, lower)
        rows.append(
            {
                "model": model,
                "window": window,
                "method": method,
                "upper": upper,
                "lower": best,
                "gap": gap_of(upper, best),
                "certified": True,
                "starts": starts,
                "gain": gain,
                "nodes": nodes,
                "box_width": width,
            }
        )

    rel = relax(prob, lo, hi, tangents, rounds=1)
    add("lp", rel.bound, 1, float(np.max(hi - lo)))
    if last >= 1:
        rel = relax(prob, lo, hi, tangents)
        add("cuts", rel.bound, rel.rounds, float(np.max(hi - lo)))
    if last >= 2 and prob.p == 1:  # model 1: the LP is exact, nothing to tighten
        rel = relax(prob, lo, hi, tangents)
        add("obbt", rel.bound, 0, float(np.max(hi - lo)))
    elif last >= 2:
        gapped = np.flatnonzero(rel.v - rel.u**2 > GAPPED)
        near = sorted(
            {int(k + j) for k in gapped for j in range(-NEIGHBOURS, NEIGHBOURS + 1)}
            & set(range(lifted.m))
        )
        lo, hi = obbt(prob, lo, hi, tangents, upper, near)
        rel = relax(prob, lo, hi, tangents)
        width = float(np.max(hi[near] - lo[near])) if near else math.nan
        add("obbt", rel.bound, 2 * len(near), width)
    if last >= 3:
        bb = branch_and_bound(
            prob, lo, hi, tangents, upper, max_nodes=MAX_NODES, rounds=NODE_ROUNDS
        )
        add("bnb", bb.bounds[-1], bb.nodes, math.nan)
    return [r for r in rows if r["method"] in steps]


def limit_bounds(
    yard: pd.DataFrame, solver: pd.DataFrame | None, steps: Sequence[str] = STEPS
) -> pd.DataFrame:
    """Every row of ``results/limit_bounds.csv`` (module docstring) from the yardsticks'
    table ``yard`` (the limits) and solver trail ``solver`` (their starts)."""
    limits = limits_of(yard)
    rows: list[dict[str, object]] = []
    with one_blas_thread():
        for model in progress((*CERTIFIED, *UNCERTIFIED), desc="limit bounds: models"):
            for window in WINDOWS:
                if (model, window) not in limits:
                    continue
                upper, n = limits[model, window], starts_of(solver, model, window)
                if model in CERTIFIED:
                    rows += bound_rows(model, window, upper, n, steps)
                else:
                    rows.append(
                        {
                            "model": model,
                            "window": window,
                            "method": "multistart",
                            "upper": upper,
                            "lower": math.nan,
                            "gap": math.nan,
                            "certified": False,
                            "starts": n,
                            "gain": math.nan,
                            "nodes": 0,
                            "box_width": math.nan,
                        }
                    )
    return pd.DataFrame(rows)


def floor_problems(yard: pd.DataFrame, bounds: pd.DataFrame | None = None) -> list[str]:
    """One line per breach of "the limit is a floor" (module docstring): a noise-free
    row of ``yard`` whose IAE on a window is below that window's limit (beyond
    :data:`FLOOR_RTOL` relative and :data:`ZERO_IAE`), and a row of ``bounds`` whose
    certified lower bound exceeds its upper or whose upper is not the limit's."""
    out = []
    free = yard[~yard["noise"].astype(bool)]
    limits = limits_of(yard)
    for (model, window), lim in limits.items():
        rows = free[free["model"] == model]
        v = rows[MEASURE[window]].astype(float)
        slack = FLOOR_RTOL * abs(lim) + ZERO_IAE
        for name, iae in zip(rows["controller"], v, strict=True):
            if iae < lim - slack:
                out.append(
                    f"{model} {window}: {name}'s IAE {iae:.10g} is below the limit "
                    f"{WINDOWS[window]}'s {lim:.10g}"
                )
    if bounds is not None:
        for _, r in bounds.iterrows():
            key = (r["model"], r["window"])
            if key in limits and not math.isclose(float(r["upper"]), limits[key], rel_tol=1e-9):
                out.append(f"{key[0]} {key[1]} {r['method']}: upper {r['upper']} is not the limit")
            lo = float(r["lower"])
            if bool(r["certified"]) and not lo <= float(r["upper"]):
                out.append(
                    f"{key[0]} {key[1]} {r['method']}: certified lower {lo:.10g} above the "
                    f"upper {float(r['upper']):.10g}"
                )
    return out


def main(
    results: Path = RESULTS, steps: Sequence[str] = STEPS, source: Path | None = None
) -> pd.DataFrame:
    """Write ``results/limit_bounds.csv`` from ``source``'s (default ``results``')
    ``yardsticks.csv`` and ``yardsticks_limit.csv`` (``make studies`` runs yardsticks
    first)."""
    t0 = time.perf_counter()
    results = Path(results)
    source = results if source is None else Path(source)
    yard = pd.read_csv(source / "yardsticks.csv")
    trail = source / "yardsticks_limit.csv"
    solver = pd.read_csv(trail) if trail.exists() else None
    df = limit_bounds(yard, solver, steps)
    write_csv(df, results / "limit_bounds.csv")
    problems = floor_problems(yard, df)
    with pd.option_context("display.width", 250, "display.max_columns", 20):
        print(df.to_string(index=False))
    for line in problems:
        print(f"limit_bounds: {line}")
    print(f"limit_bounds: {len(df)} rows in {time.perf_counter() - t0:.1f} s wall")
    return df


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
