"""Yardsticks: how close adaptive NLGPC (and GPC) come to the best achievable.

Two floors per difference-equation model (models 1–4), both with the plant's true
parameters and Table 1's horizons (N1 = 2, N2 = 3, Nu = 1):

- ``nlgpc_fixed``: NLGPC with ``estimator=fixed`` (no estimation error);
- ``nmpc``: the nonlinear MPC of :mod:`nlgpc.controllers.nmpc` (``controller=nmpc``),
  which optimises u itself inside the bounds, Δu weight λ = 1e-4 as GPC's.

And the true limit, ``optimal`` (models 1–4 and the CSTR): the full-horizon optimal
control of the known, noise-free plant with the whole setpoint schedule known, the
input sequence of the whole run that minimises the post-start-up IAE inside the input
bounds (:func:`nlgpc.optimal.solve`, method §10.2). It is solved from four starts (three
on the CSTR): the inputs of the noise-free adaptive NLGPC run (``nlgpc``), the
steady-state inverse of the schedule (``static``, :func:`nlgpc.optimal.static_start`),
the plant's rest input held (``rest``) and, on models 1–4, the noise-free NMPC's at the
sweep's longest horizon (``nmpc``: the first three shared a basin that NMPC at shorter
horizons beat). "The limit is below every controller" is then a test of the solver for
every controller but that one NMPC. The limit's
trajectory is replayed through the plant itself (``plant.step``), which gives the
numbers of its row. Its stages are written to ``results/yardsticks_limit.csv``.

How much the horizon is worth: NMPC on the true model without noise over the horizon
sweep :data:`HORIZONS`, ``nmpc_N<N2>`` with N1 = 1 and Nu = N2 (Nu = N2 needs N1 = d + 1
= 1: with N1 = 2 the config refuses Nu > N2 − 1), the other settings as ``nmpc``.

Adaptive NLGPC (Table 1, ``experiment=fig1/3/5/7/8``) and adaptive GPC are run on the
same seeds: GPC at Table 1's λ = 1e-4 (``fig2/4/6``, ``model4_gpc`` and
``plant=cstr controller=gpc``; it leaves the envelope on models 2–4, so its ratios there
are inf) and, as ``gpc_adaptive_lam1``, the same at the heavily penalised λ = 1, the best
λ of the claims' λ sweep on models 2–4 (the ``model<k>_gpc_lam1`` presets and
:data:`experiments.studies.disturbances.GPC_OVERRIDES` make the same choice; models 1 and the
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

BLAS runs on one thread throughout (:func:`one_blas_thread`): SLSQP and L-BFGS-B call
OpenBLAS, whose thread pool made them up to 10x slower on the loaded 2-core machine, and
whose result can depend on the thread count.

Time: 505 s wall (208 s CPU) on 2 cores at a load average of 6–7 from other work;
before the limit and the horizon sweep it was 26–31 s at load ~3 (164 s at load 7–8).
The limits take most of it: the CSTR's sub-stepped RK4 (about 10 ms per objective
evaluation) and model 4's sample-by-sample bilinear recursion.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from nlgpc.batch import BatchResult
from nlgpc.optimal import Limit, dynamics_of, solve, static_start

from ..app.batch import run_experiment_batch
from ..app.build import build
from ..app.compose import compose_config
from ..app.io import FIGURES, RESULTS, write_csv
from ..app.post import finite_median, post_metrics, t_post
from ..claims.rows import quantile

N_SEEDS = 20  # noisy runs: seeds 0 … 19
NOISE_VAR = 1e-3  # A1: the paper's equation-noise variance (the plants' default)
GPC_LAM1 = 1.0  # the heavily penalised GPC of the claims' λ sweep (module docstring)

PRESETS = {  # model → (adaptive NLGPC, adaptive GPC) overrides, Table 1's tuning
    "model1": (["experiment=fig1"], ["experiment=fig2"]),
    "model2": (["experiment=fig3"], ["experiment=fig4"]),
    "model3": (["experiment=fig5"], ["experiment=fig6"]),
    "model4": (["experiment=fig7"], ["experiment=model4_gpc"]),
    "cstr": (["experiment=fig8"], ["plant=cstr", "controller=gpc"]),
}
DE_MODELS = ("model1", "model2", "model3", "model4")  # difference equations: floors, noise
FLOORS = ("nmpc", "nlgpc_fixed")
LIMIT = "optimal"  # the limit: the post-start-up IAE minimised
LIMIT_WHOLE = "optimal_whole"  # the whole run's IAE minimised
HORIZONS = (3, 5, 10, 20, 50)  # the NMPC horizon sweep, N2 = Nu, N1 = 1
ADAPTIVE = {  # the controllers measured against the floors, and their figure labels
    "nlgpc_adaptive": "NLGPC",
    "gpc_adaptive": "GPC λ=1e-4",
    "gpc_adaptive_lam1": "GPC λ=1",
}
UNSTABLE = "unstable"  # the figure's label of an entry whose median ratio is inf
ZERO_IAE = 1e-6  # a limit below this is zero (deadbeat): ratios to it are inf
WITHIN = 1.1  # "within 10 % of the limit"


def sweep_name(N2: int) -> str:
    """The controller name of the horizon sweep's NMPC at ``N2`` (``nmpc_N<N2>``)."""
    return f"nmpc_N{N2}"


def _openblas_controls() -> list[tuple[ctypes._CFuncPtr, ctypes._CFuncPtr]]:
    """``(get, set)`` thread-count functions of every OpenBLAS loaded in this process.

    numpy and scipy each bundle one; they are found in ``/proc/self/maps`` (Linux). None
    found (another platform, another BLAS): an empty list.
    """
    try:
        maps = Path("/proc/self/maps").read_text(encoding="utf-8")
    except OSError:
        return []
    paths = sorted(
        {
            p
            for line in maps.splitlines()
            if "openblas" in line.lower() and (p := line.split()[-1]).startswith("/")
        }
    )
    out = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for name in (
            "scipy_openblas_{}_num_threads64_",
            "scipy_openblas_{}_num_threads",
            "openblas_{}_num_threads64_",
            "openblas_{}_num_threads",
        ):
            get = getattr(lib, name.format("get"), None)
            put = getattr(lib, name.format("set"), None)
            if get is not None and put is not None:
                get.restype = ctypes.c_int
                put.argtypes = [ctypes.c_int]
                out.append((get, put))
                break
    return out


@contextlib.contextmanager
def one_blas_thread() -> Iterator[int]:
    """Run the block with every loaded OpenBLAS on one thread; restore the counts after.

    Yields the number of BLAS libraries set (0: none found, nothing changed).
    """
    controls = _openblas_controls()
    before = [int(get()) for get, _ in controls]
    for _, put in controls:
        put(1)
    try:
        yield len(controls)
    finally:
        for (_, put), n in zip(controls, before, strict=True):
            put(n)


@dataclass
class Runs:
    """The per-seed post-start-up numbers of one configuration, and how it was run."""

    post: pd.DataFrame  # per seed: iae_post, offset_post, unstable, iae_high, _low, _whole
    lam: float  # controller.lam as run
    horizon: tuple[float, float, float]  # (N1, N2, Nu) as run (NaN for the limit)
    u: np.ndarray = field(repr=False)  # the first seed's inputs (plant units)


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


def _iae(overrides: Sequence[str], seeds: Sequence[int]) -> Runs:
    """Post-start-up metrics per seed of one configuration (one batch)."""
    cfg = compose_config(list(overrides))
    res = run_experiment_batch(build(cfg), seeds)
    df = post_metrics(res)
    df["iae_high"], df["iae_low"], df["iae_whole"] = level_iae(res, t_post(res.w))
    cc = cfg.controller
    return Runs(
        df,
        float(cc.lam),
        (float(cc.N1), float(cc.N2), float(cc.Nu)),
        np.asarray(res.u[:, 0], dtype=float).copy(),
    )


def paired_ratio(iae: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """Per seed ``iae / floor``: inf where the controller was unstable (``iae`` inf),
    NaN where the floor was (no yardstick on that seed)."""
    iae, floor = np.asarray(iae, dtype=float), np.asarray(floor, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = iae / floor
    return np.where(np.isfinite(floor), r, np.nan)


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


def _spread(ratio: np.ndarray) -> tuple[float, float, float]:
    """Median, q10 and q90 of per-seed ratios (inf kept, NaN left out)."""
    return finite_median(ratio), quantile(list(ratio), 0.1), quantile(list(ratio), 0.9)


LIMITS = {  # the limit's row name → the first sample of the IAE it minimises
    LIMIT: "post",  # the issue's: the post-start-up IAE, the start-up inputs free
    LIMIT_WHOLE: "whole",  # the whole run's IAE, from the first sample an input moves
}


@dataclass
class LimitRun:
    """One limit of one model: the solver's result and its replay through the plant."""

    limit: Limit
    runs: Runs  # the replay, as one "seed"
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
    return LimitRun(lim, Runs(df, 0.0, (nan, nan, nan), lim.u), err)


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


def model_runs(model: str, noise: bool, seeds: Sequence[int]) -> dict[str, Runs]:
    """Every configuration of one model and noise setting (module docstring)."""
    nl, gp = PRESETS[model]
    nv = NOISE_VAR if noise else 0.0
    noise_ov = [f"plant.noise_var={nv!r}"] if model in DE_MODELS else []
    runs = {
        "nlgpc_adaptive": _iae([*nl, *noise_ov], seeds),
        "gpc_adaptive": _iae([*gp, *noise_ov], seeds),
        "gpc_adaptive_lam1": _iae([*gp, f"controller.lam={GPC_LAM1!r}", *noise_ov], seeds),
    }
    if model in DE_MODELS:
        runs["nlgpc_fixed"] = _iae([*nl, "estimator=fixed", *noise_ov], seeds)
        nmpc = [f"plant={model}", "controller=nmpc", "estimator=fixed", *noise_ov]
        runs["nmpc"] = _iae(nmpc, seeds)
        if not noise:
            for N2 in HORIZONS:
                sweep = [*nmpc, "controller.N1=1", f"controller.N2={N2}", f"controller.Nu={N2}"]
                runs[sweep_name(N2)] = _iae(sweep, seeds)
    return runs


def model_rows(
    model: str, noise: bool, runs: dict[str, Runs], limits: dict[str, LimitRun]
) -> list[dict[str, object]]:
    """The rows of one model and noise setting: one per configuration of ``runs`` (the
    rows of ``limits`` after them when ``noise`` is off), each with its ratios to both
    floors and to the limit :data:`LIMIT` (NaN without it)."""
    nv = NOISE_VAR if noise and model in DE_MODELS else 0.0
    table = dict(runs)
    if not noise:
        table.update({name: lr.runs for name, lr in limits.items()})
    ref = limits[LIMIT].runs.post.iloc[0] if LIMIT in limits else None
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
        for floor in ("nlgpc_fixed", "nmpc"):
            if floor in runs:
                med, q10, q90 = _spread(
                    paired_ratio(iae, runs[floor].post["iae_post"].to_numpy(dtype=float))
                )
            else:
                med = q10 = q90 = math.nan
            row[f"ratio_to_{floor}"] = med
            row[f"ratio_to_{floor}_q10"] = q10
            row[f"ratio_to_{floor}_q90"] = q90
        for suffix, col in (("", "iae_post"), ("_high", "iae_high"), ("_low", "iae_low")):
            lim = math.nan if ref is None else float(ref[col])
            med, q10, q90 = _spread(limit_ratio(m[col].to_numpy(dtype=float), lim))
            row[f"ratio_to_optimal{suffix}"] = med
            if suffix == "":
                row["ratio_to_optimal_q10"], row["ratio_to_optimal_q90"] = q10, q90
        rows.append(row)
    return rows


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


def yardsticks(
    seeds: Sequence[int] = range(N_SEEDS),
    models: Sequence[str] = tuple(PRESETS),
    starts: dict[tuple[str, str], Sequence[str]] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every model of ``models``: the difference equations with noise (``seeds``) and
    without (the first seed), the CSTR without; both limits of each. Returns the
    yardsticks table and the limits' solver table.

    ``starts``: per ``(model, limit)`` the starts to run (default every start; the
    regression runs only the start that gave each committed limit, which gives the
    same limit).
    """
    seeds = list(seeds)
    rows, solver = [], []
    with one_blas_thread():
        for model in models:
            free = model_runs(model, False, seeds[:1])
            u = free["nlgpc_adaptive"].u
            longest = sweep_name(max(HORIZONS)) if HORIZONS else ""
            nmpc_u = free[longest].u if longest in free else None
            limits = {
                name: solve_limit(
                    model, u, window, (starts or {}).get((model, name)), nmpc_u=nmpc_u
                )
                for name, window in LIMITS.items()
            }
            if model in DE_MODELS:
                rows += model_rows(model, True, model_runs(model, True, seeds), limits)
            rows += model_rows(model, False, free, limits)
            for name, lr in limits.items():
                solver += limit_rows(model, name, lr)
    return pd.DataFrame(rows), pd.DataFrame(solver)


def best_starts(results: Path = RESULTS) -> dict[tuple[str, str], list[str]]:
    """Per ``(model, limit)`` of the committed ``yardsticks_limit.csv``, the start that
    gave the limit (for a regression that re-runs only it)."""
    df = pd.read_csv(Path(results) / "yardsticks_limit.csv")
    best = df[df["best"].astype(bool) & (df["stage"] == 0)]
    return {(r["model"], r["controller"]): [r["start"]] for _, r in best.iterrows()}


def plot_data(df: pd.DataFrame) -> pd.DataFrame:
    """What the floors' figure draws: one row per difference-equation model (the CSTR has
    no floor), floor, adaptive controller and noise setting with the median ratio, its
    10–90 % whiskers and a ``label`` that is ``"unstable"`` where the median is inf (more
    than half the seeds unstable)."""
    rows = []
    sel = df["controller"].isin(list(ADAPTIVE)) & df["model"].isin(DE_MODELS)
    for _, r in df[sel].iterrows():
        for floor in FLOORS:
            med = float(r[f"ratio_to_{floor}"])
            rows.append(
                {
                    "model": r["model"],
                    "floor": floor,
                    "controller": r["controller"],
                    "noise": bool(r["noise"]),
                    "seeds": int(r["seeds"]),
                    "unstable_frac": float(r["unstable_frac"]),
                    "median": med,
                    "q10": float(r[f"ratio_to_{floor}_q10"]),
                    "q90": float(r[f"ratio_to_{floor}_q90"]),
                    "label": UNSTABLE if math.isinf(med) else "",
                }
            )
    return pd.DataFrame(rows)


def draw(df: pd.DataFrame):  # type: ignore[no-untyped-def]  # matplotlib Figure
    """Rows = floor (NMPC, NLGPC with the true parameters), columns = model: per adaptive
    controller the median paired ratio with noise (filled, 10–90 % whiskers) and without
    (open); log y, a line at 1. An inf median is drawn at the top edge as a triangle and
    labelled "unstable" with its unstable fraction; an inf q90 whisker runs to the top."""
    import matplotlib.pyplot as plt

    from ..paper.figures import STYLE

    data = plot_data(df)
    models = list(dict.fromkeys(data["model"]))
    finite = data[["median", "q10", "q90"]].to_numpy(dtype=float)
    finite = finite[np.isfinite(finite) & (finite > 0)]
    lo = min(0.5, float(finite.min()) / 1.15) if finite.size else 0.5
    hi = max(2.0, float(finite.max()) * 1.15) if finite.size else 2.0
    top = hi * 1.6  # where an unstable entry is drawn, above every finite one
    ctl = list(ADAPTIVE)
    colors = {
        "nlgpc_adaptive": "#1f4e9c",
        "gpc_adaptive": "#b2182b",
        "gpc_adaptive_lam1": "#e08214",
    }
    titles = {"nmpc": "IAE / IAE(NMPC, true model)", "nlgpc_fixed": "IAE / IAE(NLGPC, true θ)"}
    with plt.style.context(STYLE):
        fig, axes = plt.subplots(
            len(FLOORS), len(models), figsize=(2.6 * len(models) + 0.6, 5.8), sharey=True,
            squeeze=False,
        )  # fmt: skip
        for i, floor in enumerate(FLOORS):
            for j, model in enumerate(models):
                ax = axes[i, j]
                ax.set_yscale("log")
                ax.axhline(1.0, color="0.3", lw=0.8, ls="--", zorder=1)
                for k, name in enumerate(ctl):
                    for noise, dx, fill in ((True, -0.14, True), (False, 0.14, False)):
                        sel = data[
                            (data["model"] == model)
                            & (data["floor"] == floor)
                            & (data["controller"] == name)
                            & (data["noise"] == noise)
                        ]
                        if sel.empty:
                            continue
                        r = sel.iloc[0]
                        x, c = k + dx, colors[name]
                        face = c if fill else "white"
                        if r["label"] == UNSTABLE:
                            ax.plot(x, top, "^", ms=6, color=c, mfc=face, clip_on=False, zorder=3)
                            ax.text(
                                x, top / 1.12, f"{UNSTABLE}\n{r['unstable_frac']:.0%}",
                                ha="center", va="top", fontsize=5.5, color=c, rotation=90,
                                gid="unstable",
                            )  # fmt: skip
                            continue
                        q10, q90 = r["q10"], min(r["q90"], top)
                        if noise and r["seeds"] > 1:
                            ax.plot([x, x], [q10, q90], color=c, lw=1.0, zorder=2)
                            if math.isinf(r["q90"]):
                                ax.plot(x, top, "^", ms=3, color=c, clip_on=False)
                        ax.plot(x, r["median"], "o", ms=5, color=c, mfc=face, zorder=3)
                ax.set_ylim(lo, top * 1.25)
                ax.set_xlim(-0.6, len(ctl) - 0.4)
                ax.set_xticks(range(len(ctl)))
                ax.set_xticklabels([ADAPTIVE[n] for n in ctl], fontsize=7, rotation=20)
                ax.grid(axis="x", visible=False)
                if i == 0:
                    ax.set_title(model)
                if j == 0:
                    ax.set_ylabel(titles[floor], fontsize=8)
        grey = {"color": "0.3", "ls": ""}
        handles = [
            plt.Line2D([], [], marker="o", label="noise σ²=1e-3: median, 10–90 % of seeds", **grey),
            plt.Line2D([], [], marker="o", mfc="white", label="no noise (one run)", **grey),
            plt.Line2D([], [], marker="^", label="unstable: median inf (% of seeds)", **grey),
            plt.Line2D([], [], ls="--", color="0.3", label="ratio 1: as good as the floor"),
        ]
        fig.legend(handles=handles, loc="lower center", ncols=4, fontsize=7)
        n = int(data.loc[data["noise"], "seeds"].max()) if data["noise"].any() else 1
        fig.suptitle(
            "Yardsticks: adaptive controllers' post-start-up IAE over a floor "
            f"(paired per seed, {n} seeds)"
        )
        fig.subplots_adjust(left=0.09, right=0.985, top=0.9, bottom=0.15, wspace=0.08, hspace=0.35)
    return fig


LIMIT_COLORS = {
    "nlgpc_adaptive": "#1f4e9c",
    "nlgpc_fixed": "#6a9bd8",
    "gpc_adaptive": "#b2182b",
    "gpc_adaptive_lam1": "#e08214",
    "nmpc": "#1b7837",
}
LIMIT_LABELS = {
    "nlgpc_adaptive": "NLGPC",
    "nlgpc_fixed": "NLGPC, true θ",
    "gpc_adaptive": "GPC λ=1e-4",
    "gpc_adaptive_lam1": "GPC λ=1",
    "nmpc": "NMPC, Table 1 horizons",
}


def horizon_data(df: pd.DataFrame) -> pd.DataFrame:
    """The horizon sweep's noise-free rows, one per model and N2: IAE and ratio to the limit."""
    sweep = [sweep_name(n) for n in HORIZONS]
    sel = df[(~df["noise"].astype(bool)) & df["controller"].isin(sweep)]
    return sel[["model", "controller", "N2", "median_iae_post", "ratio_to_optimal"]].reset_index(
        drop=True
    )


def within_horizon(df: pd.DataFrame, model: str) -> float:
    """The smallest N2 of the sweep at which NMPC's noise-free IAE is within 10 % of the
    limit on ``model`` (NaN if none is)."""
    h = horizon_data(df)
    h = h[(h["model"] == model) & (h["ratio_to_optimal"].astype(float) <= WITHIN)]
    return float(h["N2"].min()) if not h.empty else math.nan


def _limit_value(
    df: pd.DataFrame, model: str, name: str = LIMIT, col: str = "median_iae_post"
) -> float:
    """A limit's value (``col``) on ``model``, NaN if the table has no such row."""
    r = df[(df["model"] == model) & (df["controller"] == name)]
    return float(r[col].iloc[0]) if not r.empty else math.nan


def draw_limit(df: pd.DataFrame):  # type: ignore[no-untyped-def]  # matplotlib Figure
    """Top row, one panel per model: the noise-free post-start-up IAE against the horizon
    N2 of NMPC (N1 = 1, Nu = N2), the limit (black) with its +10 % line, and NLGPC
    (adaptive and with the true θ), GPC and NMPC at Table 1's horizons as horizontal
    lines; the right axis reads the same as a ratio to the limit. The CSTR panel has no
    NMPC: the IAE over all post-start-up samples and over the 463 K and 473 K segments.
    Bottom row: with noise, the paired ratio to the (noise-free) limit, median and
    10–90 % of the seeds, per controller."""
    import matplotlib.pyplot as plt

    from ..paper.figures import STYLE

    models = list(dict.fromkeys(df["model"]))
    free = df[~df["noise"].astype(bool)]
    noisy = df[df["noise"].astype(bool)]
    with plt.style.context(STYLE):
        fig, axes = plt.subplots(2, len(models), figsize=(2.7 * len(models) + 0.6, 6.6),
                                 squeeze=False)  # fmt: skip
        for j, model in enumerate(models):
            ax = axes[0, j]
            ax.set_yscale("log")
            lim = _limit_value(df, model)
            fm = free[free["model"] == model].set_index("controller")
            if model in DE_MODELS:
                _horizon_panel(ax, fm, lim, _limit_value(df, model, LIMIT_WHOLE))
            else:
                _segment_panel(ax, fm, model)
            ax.set_title(model)
            if j == 0:
                ax.set_ylabel("IAE_post, no noise")
            _noisy_panel(axes[1, j], noisy[noisy["model"] == model], lim, j == 0)
        handles = [
            plt.Line2D([], [], color="k", lw=1.6, label="limit (optimal control)"),
            plt.Line2D([], [], color="k", lw=0.8, ls=":", label="limit + 10 %"),
            plt.Line2D([], [], color="0.45", lw=1.4, ls="-.",
                       label="whole-run limit: its post-start-up IAE"),
            plt.Line2D([], [], color=LIMIT_COLORS["nmpc"], marker="o", ms=4,
                       label="NMPC, N1 = 1, Nu = N2"),
            *[plt.Line2D([], [], color=c, ls="--", lw=1.0, label=LIMIT_LABELS[k])
              for k, c in LIMIT_COLORS.items()],
        ]  # fmt: skip
        fig.legend(handles=handles, loc="lower center", ncols=4, fontsize=7)
        fig.suptitle("The limit: full-horizon optimal control of the known plant, and how "
                     "far each controller is from it")  # fmt: skip
        fig.subplots_adjust(left=0.07, right=0.96, top=0.9, bottom=0.16, wspace=0.55,
                            hspace=0.45)  # fmt: skip
    return fig


def _ratio_axis(ax, lim: float) -> None:  # type: ignore[no-untyped-def]
    """A right axis that reads the IAE as a ratio to the limit (none for a zero limit)."""
    if math.isfinite(lim) and lim >= ZERO_IAE:
        sec = ax.secondary_yaxis("right", functions=(lambda v: v / lim, lambda r: r * lim))
        sec.set_ylabel("ratio to the limit", fontsize=7)
        sec.tick_params(labelsize=6.5)


def _zero_note(ax, lim: float) -> None:  # type: ignore[no-untyped-def]
    ax.text(0.5, 0.04, f"limit {lim:.1e} ≈ 0 (deadbeat):\nevery ratio is inf",
            transform=ax.transAxes, ha="center", va="bottom", fontsize=6.5, gid="zero")  # fmt: skip


def _horizon_panel(ax, fm: pd.DataFrame, lim: float, whole: float) -> None:  # type: ignore[no-untyped-def]
    """NMPC against N2, the limit and the other controllers as lines (:func:`draw_limit`)."""
    sweep = [sweep_name(n) for n in HORIZONS if sweep_name(n) in fm.index]
    n2 = fm.loc[sweep, "N2"].to_numpy(dtype=float)
    iae = fm.loc[sweep, "median_iae_post"].to_numpy(dtype=float)
    ax.set_xscale("log")
    ax.plot(n2, iae, "o-", color=LIMIT_COLORS["nmpc"], ms=4, lw=1.2, zorder=3)
    ax.set_xticks(list(HORIZONS))
    ax.set_xticklabels([str(h) for h in HORIZONS])
    ax.minorticks_off()
    ax.set_xlabel("NMPC horizon N2 (= Nu)", fontsize=7.5)
    vals = [v for v in iae if math.isfinite(v) and v > 0]
    for name, c in LIMIT_COLORS.items():
        if name in fm.index:
            v = float(fm.loc[name, "median_iae_post"])
            if math.isfinite(v) and v > 0:
                ax.axhline(v, color=c, ls="--", lw=1.0)
                vals.append(v)
            elif math.isinf(v):
                ax.text(
                    0.98, 0.98, f"{LIMIT_LABELS[name]}: unstable", color=c, fontsize=5.5,
                    ha="right", va="top", transform=ax.transAxes,
                )  # fmt: skip
    if math.isfinite(whole) and whole >= ZERO_IAE:
        ax.axhline(whole, color="0.45", lw=1.4, ls="-.")
        vals.append(whole)
    if math.isfinite(lim) and lim >= ZERO_IAE:
        ax.axhline(lim, color="k", lw=1.6)
        ax.axhline(WITHIN * lim, color="k", lw=0.8, ls=":")
        vals.append(lim)
        ax.set_ylim(min(vals) / 1.3, max(vals) * 1.6)
        _ratio_axis(ax, lim)
    else:
        ax.set_ylim(min(vals) / 3.0, max(vals) * 1.6)
        _zero_note(ax, lim)


def _segment_panel(ax, fm: pd.DataFrame, model: str) -> None:  # type: ignore[no-untyped-def]
    """The CSTR: IAE over all post-start-up samples, the low and the high segments."""
    cols = (("median_iae_post", "all"), ("median_iae_post_low", "low"),
            ("median_iae_post_high", "high"))  # fmt: skip
    lim = fm.loc[LIMIT] if LIMIT in fm.index else None
    for name in (LIMIT, *LIMIT_COLORS):
        if name not in fm.index:
            continue
        c = "k" if name == LIMIT else LIMIT_COLORS[name]
        ys = [float(fm.loc[name, col]) for col, _ in cols]
        mk = "s" if name == LIMIT else "o"
        ax.plot(range(len(cols)), ys, mk, color=c, ms=6 if name == LIMIT else 4,
                mfc="none" if name == LIMIT else c, zorder=3)  # fmt: skip
    labels = {"all": "all", "low": "463 K", "high": "473 K"} if model == "cstr" else {
        "all": "all", "low": "low w", "high": "high w"}  # fmt: skip
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

    ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xticks(range(len(cols)))
    ax.set_xticklabels([labels[k] for _, k in cols], fontsize=7)
    ax.set_xlim(-0.5, len(cols) - 0.5)
    ax.set_xlabel("post-start-up segments", fontsize=7.5)
    if lim is not None:
        for i, (col, _) in enumerate(cols):
            v = float(lim[col])
            ax.plot([i - 0.3, i + 0.3], [v, v], color="k", lw=1.6)
            ax.plot([i - 0.3, i + 0.3], [WITHIN * v, WITHIN * v], color="k", lw=0.8, ls=":")


def _noisy_panel(ax, nm: pd.DataFrame, lim: float, first: bool) -> None:  # type: ignore[no-untyped-def]
    """With noise: the paired ratio to the limit, median and 10–90 % of the seeds."""
    ax.set_yscale("log")
    names = [n for n in LIMIT_COLORS if n in set(nm["controller"])]
    if nm.empty:
        ax.axis("off")
        ax.text(0.5, 0.5, "no noisy runs\n(the paper's CSTR has no noise)", ha="center",
                va="center", fontsize=7, transform=ax.transAxes)  # fmt: skip
        return
    if not (math.isfinite(lim) and lim >= ZERO_IAE):
        ax.axis("off")
        ax.text(
            0.5, 0.5, f"with noise: every ratio is inf\n(the limit {lim:.1e} ≈ 0)",
            ha="center", va="center", fontsize=7, transform=ax.transAxes, gid="zero",
        )  # fmt: skip
        return
    r = nm.set_index("controller")
    finite = r[["ratio_to_optimal", "ratio_to_optimal_q10", "ratio_to_optimal_q90"]]
    fv = finite.to_numpy(dtype=float)
    fv = fv[np.isfinite(fv) & (fv > 0)]
    top = max(2.0, float(fv.max()) * 1.4) if fv.size else 2.0
    for k, name in enumerate(names):
        med = float(r.loc[name, "ratio_to_optimal"])
        q10, q90 = (
            float(r.loc[name, "ratio_to_optimal_q10"]),
            float(r.loc[name, "ratio_to_optimal_q90"]),
        )
        c = LIMIT_COLORS[name]
        if math.isinf(med):
            ax.plot(k, top, "^", color=c, ms=6, clip_on=False)
            ax.text(k, top / 1.15, UNSTABLE, color=c, fontsize=5.5, rotation=90, ha="center",
                    va="top", gid="unstable")  # fmt: skip
            continue
        ax.plot([k, k], [q10, min(q90, top)], color=c, lw=1.0)
        ax.plot(k, med, "o", color=c, ms=5)
    ax.axhline(1.0, color="k", lw=1.6)
    ax.axhline(WITHIN, color="k", lw=0.8, ls=":")
    ax.set_ylim(0.9, top * 1.25)
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels([LIMIT_LABELS[n].replace(", ", "\n") for n in names], fontsize=6,
                       rotation=30)  # fmt: skip
    ax.set_xlim(-0.6, len(names) - 0.4)
    ax.grid(axis="x", visible=False)
    if first:
        ax.set_ylabel("IAE_post / limit, noise σ²=1e-3\n(median, 10–90 % of seeds)", fontsize=7.5)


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
    from ..paper.figures import save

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
    from ..app.entry import command

    command(main)
