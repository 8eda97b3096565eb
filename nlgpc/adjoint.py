"""The plants of the limit as the solver needs them: forward runs and discrete adjoints.

The limit (:mod:`nlgpc.optimal`, method §10.2) minimises over every input of a run; its
gradient is the exact discrete adjoint of the plant's own recursion, written here for
the two plant families: :class:`DifferenceEquation` (the difference equation of
:class:`~nlgpc.plants.hammerstein.HammersteinPlant`, models 1–4; ``1/A`` applied with
:func:`scipy.signal.lfilter` forward and in reversed time) and :class:`SampledReactor`
(the CSTR sampled as :class:`~nlgpc.plants.cstr.CSTRPlant` samples it: ``n_sub`` steps
of :func:`nlgpc.plants.cstr.rk4_step` per sample, with :func:`rk4_tangent` the exact
derivative of one step). Each is checked against central finite differences and
against the plant itself, bit for bit (tests/nlgpc/test_optimal.py).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.signal import lfilter, lfiltic

from nlgpc.plants.cstr import (
    MIN_PER_HOUR,
    CSTRParams,
    CSTRPlant,
    steady_state_feed,
)
from nlgpc.plants.hammerstein import HammersteinPlant
from nlgpc.structure import ModelStructure
from nlgpc.validation import check_float, check_int

Array = NDArray[np.float64]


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
        self.theta = np.array(theta, dtype=float)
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
        return float(self.structure.steady_output(self.theta, u))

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
        # rk4.substeps of scalar_held_rhs written out in one loop: the same operations in
        # the same order (the same floats, tests/nlgpc/test_optimal.py), without the
        # Python calls per stage and sub-step (the limit's hot path on the CSTR)
        c_q = p.k0 * p.V * p.minus_dH  # as scalar_held_rhs takes them
        m_dE, R, Ti, mc, Cp = -p.dE, p.R, p.Ti, p.M * p.Cp, p.Cp
        exp = np.exp
        h2, h6 = 0.5 * h, h / 6.0  # rk4.step's 0.5 * h * k and h / 6.0 * (…)
        tape: list[float] = []
        T = self.To0
        y = [T]
        for Fi in u[: max(n - 1, 0)].tolist():
            fc = Fi * Cp
            for _ in range(m):
                tape.append(T)
                k1 = (fc * (Ti - T) + c_q * float(exp(m_dE / (R * T)))) / mc
                x = T + h2 * k1
                k2 = (fc * (Ti - x) + c_q * float(exp(m_dE / (R * x)))) / mc
                x = T + h2 * k2
                k3 = (fc * (Ti - x) + c_q * float(exp(m_dE / (R * x)))) / mc
                x = T + h * k3
                k4 = (fc * (Ti - x) + c_q * float(exp(m_dE / (R * x)))) / mc
                T = T + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            y.append(T)
        sub = np.asarray(tape, dtype=float).reshape(max(n - 1, 0), m)
        return np.asarray(y[:n], dtype=float), sub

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
