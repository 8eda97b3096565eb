"""Reference forms the tests compare the library with: textbook algorithms, one loop at a time.

None of these runs in the library, which implements each equation once, vectorised
over the members of a batch. Each is an independent statement of it:

- :func:`covariance_update`: recursive least squares in covariance form (the
  textbook recursion the UD factorisation replaces, method §4);
- :func:`bierman_update`: Bierman's UD measurement update written for one
  estimate with matrix products (Bierman 1977, ch. V);
- :class:`ScalarRLS`: the estimator of method §4 written loop by loop (dead zone,
  incremental regressors, rejection of troubled updates) around it;
- :func:`gain_sign_oracle`: the default x → u rule (A14) by brute force on a grid;
- :func:`dop853`: an ODE solved by scipy's DOP853 at a tight tolerance, for the RK4
  integrator (``nlgpc/rk4.py``) and the CSTR it samples.

Other oracles live beside their tests: the CARIMA model simulated forward
(``tests/nlgpc/test_controllers.py``), exhaustive active sets and a grid for the QPs
(``tests/nlgpc/test_constraints.py``), scipy's DOP853 for RK4 (``tests/nlgpc/test_cstr.py``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

Array = NDArray[np.float64]


def covariance_update(
    P: Array, theta: Array, phi: Array, y: float, forgetting: float
) -> tuple[Array, Array]:
    """One textbook covariance-form RLS step with forgetting factor λ_f.

    ``K = P φ / (λ_f + φᵀ P φ)``, ``θ' = θ + K (y − φᵀθ)``, ``P' = (P − K φᵀ P) / λ_f``.
    It does not re-symmetrise ``P``, so on ill-conditioned data it can lose symmetry
    and positive definiteness (the reason the library uses the UD form).
    """
    Pphi = P @ phi
    K = Pphi / (forgetting + phi @ Pphi)
    theta_new = theta + K * (y - phi @ theta)
    P_new = (P - np.outer(K, Pphi)) / forgetting
    return P_new, theta_new


def bierman_update(
    U: Array, D: Array, theta: Array, phi: Array, y: float, forgetting: float
) -> tuple[Array, Array, Array]:
    """Bierman's UD update for one estimate, with matrix products (``f = Uᵀφ`` by BLAS).

    ``alpha_0 = λ_f``; for ``j = 1..n``: ``alpha_j = alpha_{j-1} + f_j v_j``,
    ``D'_j = D_j alpha_{j-1} / (alpha_j λ_f)``, ``U'_ij = U_ij − b_i f_j / alpha_{j-1}``
    and ``b_i += U_ij v_j`` for ``i < j``, ``b_j = v_j``; the gain is ``b / alpha_n``.
    """
    n = D.shape[0]
    U_new, D_new = U.copy(), D.copy()
    f = U.T @ phi
    v = D * f
    b = np.zeros(n)
    alpha = forgetting
    for j in range(n):
        alpha_next = alpha + f[j] * v[j]
        D_new[j] = D[j] * alpha / (alpha_next * forgetting)
        col = U[:j, j]
        U_new[:j, j] = col - b[:j] * (f[j] / alpha)
        b[:j] += col * v[j]
        b[j] = v[j]
        alpha = alpha_next
    return U_new, D_new, theta + b * ((y - phi @ theta) / alpha)


class ScalarRLS:
    """One RLS estimator written loop by loop: dead zone (A8), incremental regressors (A7)
    and the rejection of troubled updates, around :func:`bierman_update`.

    ``apply`` returns the status code of :class:`nlgpc.estimation.Update` (0 applied,
    1 dead zone, 2 warm-up, 3 rejected) and keeps the first rejection's reason.
    """

    def __init__(
        self,
        theta0: Array,
        *,
        P0: float = 1e4,
        forgetting: float = 1.0,
        dead_zone: float = 1e-3,
        incremental: bool = False,
        D_max: float = 1e12,
    ) -> None:
        n = len(theta0)
        self.theta, self.U, self.D = np.array(theta0, dtype=float), np.eye(n), np.full(n, P0)
        self.forgetting, self.dead_zone, self.D_max = forgetting, dead_zone, D_max
        self.incremental, self.prev = incremental, None
        self.calls = self.updates = self.skips = self.rejected = 0
        self.trouble: str | None = None

    def _reject(self, why: str) -> int:
        self.rejected += 1
        if self.trouble is None:
            self.trouble = f"update call {self.calls}: {why}"
        return 3

    def apply(self, phi: Array, y: float, du: float) -> int:
        self.calls += 1
        phi = np.array(phi, dtype=float)
        if self.incremental:
            prev, self.prev = self.prev, (phi.copy(), y)
            if prev is None:
                return 2
            with np.errstate(all="ignore"):
                phi, y = phi - prev[0], y - prev[1]
        if not (np.all(np.isfinite(phi)) and np.isfinite(y) and np.isfinite(du)):
            return self._reject("non-finite data (phi, y or du)")
        if abs(du) < self.dead_zone:
            self.skips += 1
            return 1
        with np.errstate(all="ignore"):
            U, D, theta = bierman_update(self.U, self.D, self.theta, phi, y, self.forgetting)
        if not (np.all(np.isfinite(U)) and np.all(np.isfinite(D)) and np.all(np.isfinite(theta))):
            return self._reject("non-finite result")
        if D.max() > self.D_max:
            why = f"covariance blow-up: max D = {D.max():.3g} > D_max = {self.D_max:g}"
            return self._reject(why)
        if D.min() <= 0.0:
            return self._reject(f"covariance lost positive definiteness: min D = {D.min():.3g}")
        self.U, self.D, self.theta = U, D, theta
        self.updates += 1
        return 0


def gain_sign_oracle(
    c: Array, x: float, u_prev: float, lo: float, hi: float, sign: float, grid: int = 200001
) -> tuple[float, float, float, bool] | None:
    """The default x → u rule (A14) by brute force on a dense grid: ``(a, b, u, clipped)``.

    The admissible interval is the maximal run of grid points where ``sign·φ'(u) > 0``
    (a run broken by a single point where φ' only touches zero is one run) holding
    u(t−1), else the nearest; x is clipped into its image and u found by bisection.
    None without an admissible interval. ``a, b`` are exact to the grid spacing.
    """
    u = np.linspace(lo, hi, grid)
    dc = np.polynomial.polynomial.polyder(c)
    slope = sign * np.polynomial.polynomial.polyval(u, dc)
    right = slope > 0
    # a zero of φ' that is not a sign change (an inflection) does not break the interval
    touch = (slope == 0) | (np.abs(slope) < 1e-12 * (1 + np.abs(slope).max()))
    inner = np.r_[False, right[:-2] & right[2:] & touch[1:-1], False]
    right |= inner
    if not right.any():
        return None
    edges = np.flatnonzero(np.diff(np.r_[0, right.astype(int), 0]))
    runs = [(u[s], u[e - 1]) for s, e in zip(edges[::2], edges[1::2], strict=True)]
    dist = [0.0 if a <= u_prev <= b else min(abs(u_prev - a), abs(u_prev - b)) for a, b in runs]
    a, b = runs[int(np.argmin(dist))]
    fa = float(np.polynomial.polynomial.polyval(a, c))
    fb = float(np.polynomial.polynomial.polyval(b, c))
    xc = min(max(x, min(fa, fb)), max(fa, fb))
    lo_u, hi_u = a, b
    for _ in range(200):  # bisection on the monotone interval
        mid = 0.5 * (lo_u + hi_u)
        fm = float(np.polynomial.polynomial.polyval(mid, c))
        if (fm - xc > 0) == (fa - xc > 0):
            lo_u, fa = mid, fm
        else:
            hi_u = mid
    return a, b, 0.5 * (lo_u + hi_u), not (min(fa, fb) <= x <= max(fa, fb))


def dop853(f: Callable[[Array], ArrayLike], x0: ArrayLike, t: float, tol: float = 1e-12) -> Array:
    """``x(t)`` of ``dx/dt = f(x)`` from ``x(0) = x0`` by scipy's DOP853 (an embedded
    8th-order Runge–Kutta pair) with ``rtol = atol = tol``: a second formulation of what
    :mod:`nlgpc.rk4` integrates, far more accurate than its sub-steps."""
    sol = solve_ivp(
        lambda _t, x: np.atleast_1d(f(x)),
        (0.0, t),
        np.atleast_1d(np.asarray(x0, dtype=float)),
        method="DOP853",
        rtol=tol,
        atol=tol,
    )
    assert sol.success
    return sol.y[:, -1]
