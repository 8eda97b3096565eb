"""A nonlinear MPC on the plant's true difference-equation model: a yardstick for NLGPC.

The decision is the input itself, ``z = [u(t), …, u(t+Nu−1)]`` (held beyond the
control horizon), inside the input bounds; no pseudo-input, no inversion. The cost has
the receding-horizon form of GPC (method §8) with the same horizons and Δu weight:

    J(z) = Σ_{i=N1..N2} (ŷ(t+i) − w(t+i))² + λ Σ_{j=0..Nu−1} (u(t+j) − u(t+j−1))²

where ŷ simulates the model ``y(t+i) = φ(t+i)ᵀθ`` forward from the measured past
(noise-free; the controller is given the true θ, ``estimator=fixed``).

The bounded problem is solved by IPOPT through CasADi (:func:`casadi.nlpsol`) with
exact first and second derivatives of the recursion (CasADi's algorithmic
differentiation). The NLP is built once per structure and horizon, with the measured
past, θ, the setpoints and λ as its parameters, and reused at every sample (and by every
copy of the controller in a batch), so a step costs one IPOPT call per start.

Starts (``starts``): the previous solution shifted by one sample (the warm start; at
t = 0 the input u(t−1) held), then u(t−1) held (not at t = 0, where it is the same),
then ``starts − 2`` inputs drawn uniformly inside the bounds from a Generator seeded by
``seed`` (reset with the loop, so a run is deterministic). ``starts = 1`` is the local
NMPC (``nmpc_local``: it stays on the branch the loop is on); more is the multistart
NMPC (the best of the starts by J). The cost is a polynomial in z, so it can have more
than one local minimum.

The chosen solution is kept only if J is no larger than at the warm start (else the
start is kept, with fallback ``optimizer`` unless the excess is round-off); a chosen
solve that stopped at IPOPT's iteration cap is flagged (fallback ``iteration_cap``).
Every solve's CPU time and end are logged in :class:`SolveLog`, one log shared by
the copies of a batch.

:meth:`NMPC.cost` evaluates J and its gradient in numpy (a reverse, adjoint pass,
:meth:`NMPC.adjoint`), independently of CasADi: it decides between starts, and with
scipy's SLSQP it is the cross-check of the IPOPT solution (tests/nlgpc/test_nmpc.py).
No integral action: with the true model and white equation noise the predictions are
unbiased.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import casadi
import numpy as np
from numpy.typing import NDArray

from nlgpc.controllers.base import StepRecord, Tuning, history_pad, setpoint_window
from nlgpc.structure import History, ModelStructure
from nlgpc.validation import check_bounds, check_float, check_int

Array = NDArray[np.float64]

FALLBACK_OPTIMIZER = "optimizer"  # the solver ended worse than its start: the start is kept
FALLBACK_CAP = "iteration_cap"  # the chosen solve stopped at IPOPT's iteration cap
# a solution worse than its start by less than this is round-off, not a failure (J of a
# steady state is ~1e-30): the start is kept without a flag
ROUND_REL, ROUND_ABS = 1e-9, 1e-20
CAPPED = "Maximum_Iterations_Exceeded"  # IPOPT's return status at its iteration cap


@dataclass
class SolveLog:
    """Every IPOPT solve of a controller and of its copies in a batch.

    ``step_seconds``: per step, the CPU seconds of all its solves
    (:func:`time.process_time`); ``iterations`` and ``capped``: per solve, IPOPT's
    iteration count and whether it stopped at the cap. Copying a controller shares the
    log (``__deepcopy__`` returns it), so a batch's members write to one log in the
    loop's fixed order.
    """

    step_seconds: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    capped: list[bool] = field(default_factory=list)

    def __deepcopy__(self, memo: dict[int, Any]) -> SolveLog:
        return self


_SOLVERS: dict[tuple[Any, ...], casadi.Function] = {}


def _recursion(structure: ModelStructure, yb: list[Any], ub: list[Any], theta: Any, k: int) -> Any:
    """``φ(k)ᵀθ`` at buffer index ``k`` written out term by term (symbolic or numeric):
    ``−Σ a_i y(k−i) + Σ_j Σ_r b_{j,r} u^j(k−d−1−r) + Σ_r bl_r u(k−1−r) y(k−1−ℓ−r)``."""
    s = structure
    out = 0
    pos = 0
    for i in range(1, s.nA + 1):
        out = out - theta[pos] * yb[k - i]
        pos += 1
    k0 = k - s.d - 1
    for j, deg in enumerate(s.nB, start=1):
        for r in range(deg + 1):
            out = out + theta[pos] * ub[k0 - r] ** j
            pos += 1
    if s.nBbl is not None:
        for r in range(s.nBbl + 1):
            out = out + theta[pos] * ub[k - 1 - r] * yb[k - 1 - s.lag - r]
            pos += 1
    return out


def build_solver(
    structure: ModelStructure, N1: int, N2: int, Nu: int, maxiter: int, tol: float
) -> casadi.Function:
    """The IPOPT NLP of J (module docstring), built once per key and cached.

    Decision ``z`` (Nu,); parameters, in order: y(t−m) … y(t) (m + 1), u(t−m) … u(t−1)
    (m), θ, w(t+N1) … w(t+N2) and λ, with ``m = structure.max_lag + 1``.
    """
    key = (structure, N1, N2, Nu, maxiter, tol)
    if key in _SOLVERS:
        return _SOLVERS[key]
    m, n = structure.max_lag + 1, structure.n_params
    z = casadi.SX.sym("z", Nu)
    yp, up = casadi.SX.sym("y", m + 1), casadi.SX.sym("u", m)
    th, wf, lam = casadi.SX.sym("theta", n), casadi.SX.sym("w", N2 - N1 + 1), casadi.SX.sym("lam")
    yb = [yp[i] for i in range(m + 1)]
    ub = [up[i] for i in range(m)] + [z[min(j, Nu - 1)] for j in range(N2)]
    for i in range(1, N2 + 1):
        yb.append(_recursion(structure, yb, ub, th, m + i))
    J = 0
    for i in range(N1, N2 + 1):
        J = J + (yb[m + i] - wf[i - N1]) ** 2
    prev = up[m - 1]
    for j in range(Nu):
        J = J + lam * (z[j] - prev) ** 2
        prev = z[j]
    nlp = {"x": z, "p": casadi.vertcat(yp, up, th, wf, lam), "f": J}
    opts = {
        "print_time": False,
        # the parameters' multipliers are never read: not computing them after each
        # solve removes work and changes no iterate
        "calc_lam_p": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": maxiter,
        "ipopt.tol": tol,
        "ipopt.linear_solver": "mumps",
        # a warm-started receding horizon starts near its optimum: a small barrier and
        # no push away from the bounds halve the iterations (same solutions, measured)
        "ipopt.mu_init": 1e-6,
        "ipopt.warm_start_init_point": "yes",
        "ipopt.warm_start_bound_push": 1e-9,
        "ipopt.warm_start_mult_bound_push": 1e-9,
        "ipopt.bound_push": 1e-9,
        "ipopt.bound_frac": 1e-9,
    }
    solver = casadi.nlpsol("nmpc", "ipopt", nlp, opts)
    _SOLVERS[key] = solver
    return solver


class NMPC:
    """Nonlinear MPC optimising u directly on the model ``y(t) = φ(t)ᵀθ``.

    Parameters
    ----------
    structure
        The model's structure (the plant's own for a true-model yardstick).
    tuning
        Horizons, the Δu weight λ and setpoint preview; P and T must be 1.
    bounds
        Input bounds ``(u_min, u_max)``, controller units.
    maxiter
        IPOPT iterations per solve (its cap).
    tol
        IPOPT's convergence tolerance (``tol``, on its scaled optimality error).
    starts
        Solves per step: 1 is the local (warm-started) NMPC; more adds u(t−1) held and
        ``starts − 2`` seeded random inputs (module docstring).
    seed
        Seed of the random starts' Generator (reset with the loop).
    """

    uses_pseudo_input = False

    def __init__(
        self,
        structure: ModelStructure,
        tuning: Tuning,
        bounds: tuple[float, float],
        *,
        maxiter: int = 200,
        tol: float = 1e-10,
        starts: int = 1,
        seed: int = 0,
    ) -> None:
        tuning.check_delay(structure.d)
        for name in ("P", "T"):
            if tuple(getattr(tuning, name)) != (1.0,):
                got = list(getattr(tuning, name))
                raise ValueError(f"{name}: nmpc supports {name} = [1] only, got {got}")
        self.structure = structure
        self.tuning = tuning
        self.lo, self.hi = check_bounds("bounds", bounds)
        self.maxiter = check_int("maxiter", maxiter, minimum=1)
        self.tol = check_float("tol", tol, low=0.0)
        if not self.tol > 0.0:
            raise ValueError(f"tol: must be > 0 (IPOPT's tolerance), got {tol!r}")
        self.starts = check_int("starts", starts, minimum=1)
        self.seed = check_int("seed", seed, minimum=0)
        self.pad_needed = history_pad(structure, tuning, None)
        self._m = structure.max_lag + 1  # past samples each prediction copies
        n = self._m + tuning.N2 + 1
        self._yb = np.empty(n)
        self._ub = np.empty(n)
        self._phi = np.empty(structure.n_params)
        self._z: Array | None = None
        self.log = SolveLog()
        self._rng = np.random.default_rng(self.seed)

    @property
    def bounds(self) -> tuple[float, float]:
        """Input bounds (controller units)."""
        return self.lo, self.hi

    def reset(self, history: History) -> None:
        """Attach to the loop's signal buffers; forget the warm start, reseed the random
        starts."""
        self.h = history
        self._z = None
        self._rng = np.random.default_rng(self.seed)
        self.yhat = np.zeros(self.tuning.N2 - self.tuning.N1 + 1)

    def predict(self, theta: Array, t: int, z: Array) -> Array:
        """ŷ(t+1) … ŷ(t+N2) for the inputs ``z`` (held after the control horizon)."""
        h, m, tn = self.h, self._m, self.tuning
        k = h.index(t)
        yb, ub = self._yb, self._ub
        yb[: m + 1] = h.y[k - m : k + 1]
        ub[:m] = h.u[k - m : k]
        nz = z.size
        for j in range(tn.N2):
            ub[m + j] = z[min(j, nz - 1)]
        s, phi = self.structure, self._phi
        for i in range(1, tn.N2 + 1):
            yb[m + i] = float(s.regressor(yb, ub, m + i, out=phi) @ theta)
        return yb[m + 1 : m + tn.N2 + 1].copy()

    def jacobian(self, theta: Array, z: Array) -> Array:
        """∂ŷ(t+i)/∂z_l, ``(N2, Nu)``, for the buffers the last :meth:`predict` filled.

        Forward sensitivities of ``A y = Σ_j B_j u^j(t−d−1) + B_bl [u(t−1)·y(t−1−ℓ)]``:
        the measured past has none, ∂u(t+j)/∂z_l = 1 where ``l = min(j, Nu−1)``.
        """
        s, tn, m = self.structure, self.tuning, self._m
        yb, ub = self._yb, self._ub
        A, Bs, Bbl = s.split(theta)
        nz, n = z.size, yb.size
        dy = np.zeros((n, nz))
        du = np.zeros((n, nz))
        for j in range(tn.N2):
            du[m + j, min(j, nz - 1)] = 1.0
        for i in range(1, tn.N2 + 1):
            k = m + i
            g = np.zeros(nz)
            for a_i in range(1, A.size):
                g -= A[a_i] * dy[k - a_i]
            k0 = k - s.d - 1
            for p, Bp in enumerate(Bs, start=1):
                for r in range(Bp.size):
                    g += Bp[r] * p * ub[k0 - r] ** (p - 1) * du[k0 - r]
            if Bbl is not None:
                for r in range(Bbl.size):
                    ku, ky = k - 1 - r, k - 1 - s.lag - r
                    g += Bbl[r] * (du[ku] * yb[ky] + ub[ku] * dy[ky])
            dy[k] = g
        return dy[m + 1 : m + tn.N2 + 1]

    def adjoint(self, theta: Array, z: Array, g: Array) -> Array:
        """``Σ_i g_i ∂ŷ(t+N1−1+i)/∂z``, ``(Nu,)``: :meth:`jacobian`'s ``Jᵀg`` by a reverse pass.

        For the buffers the last :meth:`predict` filled; ``g`` has one entry per
        ŷ(t+N1) … ŷ(t+N2). The adjoint λ_k = ∂(Σ g ŷ)/∂ŷ_k runs back from ŷ(t+N2) through
        the recursion's dependences on earlier predictions (the measured past has
        none); O(N2) scalar operations where the Jacobian is O(N2·Nu), which is what
        makes long horizons (Nu = N2 = 50) affordable.
        """
        s, tn, m = self.structure, self.tuning, self._m
        yb, ub = self._yb.tolist(), self._ub.tolist()
        A, Bs, Bbl = s.split(theta)
        a, bs = A.tolist(), [(p, Bp.tolist()) for p, Bp in enumerate(Bs, start=1)]
        bl = None if Bbl is None else Bbl.tolist()
        N2, d, lag = tn.N2, s.d, s.lag
        lam = [0.0] * (m + N2 + 1)  # by buffer index; the predictions sit at m+1 … m+N2
        for i, gi in enumerate(np.asarray(g, dtype=float).tolist()):
            lam[m + tn.N1 + i] = gi
        gu = [0.0] * N2  # ∂/∂u(t+j), j = 0 … N2−1
        for k in range(m + N2, m, -1):
            lk = lam[k]
            if lk == 0.0:
                continue
            for i in range(1, len(a)):
                if k - i > m:
                    lam[k - i] -= a[i] * lk
            k0 = k - d - 1
            for p, Bp in bs:
                for r, b in enumerate(Bp):
                    ku = k0 - r
                    if ku >= m:
                        gu[ku - m] += lk * b * (1.0 if p == 1 else p * ub[ku] ** (p - 1))
            if bl is not None:
                for r, c in enumerate(bl):
                    ku, ky = k - 1 - r, k - 1 - lag - r
                    if ky > m:
                        lam[ky] += lk * c * ub[ku]
                    if ku >= m:
                        gu[ku - m] += lk * c * yb[ky]
        nz = z.size
        out = np.zeros(nz)
        for j, gj in enumerate(gu):
            out[min(j, nz - 1)] += gj
        return out

    def _terms(
        self, theta: Array, t: int, z: Array, wf: Array
    ) -> tuple[float, Array, Array, Array]:
        """J(z), the predictions ŷ(t+N1) … ŷ(t+N2), their errors ŷ − w and the moves Δu."""
        tn = self.tuning
        yhat = self.predict(theta, t, z)[tn.N1 - 1 : tn.N2]
        e = yhat - wf
        du = np.diff(np.concatenate(([self.h.u[self.h.index(t) - 1]], z)))
        return float(e @ e + tn.lam * (du @ du)), yhat, e, du

    def value(self, theta: Array, t: int, z: Array, wf: Array) -> tuple[float, Array]:
        """J(z) as :meth:`cost` gives it, without the gradient (what :meth:`step` ranks the
        starts by; inf where it is not finite), and ŷ(t+N1) … ŷ(t+N2) for ``z``."""
        j, yhat, _, _ = self._terms(theta, t, z, wf)
        return (j if np.isfinite(j) else np.inf), yhat

    def cost(self, theta: Array, t: int, z: Array, wf: Array) -> tuple[float, Array]:
        """J(z) of the module docstring and its gradient (``wf`` = w(t+N1) … w(t+N2))."""
        tn = self.tuning
        j, _, e, du = self._terms(theta, t, z, wf)
        # ∂Σ Δu²/∂z_l = 2 Δu_l − 2 Δu_{l+1}
        gdu = 2.0 * du
        gdu[:-1] -= 2.0 * du[1:]
        grad = self.adjoint(theta, z, 2.0 * e) + tn.lam * gdu
        if not (np.isfinite(j) and np.all(np.isfinite(grad))):
            return np.inf, np.zeros_like(z)
        return j, grad

    def candidates(self, u_prev: float) -> list[Array]:
        """The starts of one step (module docstring), inside the bounds."""
        nu = self.tuning.Nu
        held = np.full(nu, u_prev)
        first = held if self._z is None else np.concatenate((self._z[1:], self._z[-1:]))
        out = [first] if self._z is None else [first, held][: self.starts]  # t = 0: same
        if self.starts > 2:
            out += list(self._rng.uniform(self.lo, self.hi, size=(self.starts - 2, nu)))
        return [np.clip(np.asarray(z, dtype=float), self.lo, self.hi) for z in out]

    def solve(self, z0: Array, p: Array) -> tuple[Array, bool]:
        """One IPOPT solve from ``z0`` with parameters ``p``: ``(z, stopped at the cap)``."""
        tn = self.tuning
        solver = build_solver(self.structure, tn.N1, tn.N2, tn.Nu, self.maxiter, self.tol)
        sol = solver(x0=z0, p=p, lbx=self.lo, ubx=self.hi)
        stats = solver.stats()
        capped = stats.get("return_status") == CAPPED
        self.log.iterations.append(int(stats.get("iter_count", -1)))
        self.log.capped.append(bool(capped))
        return np.asarray(sol["x"], dtype=float).ravel(), bool(capped)

    def repeat(self, starts: list[Array], i: int) -> None:
        """Log start ``i`` of this step as the solve of its first equal start.

        IPOPT from the same start with the same parameters and bounds runs the same
        iterates (it keeps nothing between calls), so a start equal to an earlier one
        (the warm start of ``Nu = 1`` is u(t−1) held; at a steady state so is every
        shifted plan) is not solved again: its J equals its twin's, which can never
        beat itself. The log still counts it, with its twin's iterations and cap.
        """
        twin = next(j for j in range(i) if np.array_equal(starts[i], starts[j]))
        k = len(self.log.iterations) - i + twin  # every start of the step logs one entry
        self.log.iterations.append(self.log.iterations[k])
        self.log.capped.append(self.log.capped[k])

    def step(self, t: int, theta: Array, w: Array) -> StepRecord:
        """Minimise J over the box from every start; apply u(t) = z[0] of the best."""
        tn, h, m = self.tuning, self.h, self._m
        k = h.index(t)
        wf = setpoint_window(w, t, tn)
        u_prev = float(h.u[k - 1])
        p = np.concatenate((h.y[k - m : k + 1], h.u[k - m : k], theta, wf, [tn.lam]))
        t0 = time.process_time()
        starts = self.candidates(u_prev)
        fallback = ""
        with np.errstate(all="ignore"):
            j0, yhat0 = self.value(theta, t, starts[0], wf)
            best, jbest, capped, yhat = starts[0], np.inf, False, yhat0
            for i, z0 in enumerate(starts):
                if any(np.array_equal(z0, s0) for s0 in starts[:i]):
                    self.repeat(starts, i)  # its twin's solve, J and record: nothing new
                    continue
                z, cap = self.solve(z0, p)
                z = np.clip(z, self.lo, self.hi)
                if np.all(np.isfinite(z)):
                    jz, yz = self.value(theta, t, z, wf)
                    if jz < jbest:
                        best, jbest, capped, yhat = z, jz, cap, yz
            if not jbest <= j0:  # the start is kept; flagged unless only round-off
                if not jbest <= j0 + ROUND_REL * j0 + ROUND_ABS:
                    fallback = FALLBACK_OPTIMIZER
                best, yhat = starts[0], yhat0
            elif capped:
                fallback = FALLBACK_CAP
            self.yhat = yhat  # the predictions of the input applied, made when J was
        self.log.step_seconds.append(time.process_time() - t0)
        self._z = best
        u = float(best[0])
        return StepRecord(u, u, self.yhat, fallback=fallback)
