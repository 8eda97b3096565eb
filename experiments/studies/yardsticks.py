"""Yardsticks: how close adaptive NLGPC (and GPC) come to the best achievable.

Two floors per difference-equation model (models 1–4), both with the plant's true
parameters and Table 1's horizons (N1 = 2, N2 = 3, Nu = 1):

- ``nlgpc_fixed``: NLGPC with ``estimator=fixed`` (no estimation error);
- ``nmpc_local``: the nonlinear MPC of :mod:`nlgpc.controllers.nmpc` (``controller=nmpc``),
  which optimises u itself inside the bounds by IPOPT, one warm-started solve per step,
  Δu weight λ = 1e-4 as GPC's. Beside it (noise-free) ``nmpc_multistart``, the same
  with :data:`MULTISTART` starts per step (``controller.starts``: the warm start, u(t−1)
  held, two seeded random inputs; the best J applied). Every NMPC row carries IPOPT's
  record (:data:`SOLVE_COLUMNS`: solves, solves at the iteration cap, per-step CPU ms).

And the true limit, ``optimal`` (models 1–4 and the CSTR): the full-horizon optimal
control of the known, noise-free plant with the whole setpoint schedule known, the
input sequence of the whole run that minimises the post-start-up IAE inside the input
bounds (:func:`nlgpc.optimal.solve`, method §10.2). It is solved from four starts (three
on the CSTR): the inputs of the noise-free adaptive NLGPC run (``nlgpc``), the
steady-state inverse of the schedule (``static``, :func:`nlgpc.optimal.static_start`),
the plant's rest input held (``rest``) and, on models 1–4, the noise-free NMPC's at the
sweep's longest horizon (``nmpc``: the first three shared a basin that NMPC at shorter
horizons beat), and since issue 25 also ``best_controller`` (the noise-free run with
the lowest IAE on the window: the limit is then below every controller by
construction), ``relaxation`` on models 1–3 (the convex relaxation's inputs,
:mod:`nlgpc.bounds`) and screened random starts up to 30
(:func:`~experiments.studies.yardsticks_limit.solve_limit`). The limit's
trajectory is replayed through the plant itself (``plant.step``), which gives the
numbers of its row. Its stages are written to ``results/yardsticks_limit.csv``
(:mod:`experiments.studies.yardsticks_limit`).

How much the horizon is worth: NMPC on the true model without noise over the horizon
sweep :data:`HORIZONS`, ``nmpc_local_N<N2>`` with N1 = 1 and Nu = N2 (Nu = N2 needs
N1 = d + 1 = 1: with N1 = 2 the config refuses Nu > N2 − 1), the other settings as
``nmpc_local``; ``nmpc_multistart_N<N2>`` the same for N2 in :data:`MULTISTART_HORIZONS`.

With noise, the noise floor (:mod:`nlgpc.floor`, the minimum-variance bound on the
expected IAE, ``noise_floor_post`` and ``_whole``) and each noisy row's ratio to it
(``ratio_to_noise_floor``, per seed, median and 10–90 %); the achievable reference
beside it is noisy ``nmpc_local`` on the same seeds (``ratio_to_nmpc_local``).

Adaptive NLGPC (Table 1, ``experiment=fig1/3/5/7/8``) and adaptive GPC are run on the
same seeds: GPC at Table 1's λ = 1e-4 (``fig2/4/6``, ``model4_gpc`` and
``plant=cstr controller=gpc``; it leaves the envelope on models 2–4, so its ratios there
are inf) and, as ``gpc_adaptive_lam1``, the same at the heavily penalised λ = 1, the best
λ of the claims' λ sweep on models 2–4 (the ``model<k>_gpc_lam1`` presets and
:data:`experiments.claims.scenarios.GPC_SETTINGS` make the same choice; models 1 and the
CSTR get the row too so that every model has the same rows). Models 1–4 are run with
the paper's equation noise (σ² = 1e-3, :data:`N_SEEDS` seeds) and without
(``plant.noise_var=0``: every seed gives the same run, so one seed); the CSTR without
noise only (the paper's CSTR has none, A18). The measure is the post-start-up IAE
(:mod:`experiments.app.post`), also split into the samples whose setpoint is the schedule's
highest level (``_high``: 1, 473 K) and its lowest (``_low``: 0, 463 K). Per seed the
*paired ratio* is ``IAE(controller) / IAE(floor)`` on that seed (inf when the controller
went unstable, NaN, left out, when the floor did; the limit is noise-free, so a noisy
seed is paired with the one limit); ``ratio_to_<floor>`` is its median over seeds and
``ratio_to_<floor>_q10`` / ``_q90`` its 10 % and 90 % quantiles
(:func:`experiments.claims.rows.quantile`, which keeps inf: a q90 is inf when more than
10 % of the seeds went unstable, a median when more than half did). A limit below
:data:`ZERO_IAE` is zero to the solver's precision (model 1 is deadbeat): every ratio to
it is inf, the limit's own 1.

    python -m experiments.studies.yardsticks  # results/yardsticks{,_limit}.csv, figures/yardsticks*

The study by job: this module (which configurations, their rows, the command),
:mod:`~experiments.studies.yardsticks_runs` (one configuration's per-seed numbers and
the paired ratios), :mod:`~experiments.studies.yardsticks_limit` (the limit: solved,
replayed, its solver trail), :mod:`~experiments.studies.yardsticks_figures` (both
figures, from the table) and :mod:`~experiments.studies.blas` (one BLAS thread).

BLAS runs on one thread throughout (:func:`~experiments.studies.blas.one_blas_thread`):
L-BFGS-B (and the former SLSQP NMPC) call OpenBLAS, whose thread pool made them up to 10x
slower on the loaded 2-core machine, and whose result can depend on the thread count.

The configurations run first, then the ten limits (which start from the noise-free
runs), each stage in a pool of :data:`WORKERS` processes, one BLAS thread in each; the
numbers do not depend on the pool. Time: the regression's re-run (each limit from its
best start only) 176 s of CPU in one process at a load average of 5–10
(``python -m experiments.checks.bench_yardsticks``: NMPC 110 s, of it about 60 s the
multistart rows, the limits 61 s); the whole study 14.7 min wall at a load average of
9–12 (310 s of CPU). The NMPC runs (IPOPT at every sample, 2–3 ms per solve) and the
limits take most of it: the CSTR's sub-stepped RK4 (about 10 ms per objective
evaluation) and model 4's sample-by-sample bilinear recursion.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..app.entry import command, worker_pool
from ..app.io import FIGURES, RESULTS, write_csv
from ..app.post import finite_median
from ..app.progress import progress
from ..paper.style import save
from .blas import one_blas_thread
from .yardsticks_figures import draw, draw_limit
from .yardsticks_limit import (
    LIMIT,
    LIMIT_WHOLE,
    LIMITS,
    LimitRun,
    limit_ratio,
    limit_rows,
    solve_limit,
)
from .yardsticks_runs import (
    DE_MODELS,
    HORIZONS,
    MULTISTART_HORIZONS,
    PRESETS,
    Measured,
    iae_runs,
    paired_ratio,
    spread,
    sweep_name,
)

N_SEEDS = 20  # noisy runs: seeds 0 … 19
WORKERS = 2  # processes of the configurations and the limits (the numbers do not depend)
NOISE_VAR = 1e-3  # A1: the paper's equation-noise variance (the plants' default)
GPC_LAM1 = 1.0  # the heavily penalised GPC of the claims' λ sweep (module docstring)
MULTISTART = 4  # starts per step of nmpc_multistart: shifted, held, two seeded random
SOLVE_COLUMNS = ("solves", "solves_capped", "solve_ms_median", "solve_ms_max")


def model_configs(model: str, noise: bool) -> dict[str, list[str]]:
    """The overrides of every configuration of one model and noise setting (module
    docstring), by controller name."""
    nl, gp = PRESETS[model]
    nv = NOISE_VAR if noise else 0.0
    noise_ov = [f"plant.noise_var={nv!r}"] if model in DE_MODELS else []
    configs = {
        "nlgpc_adaptive": [*nl, *noise_ov],
        "gpc_adaptive": [*gp, *noise_ov],
        "gpc_adaptive_lam1": [*gp, f"controller.lam={GPC_LAM1!r}", *noise_ov],
    }
    if model in DE_MODELS:
        configs["nlgpc_fixed"] = [*nl, "estimator=fixed", *noise_ov]
        nmpc = [f"plant={model}", "controller=nmpc", "estimator=fixed", *noise_ov]
        multi = [*nmpc, f"controller.starts={MULTISTART}"]
        configs["nmpc_local"] = nmpc
        if not noise:
            configs["nmpc_multistart"] = multi
            for N2 in HORIZONS:
                h = ["controller.N1=1", f"controller.N2={N2}", f"controller.Nu={N2}"]
                configs[sweep_name(N2)] = [*nmpc, *h]
                if N2 in MULTISTART_HORIZONS:
                    configs[sweep_name(N2, "multistart")] = [*multi, *h]
    return configs


def model_runs(model: str, noise: bool, seeds: Sequence[int]) -> dict[str, Measured]:
    """Every configuration of :func:`model_configs` run over ``seeds``, in this process."""
    return {name: iae_runs(ov, seeds) for name, ov in model_configs(model, noise).items()}


def _measure(job: tuple[Sequence[str], Sequence[int]]) -> Measured:
    """Worker: one configuration over its seeds, BLAS on one thread."""
    with one_blas_thread():
        return iae_runs(*job)


def _limit(
    job: tuple[str, np.ndarray, str, Sequence[str] | None, np.ndarray | None, np.ndarray | None],
) -> LimitRun:
    """Worker: one limit (:func:`~experiments.studies.yardsticks_limit.solve_limit`)."""
    model, u, window, starts, nmpc_u, best_u = job
    with one_blas_thread():
        return solve_limit(model, u, window, starts, nmpc_u=nmpc_u, best_u=best_u)


def best_controller_u(runs: dict[str, Measured], window: str) -> np.ndarray | None:
    """The inputs of the noise-free run with the lowest IAE on ``window`` (``post`` or
    ``whole``; the first by name among ties): the limit's start ``best_controller``, so
    that the limit is at most every controller's IAE by construction."""
    col = {"post": "iae_post", "whole": "iae_whole"}[window]
    scored = [
        (float(r.post[col].iloc[0]), name)
        for name, r in runs.items()
        if r.u is not None and np.isfinite(float(r.post[col].iloc[0]))
    ]
    return runs[min(scored)[1]].u if scored else None


def _map(fn: Callable[[Any], Any], jobs: list[Any], pool: Any, desc: str = "") -> list[Any]:
    """``fn`` over ``jobs`` in the pool (None: in this process), in the jobs' order, with
    its progress on stderr (``desc``)."""
    done = map(fn, jobs) if pool is None else pool.map(fn, jobs)
    return list(progress(done, total=len(jobs), desc=desc))


def model_rows(
    model: str, noise: bool, runs: dict[str, Measured], limits: dict[str, LimitRun]
) -> list[dict[str, object]]:
    """The rows of one model and noise setting: one per configuration of ``runs`` (the
    rows of ``limits`` after them when ``noise`` is off), each with its ratios to both
    floors and to the limit :data:`LIMIT` (NaN without it), and its whole-run IAE over
    the whole-run limit's (:data:`LIMIT_WHOLE`: like for like)."""
    nv = NOISE_VAR if noise and model in DE_MODELS else 0.0
    table = dict(runs)
    if not noise:
        table.update({name: lr.runs for name, lr in limits.items()})
    ref = limits[LIMIT].runs.post.iloc[0] if LIMIT in limits else None
    whole = limits[LIMIT_WHOLE].runs.post.iloc[0] if LIMIT_WHOLE in limits else None
    rows = []
    for name, r in table.items():
        m = r.post
        iae = m["iae_post"].to_numpy(dtype=float)
        n1, n2, nu = r.horizon
        row: dict[str, object] = {
            "model": model,
            "noise": noise,
            "noise_var": nv,
            "controller": name,
            "lam": r.lam,  # controller.lam as run (λ on x for NLGPC, on Δu else; 0: a limit)
            "N1": n1,
            "N2": n2,
            "Nu": nu,
            "seeds": len(m),
            "unstable_frac": float(m["unstable"].mean()),
            "median_iae_post": finite_median(iae),
            "median_iae_post_high": finite_median(m["iae_high"]),
            "median_iae_post_low": finite_median(m["iae_low"]),
            "median_iae_whole": finite_median(m["iae_whole"]),
            "median_offset_post": finite_median(m["offset_post"]),
        }
        for col in SOLVE_COLUMNS:  # NMPC's IPOPT record (NaN for another controller)
            row[col] = r.solves.get(col, math.nan)
        floor_post, floor_whole = r.floor
        row["noise_floor_post"], row["noise_floor_whole"] = floor_post, floor_whole
        med, q10, q90 = spread(limit_ratio(iae, floor_post))
        row["ratio_to_noise_floor"] = med
        row["ratio_to_noise_floor_q10"], row["ratio_to_noise_floor_q90"] = q10, q90
        iae_whole = m["iae_whole"].to_numpy(dtype=float)
        row["ratio_to_noise_floor_whole"] = spread(limit_ratio(iae_whole, floor_whole))[0]
        for floor in ("nlgpc_fixed", "nmpc_local"):
            if floor in runs:
                med, q10, q90 = spread(
                    paired_ratio(iae, runs[floor].post["iae_post"].to_numpy(dtype=float))
                )
            else:
                med = q10 = q90 = math.nan
            row[f"ratio_to_{floor}"] = med
            row[f"ratio_to_{floor}_q10"] = q10
            row[f"ratio_to_{floor}_q90"] = q90
        for suffix, col in (("", "iae_post"), ("_high", "iae_high"), ("_low", "iae_low")):
            lim = math.nan if ref is None else float(ref[col])
            med, q10, q90 = spread(limit_ratio(m[col].to_numpy(dtype=float), lim))
            row[f"ratio_to_optimal{suffix}"] = med
            if suffix == "":
                row["ratio_to_optimal_q10"], row["ratio_to_optimal_q90"] = q10, q90
        # like for like: the whole-run IAE over the whole-run limit's (the headline)
        lim = math.nan if whole is None else float(whole["iae_whole"])
        med, q10, q90 = spread(limit_ratio(iae_whole, lim))
        row["ratio_whole_to_optimal_whole"] = med
        row["ratio_whole_to_optimal_whole_q10"] = q10
        row["ratio_whole_to_optimal_whole_q90"] = q90
        rows.append(row)
    return rows


def yardsticks(
    seeds: Sequence[int] = range(N_SEEDS),
    models: Sequence[str] = tuple(PRESETS),
    starts: dict[tuple[str, str], Sequence[str]] | None = None,
    workers: int = WORKERS,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every model of ``models``: the difference equations with noise (``seeds``) and
    without (the first seed), the CSTR without; both limits of each. Returns the
    yardsticks table and the limits' solver table.

    ``starts``: per ``(model, limit)`` the starts to run (default every start; the
    regression runs only the start that gave each committed limit, which gives the
    same limit). ``workers`` processes run the configurations, then the limits (which
    start from the noise-free runs); every unit runs with one BLAS thread, so the
    numbers do not depend on ``workers``.
    """
    seeds = list(seeds)
    settings = [(m, False) for m in models] + [(m, True) for m in models if m in DE_MODELS]
    names = [(m, noise, name) for m, noise in settings for name in model_configs(m, noise)]
    jobs = [
        (model_configs(m, noise)[name], seeds if noise else seeds[:1]) for m, noise, name in names
    ]
    longest = sweep_name(max(HORIZONS)) if HORIZONS else ""
    with contextlib.ExitStack() as stack:
        pool = stack.enter_context(worker_pool(workers)) if workers > 1 else None
        if pool is None:
            stack.enter_context(one_blas_thread())
        # the longest jobs (noisy, then NMPC) first, so that the workers finish together
        order = sorted(
            range(len(jobs)), key=lambda i: (-len(jobs[i][1]), "nmpc" not in names[i][2])
        )
        done = dict(
            zip(
                order,
                _map(_measure, [jobs[i] for i in order], pool, "yardsticks: runs"),
                strict=True,
            )
        )
        runs: dict[tuple[str, bool], dict[str, Measured]] = {}
        for i, (m, noise, name) in enumerate(names):
            runs.setdefault((m, noise), {})[name] = done[i]
        wanted = [(m, name, window) for m in models for name, window in LIMITS.items()]
        solved = _map(
            _limit,
            [
                (
                    m,
                    runs[m, False]["nlgpc_adaptive"].u,
                    window,
                    (starts or {}).get((m, name)),
                    runs[m, False][longest].u if longest in runs[m, False] else None,
                    best_controller_u(runs[m, False], window),
                )
                for m, name, window in wanted
            ],
            pool,
            "yardsticks: limits",
        )
    limits: dict[str, dict[str, LimitRun]] = {}
    for (m, name, _), lr in zip(wanted, solved, strict=True):
        limits.setdefault(m, {})[name] = lr
    rows, solver = [], []
    for model in models:
        if model in DE_MODELS:
            rows += model_rows(model, True, runs[model, True], limits[model])
        rows += model_rows(model, False, runs[model, False], limits[model])
        for name, lr in limits[model].items():
            solver += limit_rows(model, name, lr)
    return pd.DataFrame(rows), pd.DataFrame(solver)


def best_starts(results: Path = RESULTS) -> dict[tuple[str, str], list[str]]:
    """Per ``(model, limit)`` of the committed ``yardsticks_limit.csv``, the start that
    gave the limit (for a regression that re-runs only it)."""
    df = pd.read_csv(Path(results) / "yardsticks_limit.csv")
    best = df[df["best"].astype(bool) & (df["stage"] == 0)]
    return {(r["model"], r["controller"]): [r["start"]] for _, r in best.iterrows()}


def main(
    seeds: Sequence[int] = range(N_SEEDS),
    results: Path = RESULTS,
    figures: Path = FIGURES,
    models: Sequence[str] = tuple(PRESETS),
    starts: dict[tuple[str, str], Sequence[str]] | None = None,
) -> pd.DataFrame:
    """Write ``results/yardsticks.csv``, ``results/yardsticks_limit.csv`` and
    ``figures/yardsticks{,_limit}.{png,pdf}``; return the yardsticks table.

    ``starts`` as :func:`yardsticks` (the regression's: only each limit's best start).
    """
    t0 = time.perf_counter()
    df, solver = yardsticks(seeds, models, starts)
    write_csv(df, Path(results) / "yardsticks.csv")
    write_csv(solver, Path(results) / "yardsticks_limit.csv")
    if df["model"].isin(DE_MODELS).any():
        save(draw(df), "yardsticks", Path(figures))
    save(draw_limit(df), "yardsticks_limit", Path(figures))
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(df.to_string(index=False))
    print(f"yardsticks: {len(df)} rows and the figures in {time.perf_counter() - t0:.1f} s wall")
    return df


if __name__ == "__main__":
    command(main)
