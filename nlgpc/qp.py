"""Small dense constrained least squares for the predictive laws (method §6.1).

Both problems are ``min ‖G z − r‖² + λ‖z‖²`` over a handful of decisions z (the
control horizon Nu, rarely more than 5):

* :func:`box_lsq`: bounds ``lo <= z <= hi`` only (NLGPC in x). scipy's
  ``lsq_linear`` with the BVLS method is an exact active-set method for this
  case; no new dependency.
* :func:`ineq_qp`: general linear inequalities ``C z <= b`` (GPC in Δu: rate
  limits on z, input bounds on the cumulative sums). A primal active-set method
  (Nocedal & Wright, Algorithm 16.3) started from a feasible point the caller
  gives (``z = 0``, "no move", is always feasible for GPC). For strictly convex
  problems of this size it terminates after a few KKT solves; writing it took
  fewer lines than the glue a QP package (DAQP, OSQP) would need, and it adds
  no dependency.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def lsq_cost(G: Array, r: Array, lam: float, z: Array) -> float:
    """``‖G z − r‖² + λ‖z‖²``."""
    e = G @ z - r
    return float(e @ e + lam * (z @ z))


def box_lsq(G: Array, r: Array, lam: float, lo: Array, hi: Array) -> Array:
    """Minimise ``‖G z − r‖² + λ‖z‖²`` subject to ``lo <= z <= hi`` (BVLS).

    Components with ``lo == hi`` are fixed and removed before the solve
    (``lsq_linear`` needs ``lo < hi``).
    """
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    n = G.shape[1]
    fixed = hi <= lo
    z = np.where(fixed, lo, 0.0)
    free = ~fixed
    if not free.any():
        return z
    Gf = G[:, free]
    rf = r - G[:, fixed] @ z[fixed]
    m = int(free.sum())
    A = np.vstack([Gf, np.sqrt(lam) * np.eye(m)]) if lam > 0 else Gf
    b = np.concatenate([rf, np.zeros(m)]) if lam > 0 else rf
    from scipy.optimize import lsq_linear  # lazily: scipy.optimize costs ~1 s to import

    res = lsq_linear(A, b, bounds=(lo[free], hi[free]), method="bvls", tol=1e-14)
    z[free] = np.clip(res.x, lo[free], hi[free])
    assert z.shape == (n,)
    return z


def ineq_qp(
    G: Array, r: Array, lam: float, C: Array, b: Array, z0: Array, *, max_iter: int = 200
) -> Array:
    """Minimise ``‖G z − r‖² + λ‖z‖²`` subject to ``C z <= b`` from a feasible ``z0``.

    Primal active set (Nocedal & Wright, Alg. 16.3): each iteration solves the
    equality-constrained problem on the working set; a blocking constraint is
    added, a constraint with a negative multiplier dropped. Returns the best
    feasible point reached if ``max_iter`` runs out (not seen in practice).
    """
    H = G.T @ G + lam * np.eye(G.shape[1])
    g = -(G.T @ r)
    z = np.array(z0, dtype=float)
    n = z.size
    W: list[int] = []
    for _ in range(max_iter):
        grad = H @ z + g
        k = len(W)
        K = np.zeros((n + k, n + k))
        K[:n, :n] = H
        if k:
            Cw = C[W]
            K[:n, n:] = Cw.T
            K[n:, :n] = Cw
        rhs = np.concatenate([-grad, np.zeros(k)])
        try:
            sol = np.linalg.solve(K, rhs)
        except np.linalg.LinAlgError:
            sol = np.linalg.lstsq(K, rhs, rcond=None)[0]
        p, mu = sol[:n], sol[n:]
        if np.abs(p).max() <= 1e-13 * (1.0 + np.abs(z).max()):
            if k == 0 or mu.min() >= -1e-12 * (1.0 + np.abs(mu).max()):
                return z
            del W[int(np.argmin(mu))]
            continue
        Cp = C @ p
        alpha, block = 1.0, -1
        for i in range(C.shape[0]):
            if i in W or Cp[i] <= 1e-15:
                continue
            a = (b[i] - C[i] @ z) / Cp[i]
            if a < alpha:
                alpha, block = max(a, 0.0), i
        z = z + alpha * p
        if block >= 0:
            W.append(block)
    return z


def rate_constraints(
    Nu: int, u_prev: float | Array, lo: float, hi: float, du_max: float | None
) -> tuple[Array, Array]:
    """``C z <= b`` for GPC's Δu decisions (input bounds and rate limit).

    ``lo <= u(t−1) + Σ_{i<=j} z_i <= hi`` and ``|z_j| <= du_max``. ``u_prev`` may be one
    number per member; then ``b`` has the members on its last axis (``C`` is the same).

    The input stays at its last value between and after the decisions, so the bounds
    at the decision samples cover the whole horizon.
    """
    u_prev = np.asarray(u_prev, dtype=float)
    ones = np.ones((Nu, *u_prev.shape))
    L = np.tril(np.ones((Nu, Nu)))
    rows = [L, -L]
    rhs = [ones * (hi - u_prev), ones * (u_prev - lo)]
    if du_max is not None:
        rows += [np.eye(Nu), -np.eye(Nu)]
        rhs += [ones * du_max, ones * du_max]
    return np.vstack(rows), np.concatenate(rhs)
