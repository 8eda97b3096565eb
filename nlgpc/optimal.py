"""The true limit of an experiment: full-horizon optimal control of the known plant.

The problem (method §10.2). Given the plant exactly (noise-free), the whole setpoint
schedule ``w(0) … w(n−1)`` in advance and the input bounds, find the inputs of the
whole run that minimise the post-start-up IAE::

    minimise over u(0) … u(n−1)    IAE_post(u) = Σ_{t=t0}^{n−1} |w(t) − y(t; u)|
    subject to                      u_lo ≤ u(t) ≤ u_hi,

where ``y(t; u)`` is the plant started at rest (as every closed-loop run is) and
driven by ``u``, and ``t0`` the first sample of the window (the first setpoint change:
the window of ``iae_post``, :func:`nlgpc.metrics.window_metrics`). The start-up inputs
``u(0) … u(t0−1)`` are free too: they only prepare the state at ``t0``. An input
``u(t)`` first moves ``y(t + delay)`` (``delay = d + 1``), so the last ``delay`` inputs
move no output of the run; they are held at the last one that does.

How it is solved (:func:`solve`): one NLP over every input that moves an output, in the
scaled variable ``v = (u − u_lo)/(u_hi − u_lo) ∈ [0, 1]``, by bounded L-BFGS-B
(:func:`scipy.optimize.minimize`) with the exact gradient of a discrete adjoint of the
plant's own recursion (:mod:`nlgpc.adjoint`): :class:`DifferenceEquation` (the
difference equation of :class:`~nlgpc.plants.hammerstein.HammersteinPlant`, models 1–4) and
:class:`SampledReactor` (the CSTR sampled as :class:`~nlgpc.plants.cstr.CSTRPlant`
samples it: ``n_sub`` steps of :func:`nlgpc.plants.cstr.rk4_step` per sample). ``|e|``
is not differentiable at 0, so each stage minimises the smoothed objective

    J_ε(u) = Σ_{t ≥ t0} s_ε(w(t) − y(t; u)),   s_ε(e) = sqrt(e² + ε²) − ε,

with ``|e| − ε ≤ s_ε(e) ≤ |e|``, hence ``J_ε ≤ IAE_post ≤ J_ε + (n − t0) ε``; ε is
tightened in stages (:data:`STAGES` × the setpoint span), each stage starting from the
previous one's solution. The whole schedule is run from several starting input
sequences (the NLGPC run's inputs among them, chosen by the caller). The result is the
best *exact* IAE found over the stages and starts: the IAE of an input sequence inside
the bounds, hence an upper bound of the true minimum (the problem is non-convex for
models 2–4 and the CSTR, so no local solver certifies the global minimum; for the
linear model 1 it is convex and a local minimum is global).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from nlgpc.adjoint import (
    DifferenceEquation,
    Dynamics,
    SampledReactor,
    dynamics_of,
    rhs_partials,
    rk4_tangent,
)
from nlgpc.validation import check_bounds, check_float, check_int

__all__ = [  # the dynamics live in nlgpc.adjoint; re-exported as the solver's vocabulary
    "DifferenceEquation",
    "Dynamics",
    "Limit",
    "SampledReactor",
    "Stage",
    "StartRun",
    "dynamics_of",
    "iae_post",
    "rhs_partials",
    "rk4_tangent",
    "smoothed_abs",
    "solve",
    "static_start",
]

Array = NDArray[np.float64]

STAGES = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
"""The smoothing ε of each stage, as a fraction of the setpoint span."""
MAXITER = 3000  # L-BFGS-B iterations per stage
FTOL = 1e-15  # L-BFGS-B: stop when (J_k − J_{k+1}) / max(|J_k|, |J_{k+1}|, 1) <= FTOL
GTOL = 1e-12  # L-BFGS-B: stop when the largest projected gradient (in v) is <= GTOL
MAXCOR = 20  # L-BFGS-B: correction pairs kept
PENALTY = 1e300  # the objective of an input sequence whose output overflows (no gradient)


def smoothed_abs(e: Array, eps: float) -> tuple[Array, Array]:
    """``s_ε(e) = sqrt(e² + ε²) − ε`` and its derivative ``e / sqrt(e² + ε²)``.

    ``|e| − ε ≤ s_ε(e) ≤ |e|``; ``eps = 0`` gives ``|e|`` and ``sign(e)``.
    """
    e = np.asarray(e, dtype=float)
    if eps == 0.0:
        return np.abs(e), np.sign(e)
    r = np.sqrt(e * e + eps * eps)
    # sqrt(e² + ε²) − ε = e² / (sqrt(e² + ε²) + ε), without the cancellation for |e| ≪ ε
    return e * e / (r + eps), e / r


def static_start(model: Dynamics, w: ArrayLike, bounds: tuple[float, float]) -> Array:
    """The open-loop inverse of the steady state: ``u(t)`` holds ``w(t + delay)`` at rest.

    Each setpoint level's steady input (:meth:`Dynamics.steady_input`), applied
    ``delay`` samples ahead of the level (the last level held to the end).
    """
    w = np.asarray(w, dtype=float)
    levels = {float(v): model.steady_input(float(v), bounds) for v in np.unique(w)}
    ahead = np.concatenate([w[model.delay :], np.full(min(model.delay, w.size), w[-1])])
    return np.array([levels[float(v)] for v in ahead[: w.size]])


@dataclass(frozen=True)
class Stage:
    """One L-BFGS-B stage of one start.

    Attributes
    ----------
    eps
        The smoothing ε of the stage (plant units).
    status, message
        L-BFGS-B's exit status (0 converged, 1 iteration or evaluation limit, 2 stopped
        otherwise, e.g. no decrease along the line search) and its message.
    nit, nfev
        Iterations and objective evaluations.
    smoothed
        ``J_ε`` at the stage's solution.
    iae
        The exact post-start-up IAE at the stage's solution.
    """

    eps: float
    status: int
    message: str
    nit: int
    nfev: int
    smoothed: float
    iae: float


@dataclass(frozen=True)
class StartRun:
    """The stages of one start: where it began and the best exact IAE it reached."""

    name: str
    iae_start: float  # exact IAE of the starting inputs (clipped to the bounds)
    stages: tuple[Stage, ...]
    u: Array = field(repr=False)  # the inputs of the stage with the lowest exact IAE
    y: Array = field(repr=False)
    iae: float = math.inf  # that stage's exact IAE
    last_v: Array = field(default_factory=lambda: np.zeros(0), repr=False)  # last stage's v


@dataclass(frozen=True)
class Limit:
    """The result of :func:`solve`: the best input sequence found and every start's run.

    Attributes
    ----------
    u, y
        Inputs and outputs of the best start (plant units), the whole run.
    iae
        Its exact post-start-up IAE: an upper bound of the true minimum.
    start
        The name of the start it came from.
    first
        First sample of the post-start-up window.
    runs
        Every start, in the order given.
    """

    u: Array = field(repr=False)
    y: Array = field(repr=False)
    iae: float
    start: str
    first: int
    runs: tuple[StartRun, ...]

    @property
    def gap(self) -> float:
        """Spread of the starts' final exact IAEs over the best: ``(max − min) / min``
        (0 when every start reached the same IAE; inf when the best is 0 and another is not)."""
        v = [r.iae for r in self.runs]
        lo, hi = min(v), max(v)
        if hi == lo:
            return 0.0
        return (hi - lo) / lo if lo > 0 else math.inf


def iae_post(w: Array, y: Array, first: int) -> float:
    """``Σ_{t ≥ first} |w(t) − y(t)|`` (inf if an output is not finite)."""
    e = np.asarray(w, dtype=float)[first:] - np.asarray(y, dtype=float)[first:]
    v = float(np.abs(e).sum())
    return v if math.isfinite(v) else math.inf


class _Objective:
    """``J_ε`` and its gradient in the scaled decision variable ``v`` (module docstring)."""

    def __init__(self, model: Dynamics, w: Array, first: int, bounds: tuple[float, float]) -> None:
        self.model, self.w, self.first = model, w, first
        self.lo, self.hi = bounds
        self.span = self.hi - self.lo
        self.n = w.size
        self.m = max(self.n - model.delay, 1)  # inputs that move an output of the run
        self.eps = 0.0

    def inputs(self, v: Array) -> Array:
        """The whole run's inputs: ``lo + span·v``, the last one held to the end."""
        u = np.empty(self.n)
        u[: self.m] = np.clip(self.lo + self.span * v, self.lo, self.hi)
        u[self.m :] = u[self.m - 1]
        return u

    def scaled(self, u: Array) -> Array:
        """``v`` of an input sequence (clipped into the bounds)."""
        return np.clip((np.asarray(u, dtype=float)[: self.m] - self.lo) / self.span, 0.0, 1.0)

    def __call__(self, v: Array) -> tuple[float, Array]:
        u = self.inputs(v)
        with np.errstate(over="ignore", invalid="ignore"):
            y, tape = self.model.forward(u)
            e = self.w[self.first :] - y[self.first :]
            s, ds = smoothed_abs(e, self.eps)
            j = float(s.sum())
            if not math.isfinite(j):
                return PENALTY, np.zeros_like(v)
            q = np.zeros(self.n)
            q[self.first :] = -ds  # ∂J/∂y(t) = −s'(e(t))
            g = self.model.adjoint(u, tape, q)[: self.m] * self.span
        if not np.all(np.isfinite(g)):
            return PENALTY, np.zeros_like(v)
        return j, g


def solve(
    model: Dynamics,
    w: ArrayLike,
    first: int,
    bounds: Sequence[float],
    starts: Mapping[str, ArrayLike],
    *,
    stages: Sequence[float] = STAGES,
    scale: float | None = None,
    maxiter: int = MAXITER,
    screened: Sequence[str] = (),
    keep: int = 3,
) -> Limit:
    """The best post-start-up IAE found over ``starts`` (module docstring).

    Parameters
    ----------
    model
        The plant (:class:`DifferenceEquation`, :class:`SampledReactor`).
    w
        The whole setpoint schedule, one per sample (plant units).
    first
        First sample of the post-start-up window (``0 <= first < len(w)``).
    bounds
        Finite input bounds ``(u_lo, u_hi)``, plant units.
    starts
        Name → a whole run's inputs (``len(w)`` values; clipped to the bounds).
    stages
        The smoothing ε of each stage as a fraction of ``scale`` (decreasing, > 0).
    scale
        The size ε is measured in; default the setpoint span ``max(w) − min(w)`` (1 if 0).
    maxiter
        L-BFGS-B iterations per stage.
    screened
        Starts (names of ``starts``) that are screened: each runs the first stage only,
        and the ``keep`` best of them by its exact IAE go on through the other stages
        from there (a two-phase multistart). A start run whole and a screened start
        kept give the same stages, so a kept start re-run alone reproduces its rows.
    keep
        How many screened starts go on (``>= 0``).

    Returns
    -------
    Limit
        The best start's inputs, outputs and exact IAE, and every start's stages.
    """
    w = np.asarray(w, dtype=float)
    if w.ndim != 1 or w.size < 2 or not np.all(np.isfinite(w)):
        raise ValueError("w: must be a 1-D array of at least 2 finite setpoints")
    first = check_int("first", first, minimum=0)
    if first >= w.size:
        raise ValueError(f"first: must be < len(w) = {w.size}, got {first}")
    lo, hi = check_bounds("bounds", bounds)
    if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
        raise ValueError(f"bounds: must be finite with u_lo < u_hi, got [{lo:g}, {hi:g}]")
    if not starts:
        raise ValueError("starts: needs at least one starting input sequence")
    eps_rel = [check_float("stages", s, low=0.0, low_open=True) for s in stages]
    if not eps_rel or any(b >= a for a, b in itertools.pairwise(eps_rel)):
        raise ValueError(f"stages: must be a non-empty decreasing list of ε > 0, got {stages}")
    span = float(w.max() - w.min())
    scale = (span if span > 0 else 1.0) if scale is None else scale
    scale = check_float("scale", scale, low=0.0, low_open=True)
    maxiter = check_int("maxiter", maxiter, minimum=1)
    keep = check_int("keep", keep, minimum=0)
    unknown = sorted(set(screened) - set(starts))
    if unknown:
        raise ValueError(f"screened: not names of starts: {unknown}")
    obj = _Objective(model, w, first, (lo, hi))
    eps = [e * scale for e in eps_rel]
    runs: dict[str, StartRun] = {}
    for name, u0 in starts.items():
        u0 = np.asarray(u0, dtype=float)
        if u0.shape != w.shape or not np.all(np.isfinite(u0)):
            raise ValueError(f"starts: {name!r} must be {w.size} finite inputs, got {u0.shape}")
        runs[str(name)] = _run_start(
            obj, str(name), u0, eps[:1] if name in screened else eps, maxiter
        )
    ranked = sorted((n for n in runs if n in screened), key=lambda n: (runs[n].stages[-1].iae, n))
    for name in ranked[:keep]:  # the best screened starts go on from their first stage
        runs[name] = _continue(obj, runs[name], eps[1:], maxiter)
    best = min(runs.values(), key=lambda r: r.iae)
    return Limit(best.u, best.y, best.iae, best.name, first, tuple(runs.values()))


def _continue(obj: _Objective, run: StartRun, eps: list[float], maxiter: int) -> StartRun:
    """``run`` carried on through the stages ``eps`` from its last stage's solution."""
    more = _run_start(obj, run.name, run.u, eps, maxiter, v0=run.last_v)
    stages = run.stages + more.stages
    best = min((run, more), key=lambda r: r.iae)
    return StartRun(run.name, run.iae_start, stages, best.u, best.y, best.iae, more.last_v)


def _run_start(
    obj: _Objective,
    name: str,
    u0: Array,
    eps: list[float],
    maxiter: int,
    v0: Array | None = None,
) -> StartRun:
    """Every stage of one start (each from the previous stage's solution); ``v0``, if
    given, is the scaled start itself (a run carried on: no round trip through u)."""
    v = obj.scaled(u0) if v0 is None else v0
    y0, _ = obj.model.forward(obj.inputs(v))
    iae0 = iae_post(obj.w, y0, obj.first)
    stages, best = [], (iae0, obj.inputs(v), y0)
    for e in eps:
        obj.eps = e
        res = minimize(
            obj,
            v,
            jac=True,
            method="L-BFGS-B",
            bounds=[(0.0, 1.0)] * obj.m,
            options={
                "maxiter": maxiter,
                "maxfun": 2 * maxiter,
                "ftol": FTOL,
                "gtol": GTOL,
                "maxcor": MAXCOR,
            },
        )
        v = np.clip(np.asarray(res.x, dtype=float), 0.0, 1.0)
        u = obj.inputs(v)
        y, _ = obj.model.forward(u)
        iae = iae_post(obj.w, y, obj.first)
        stages.append(
            Stage(
                eps=e,
                status=int(res.status),
                message=str(res.message),
                nit=int(res.nit),
                nfev=int(res.nfev),
                smoothed=float(res.fun),
                iae=iae,
            )
        )
        if iae < best[0]:
            best = (iae, u, y)
    return StartRun(name, iae0, tuple(stages), best[1], best[2], best[0], v)
