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
plant's own recursion: :class:`DifferenceEquation` (the difference equation of
:class:`~nlgpc.plants.hammerstein.HammersteinPlant`, models 1–4) and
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
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize
from scipy.signal import lfilter, lfiltic

from nlgpc.plants.cstr import MIN_PER_HOUR, CSTRParams, CSTRPlant, rk4_step, steady_state_feed
from nlgpc.plants.hammerstein import HammersteinPlant
from nlgpc.structure import ModelStructure
from nlgpc.validation import check_bounds, check_float, check_int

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


class Dynamics(Protocol):
    """A noise-free plant from rest, as :func:`solve` needs it.

    ``forward(u)`` returns the outputs ``y(0) … y(n−1)`` for the inputs
    ``u(0) … u(n−1)`` (``u(t)`` held from t to t+1) and a *tape* of what the adjoint
    needs; ``adjoint(u, tape, q)`` returns ``Σ_t q(t) ∂y(t)/∂u(s)`` for every s.
    """

    delay: int  # u(t) first moves y(t + delay)

    def forward(self, u: Array) -> tuple[Array, object]:
        """Outputs and the tape of one run."""
        ...

    def adjoint(self, u: Array, tape: object, q: Array) -> Array:
        """The gradient ``∂(qᵀy)/∂u`` (``q`` held fixed) of the run on ``tape``."""
        ...

    def steady_input(self, level: float, bounds: tuple[float, float]) -> float:
        """An input in ``bounds`` whose steady state is nearest ``level``."""
        ...


class DifferenceEquation:
    """The noise-free difference equation of a Hammerstein / bilinear plant (method §2.1).

        y(t) = −Σ_i a_i y(t−i) + Σ_j Σ_r b_{j,r} u^j(t−d−1−r) + Σ_r c_r u(t−1−r) y(t−1−ℓ−r)

    (``θ`` split by :meth:`~nlgpc.structure.ModelStructure.split`: ``A``, ``B_j``,
    ``B_bl = [c_r]``), with ``y`` and ``u`` at rest (``y_rest``, ``u_rest``) before
    t = 0, as :class:`~nlgpc.plants.hammerstein.HammersteinPlant` starts. Written as
    ``y(t) = Σ_{i=1..L} α_i(t) y(t−i) + g(t)``: ``g`` holds the input powers and
    ``α_i(t) = −a_i + Σ_{r: 1+ℓ+r=i} c_r u(t−1−r)`` the (input-dependent) feedback, so
    the adjoint is the time-reversed recursion ``λ(t) = q(t) + Σ_i α_i(t+i) λ(t+i)``.
    Without a bilinear term α is constant and both recursions are the linear filter
    ``1/A`` (:func:`scipy.signal.lfilter`, forward and in reversed time); with one they
    run sample by sample.

    Parameters
    ----------
    structure, theta
        The model (the plant's ``structure`` and ``theta``).
    y_rest, u_rest
        Output and input before t = 0.
    """

    def __init__(
        self,
        structure: ModelStructure,
        theta: ArrayLike,
        *,
        y_rest: float = 0.0,
        u_rest: float = 0.0,
    ) -> None:
        if not isinstance(structure, ModelStructure):
            raise ValueError(f"structure: must be a ModelStructure, got {structure!r}")
        A, Bs, Bbl = structure.split(theta)
        self.structure = structure
        self.a = A[1:].copy()
        self.B = [b.copy() for b in Bs]
        self.c = None if Bbl is None else Bbl.copy()
        self.y_rest = check_float("y_rest", y_rest)
        self.u_rest = check_float("u_rest", u_rest)
        self.delay = structure.d + 1
        self.pad = structure.max_lag  # pre-history samples the recursion reaches back
        lags = [structure.nA]
        if self.c is not None:
            lags.append(1 + structure.lag + self.c.size - 1)
        self.L = max(max(lags), 1)  # feedback taps α_1 … α_L
        self._den = np.zeros(self.L + 1)  # A padded to L taps: 1/A is the constant feedback
        self._den[: A.size] = A
        self._zi = lfiltic([1.0], self._den, [self.y_rest] * self.L)  # y at rest before 0

    @classmethod
    def of(cls, plant: HammersteinPlant) -> DifferenceEquation:
        """The plant's own difference equation (refused with a disturbance: not the paper's)."""
        if not isinstance(plant, HammersteinPlant):
            raise ValueError(f"plant: must be a HammersteinPlant, got {plant!r}")
        if plant.load_step is not None or plant.drift is not None:
            raise ValueError(
                "plant: the limit is computed for the undisturbed plant; this one has "
                f"load_step={plant.load_step}, drift={plant.drift}"
            )
        return cls(plant.structure, plant.theta, y_rest=plant.y_rest, u_rest=plant.u_rest)

    def _padded_u(self, u: Array) -> Array:
        up = np.full(self.pad + u.size, self.u_rest)
        up[self.pad :] = u
        return up

    def _alpha(self, up: Array, n: int) -> Array:
        """``α_i(t)`` for t = 0 … n−1, ``(n, L)``."""
        P, s = self.pad, self.structure
        alpha = np.zeros((n, self.L))
        alpha[:, : self.a.size] = -self.a
        if self.c is not None:
            for r, cr in enumerate(self.c):
                # c_r u(t−1−r) multiplies y(t−1−ℓ−r): tap i = 1 + ℓ + r
                alpha[:, s.lag + r] += cr * up[P - 1 - r : P - 1 - r + n]
        return alpha

    def forward(self, u: Array) -> tuple[Array, object]:
        """``y(0) … y(n−1)`` for ``u(0) … u(n−1)``; the tape is ``(padded y, α)``."""
        u = np.asarray(u, dtype=float)
        n, P, k0 = u.size, self.pad, self.pad - self.structure.d - 1
        up = self._padded_u(u)
        g = np.zeros(n)
        for j, Bj in enumerate(self.B, start=1):
            pw = up if j == 1 else up**j
            for r, b in enumerate(Bj):
                g += b * pw[k0 - r : k0 - r + n]  # b_{j,r} u^j(t−d−1−r)
        alpha = self._alpha(up, n)
        if self.c is None:  # constant feedback: the linear filter 1/A, in C
            y = lfilter([1.0], self._den, g, zi=self._zi)[0]
            ypad = np.concatenate([np.full(P, self.y_rest), y])
            return y, (ypad, alpha)
        yp = [self.y_rest] * P + [0.0] * n
        al, gl = alpha.tolist(), g.tolist()
        for t in range(n):
            k = P + t
            acc = gl[t]
            for i, a in enumerate(al[t], start=1):
                acc += a * yp[k - i]
            yp[k] = acc
        ypad = np.asarray(yp)
        return ypad[P:].copy(), (ypad, alpha)

    def adjoint(self, u: Array, tape: object, q: Array) -> Array:
        """``Σ_t q(t) ∂y(t)/∂u(s)`` for s = 0 … n−1 (the discrete adjoint, class docstring)."""
        u = np.asarray(u, dtype=float)
        ypad, alpha = tape  # type: ignore[misc]
        n, P, L, s = u.size, self.pad, self.L, self.structure
        q = np.asarray(q, dtype=float)
        if self.c is None:  # λ(t) = q(t) − Σ a_i λ(t+i): the filter 1/A in reversed time
            lam = lfilter([1.0], self._den, q[::-1])[::-1]
        else:
            lam = q.tolist() + [0.0] * L  # nothing beyond the run
            al = alpha.tolist() + [[0.0] * L] * L
            for t in range(n - 1, -1, -1):
                acc = lam[t]
                for i in range(1, L + 1):
                    acc += al[t + i][i - 1] * lam[t + i]
                lam[t] = acc
            lam = lam[:n]
        shift = self.delay + max(b.size for b in self.B) + (0 if self.c is None else self.c.size)
        lp = np.zeros(n + shift)
        lp[:n] = lam
        grad = np.zeros(n)
        for j, Bj in enumerate(self.B, start=1):
            dpow = np.ones(n) if j == 1 else j * u ** (j - 1)  # d u^j / du
            acc = np.zeros(n)
            for r, b in enumerate(Bj):
                acc += b * lp[s.d + 1 + r : s.d + 1 + r + n]  # y(s+d+1+r) holds b_{j,r} u^j(s)
            grad += acc * dpow
        if self.c is not None:
            y_lag = ypad[P - s.lag : P - s.lag + n]  # y(s − ℓ), the rest value before 0
            for r, cr in enumerate(self.c):
                grad += cr * lp[1 + r : 1 + r + n] * y_lag  # α_{1+ℓ+r}(s+1+r) holds c_r u(s)
        return grad

    def steady_output(self, u: float) -> float:
        """Steady-state output for a constant input ``u`` (inf where there is none)."""
        num = sum(float(Bj.sum()) * u**j for j, Bj in enumerate(self.B, start=1))
        den = 1.0 + float(self.a.sum()) - (0.0 if self.c is None else float(self.c.sum()) * u)
        return num / den if den != 0.0 else math.inf

    def steady_input(self, level: float, bounds: tuple[float, float]) -> float:
        """The input in ``bounds`` nearest ``u_rest`` whose steady output is ``level``.

        ``A(1) y = Σ_j B_j(1) u^j + B_bl(1) u y`` solved for u at ``y = level``; if no
        real root lies in the bounds, the bound whose steady output is nearer ``level``.
        """
        lo, hi = bounds
        coef = [float(Bj.sum()) for Bj in self.B]  # ascending powers u¹ … uⁿ
        poly = np.zeros(len(coef) + 1)
        poly[1:] = coef
        poly[0] = -level * (1.0 + float(self.a.sum()))
        if self.c is not None:
            poly[1] += level * float(self.c.sum())
        roots = np.roots(poly[::-1])
        real = [float(r.real) for r in roots if abs(r.imag) < 1e-12 and lo <= r.real <= hi]
        if real:
            return min(real, key=lambda r: (abs(r - self.u_rest), r))
        return min((lo, hi), key=lambda b: abs(self.steady_output(b) - level))


def rhs_partials(To: Array, Fi: Array, p: CSTRParams) -> tuple[Array, Array, Array]:
    """Eq. 75's right-hand side ``f`` (K/h) and its partials ``∂f/∂To``, ``∂f/∂Fi``.

    Elementwise over arrays: ``f = [Fi Cp (Ti − To) + Q] / (M Cp)`` with
    ``Q = k0 V (−ΔH) exp(−ΔE/(R To))``, so ``∂f/∂To = [−Fi Cp + Q ΔE/(R To²)] / (M Cp)``
    and ``∂f/∂Fi = (Ti − To)/M``. ``f`` is :func:`nlgpc.plants.cstr.rhs` (to rounding);
    it serves the adjoint's linearisation only, never the trajectory.
    """
    q = p.k0 * p.V * p.minus_dH * np.exp(-p.dE / (p.R * To))
    mc = p.M * p.Cp
    f = (Fi * p.Cp * (p.Ti - To) + q) / mc
    f_T = (-Fi * p.Cp + q * p.dE / (p.R * To * To)) / mc
    f_F = (p.Ti - To) / p.M
    return f, f_T, f_F


def rk4_tangent(To: Array, Fi: Array, h: float, p: CSTRParams) -> tuple[Array, Array]:
    """``∂T⁺/∂To`` and ``∂T⁺/∂Fi`` of one :func:`~nlgpc.plants.cstr.rk4_step` from ``To``.

    The linearisation of the classical RK4 stages ``k1 = f(To)``, ``k2 = f(To + h/2 k1)``,
    ``k3 = f(To + h/2 k2)``, ``k4 = f(To + h k3)``, ``T⁺ = To + h/6 (k1 + 2k2 + 2k3 + k4)``
    (Fi held), elementwise over arrays of sub-step start states.
    """
    f1, a1, b1 = rhs_partials(To, Fi, p)
    dk1T, dk1F = a1, b1
    f2, a2, b2 = rhs_partials(To + 0.5 * h * f1, Fi, p)
    dk2T, dk2F = a2 * (1.0 + 0.5 * h * dk1T), a2 * (0.5 * h * dk1F) + b2
    f3, a3, b3 = rhs_partials(To + 0.5 * h * f2, Fi, p)
    dk3T, dk3F = a3 * (1.0 + 0.5 * h * dk2T), a3 * (0.5 * h * dk2F) + b3
    _, a4, b4 = rhs_partials(To + h * f3, Fi, p)
    dk4T, dk4F = a4 * (1.0 + h * dk3T), a4 * (h * dk3F) + b4
    dT = 1.0 + h / 6.0 * (dk1T + 2.0 * dk2T + 2.0 * dk3T + dk4T)
    dF = h / 6.0 * (dk1F + 2.0 * dk2F + 2.0 * dk3F + dk4F)
    return dT, dF


class SampledReactor:
    """The CSTR of eq. 75 sampled as :class:`~nlgpc.plants.cstr.CSTRPlant` samples it.

    ``To(t+1)`` is ``n_sub`` steps of :func:`nlgpc.plants.cstr.rk4_step` (the plant's own
    integrator, sub-step ``Ts_min / 60 / n_sub`` h) from ``To(t)`` with ``Fi = u(t)``
    held, from ``To(0) = To0``. The adjoint is the discrete one of those same steps:
    per sample ``∂To(t+1)/∂To(t) = Π_s a_s`` and ``∂To(t+1)/∂u(t) = Σ_s b_s Π_{s'>s} a_{s'}``
    with ``a_s, b_s`` of :func:`rk4_tangent` at the sub-step start states on the tape.

    Parameters
    ----------
    params, Ts_min, n_sub, To0
        As :class:`~nlgpc.plants.cstr.CSTRPlant`.
    """

    delay = 1

    def __init__(self, params: CSTRParams, *, Ts_min: float, n_sub: int, To0: float) -> None:
        if not isinstance(params, CSTRParams):
            raise ValueError(f"params: must be a CSTRParams, got {params!r}")
        self.params = params
        self.Ts_min = check_float("Ts_min", Ts_min, low=0.0, low_open=True)
        self.n_sub = check_int("n_sub", n_sub, minimum=1)
        self.To0 = check_float("To0", To0, low=params.Ti, low_open=True)
        self.h = self.Ts_min / MIN_PER_HOUR / self.n_sub  # the plant's RK4 sub-step, h

    @classmethod
    def of(cls, plant: CSTRPlant) -> SampledReactor:
        """The plant's own sampling (refused with a feed-temperature step: not the paper's)."""
        if not isinstance(plant, CSTRPlant):
            raise ValueError(f"plant: must be a CSTRPlant, got {plant!r}")
        if plant.Ti_step is not None:
            raise ValueError(
                f"plant: the limit is computed for the undisturbed CSTR; Ti_step={plant.Ti_step}"
            )
        return cls(plant.params, Ts_min=plant.Ts_min, n_sub=plant.n_sub, To0=plant.To0)

    def forward(self, u: Array) -> tuple[Array, object]:
        """``To(0) … To(n−1)`` (K) for the feeds ``u(0) … u(n−1)`` (kg/h); the tape is the
        ``(n−1, n_sub)`` sub-step start states."""
        u = np.asarray(u, dtype=float)
        n, m, h, p = u.size, self.n_sub, self.h, self.params
        sub = np.empty((max(n - 1, 0), m))
        y = np.empty(n)
        T = self.To0
        y[0] = T
        for t in range(n - 1):
            Fi = float(u[t])
            row = sub[t]
            for s in range(m):
                row[s] = T
                T = rk4_step(T, Fi, h, p)
            y[t + 1] = T
        return y, sub

    def adjoint(self, u: Array, tape: object, q: Array) -> Array:
        """``Σ_t q(t) ∂To(t)/∂u(s)`` for s = 0 … n−1 (class docstring)."""
        u = np.asarray(u, dtype=float)
        sub = np.asarray(tape)
        n = u.size
        grad = np.zeros(n)
        if n < 2:
            return grad
        F = np.broadcast_to(u[: n - 1, None], sub.shape)
        a, b = rk4_tangent(sub, F, self.h, self.params)
        A = np.ones(n - 1)  # ∂To(t+1)/∂To(t)
        B = np.zeros(n - 1)  # ∂To(t+1)/∂u(t)
        for s in range(self.n_sub):
            A = a[:, s] * A
            B = a[:, s] * B + b[:, s]
        lam = np.asarray(q, dtype=float).copy()  # λ(t) = q(t) + A_t λ(t+1)
        Al, ll = A.tolist(), lam.tolist()
        for t in range(n - 2, -1, -1):
            ll[t] += Al[t] * ll[t + 1]
        lam = np.asarray(ll)
        grad[: n - 1] = B * lam[1:]
        return grad

    def steady_input(self, level: float, bounds: tuple[float, float]) -> float:
        """The steady-state feed of ``level`` (:func:`~nlgpc.plants.cstr.steady_state_feed`),
        clipped to ``bounds``."""
        lo, hi = bounds
        return float(np.clip(steady_state_feed(level, self.params), lo, hi))


def dynamics_of(plant: object) -> DifferenceEquation | SampledReactor:
    """The :class:`Dynamics` of a project plant (HammersteinPlant or CSTRPlant)."""
    if isinstance(plant, HammersteinPlant):
        return DifferenceEquation.of(plant)
    if isinstance(plant, CSTRPlant):
        return SampledReactor.of(plant)
    raise ValueError(f"plant: must be a HammersteinPlant or a CSTRPlant, got {plant!r}")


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
    obj = _Objective(model, w, first, (lo, hi))
    runs = []
    for name, u0 in starts.items():
        u0 = np.asarray(u0, dtype=float)
        if u0.shape != w.shape or not np.all(np.isfinite(u0)):
            raise ValueError(f"starts: {name!r} must be {w.size} finite inputs, got {u0.shape}")
        runs.append(_run_start(obj, str(name), u0, [e * scale for e in eps_rel], maxiter))
    best = min(runs, key=lambda r: r.iae)
    return Limit(best.u, best.y, best.iae, best.name, first, tuple(runs))


def _run_start(obj: _Objective, name: str, u0: Array, eps: list[float], maxiter: int) -> StartRun:
    """Every stage of one start (each from the previous stage's solution)."""
    v = obj.scaled(u0)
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
    return StartRun(name, iae0, tuple(stages), best[1], best[2], best[0])
