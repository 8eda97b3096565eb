"""A nonlinear MPC on the plant's true difference-equation model: a yardstick for NLGPC.

The decision is the input itself, ``z = [u(t), …, u(t+Nu−1)]`` (held beyond the
control horizon), inside the input bounds; no pseudo-input, no inversion. The cost has
the receding-horizon form of GPC (method §8) with the same horizons and Δu weight:

    J(z) = Σ_{i=N1..N2} (ŷ(t+i) − w(t+i))² + λ Σ_{j=0..Nu−1} (u(t+j) − u(t+j−1))²

where ŷ simulates the model ``y(t+i) = φ(t+i)ᵀθ`` forward from the measured past
(noise-free; the controller is given the true θ, ``estimator=fixed``). The bounded
problem is solved with SLSQP (:func:`scipy.optimize.minimize`, exact gradient by a
reverse (adjoint) pass, :meth:`NMPC.adjoint`), warm-started from the previous solution
shifted by one sample. The cost is a polynomial in z, so it can have more than one
local minimum; the warm start keeps the solution on the branch the loop is on. No
integral action: with the true model and white equation noise the predictions are
unbiased.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nlgpc.controllers.base import StepRecord, Tuning, history_pad, setpoint_window
from nlgpc.structure import History, ModelStructure
from nlgpc.validation import check_bounds, check_float, check_int

Array = NDArray[np.float64]

# SLSQP (bounded, exact gradient). L-BFGS-B solves the same problem but its Fortran core calls
# BLAS, whose thread pool made it ~20x slower on a loaded machine.
METHOD = "SLSQP"
FALLBACK_OPTIMIZER = "optimizer"  # the solver ended worse than its start: the start is kept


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
        SLSQP iterations per step.
    tol
        SLSQP's ``ftol``: it stops when J changes by less than this (absolute; near a
        steady state J is ~1e-10, so it must be far smaller to place u to ~1e-8).
    """

    uses_pseudo_input = False

    def __init__(
        self,
        structure: ModelStructure,
        tuning: Tuning,
        bounds: tuple[float, float],
        *,
        maxiter: int = 200,
        tol: float = 1e-16,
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
        self.pad_needed = history_pad(structure, tuning, None)
        self._m = structure.max_lag + 1  # past samples each prediction copies
        n = self._m + tuning.N2 + 1
        self._yb = np.empty(n)
        self._ub = np.empty(n)
        self._phi = np.empty(structure.n_params)
        self._z: Array | None = None

    @property
    def bounds(self) -> tuple[float, float]:
        """Input bounds (controller units)."""
        return self.lo, self.hi

    def reset(self, history: History) -> None:
        """Attach to the loop's signal buffers; forget the warm start."""
        self.h = history
        self._z = None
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

    def cost(self, theta: Array, t: int, z: Array, wf: Array) -> tuple[float, Array]:
        """J(z) of the module docstring and its gradient (``wf`` = w(t+N1) … w(t+N2))."""
        tn = self.tuning
        e = self.predict(theta, t, z)[tn.N1 - 1 : tn.N2] - wf
        du = np.diff(np.concatenate(([self.h.u[self.h.index(t) - 1]], z)))
        j = float(e @ e + tn.lam * (du @ du))
        # ∂Σ Δu²/∂z_l = 2 Δu_l − 2 Δu_{l+1}
        gdu = 2.0 * du
        gdu[:-1] -= 2.0 * du[1:]
        grad = self.adjoint(theta, z, 2.0 * e) + tn.lam * gdu
        if not (np.isfinite(j) and np.all(np.isfinite(grad))):
            return np.inf, np.zeros_like(z)
        return j, grad

    def step(self, t: int, theta: Array, w: Array) -> StepRecord:
        """Minimise J over the box; apply u(t) = z[0]."""
        tn = self.tuning
        k = self.h.index(t)
        wf = setpoint_window(w, t, tn)
        u_prev = float(self.h.u[k - 1])
        if self._z is None:
            z0 = np.full(tn.Nu, u_prev)
        else:
            z0 = np.concatenate((self._z[1:], self._z[-1:]))
        z0 = np.clip(z0, self.lo, self.hi)
        fallback = ""
        with np.errstate(all="ignore"):
            j0 = self.cost(theta, t, z0, wf)[0]
            from scipy.optimize import minimize  # lazily: ~1 s to import

            res = minimize(
                self._cost_z,
                z0,
                args=(theta, t, wf),
                jac=True,
                method=METHOD,
                bounds=[(self.lo, self.hi)] * tn.Nu,
                options={"maxiter": self.maxiter, "ftol": self.tol},
            )
            z = np.clip(np.asarray(res.x, dtype=float), self.lo, self.hi)
            jz = self.cost(theta, t, z, wf)[0]
            if not (np.all(np.isfinite(z)) and jz <= j0):
                z, fallback = z0, FALLBACK_OPTIMIZER
            self.yhat = self.predict(theta, t, z)[tn.N1 - 1 : tn.N2]
        self._z = z
        u = float(z[0])
        return StepRecord(u, u, self.yhat, fallback=fallback)

    def _cost_z(self, z: Array, theta: Array, t: int, wf: Array) -> tuple[float, Array]:
        """J with z first, as :func:`scipy.optimize.minimize` calls it."""
        return self.cost(theta, t, z, wf)
