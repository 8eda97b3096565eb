"""The estimator's health and the stability of the loop with the frozen estimates (method §14).

Per sample of a run: the covariance's trace and condition number (from the UD
factors), the size of the update ‖θ̂(t) − θ̂(t−1)‖, and the largest closed-loop
pole modulus ρ(t) of the *frozen* loop: the controller's linear law, designed with
θ̂(t) and without bounds, clips or rate limit, closed around the model θ̂(t) itself.

For GPC the model is ``A y(t) = B v(t−d−1)`` with v = u; for NLGPC it is the linear
part ``A y(t) = x(t−d−1)`` driven by the pseudo-input x (eq. 8; the inversion x → u
taken as exact). The law is the receding-horizon minimiser of eq. 33–45 with the
incremental (CARIMA) predictor; the closed loop's characteristic polynomial is then
GPC's ``A Δ R + q^{−d−1} B S`` of its RST form. :func:`frozen_loop_matrix` builds the
loop's one-sample transition matrix column by column from the law and the model
(both linear, so the columns are exact), and ρ is its spectral radius.
ρ < 1: the loop with the current model is stable. An observer T ≠ 1 adds its own
roots (the closed loop of GPC with T is ``T · (A Δ R + q^{−d−1} B S)``, Clarke &
Mohtadi 1989); ρ takes the largest of both. Undefined (NaN): NMPC (no linear
law), NLGPC's parallel predictor (A6), a fixed-model run's estimator columns.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from nlgpc.controllers.base import decision_map, first_block
from nlgpc.controllers.gpc import GPC
from nlgpc.controllers.nlgpc import NLGPC

Array = NDArray[np.float64]

__all__ = [
    "covariance_health",
    "covariance_trace",
    "frozen_loop_matrix",
    "pole_radius",
    "pole_radius_series",
]


def covariance_trace(U: Array, D: Array) -> Array:
    """Trace of ``P = U diag(D) Uᵀ`` per member: ``Σ_j D_j Σ_i U_ij²`` (no SVD)."""
    return ((U * U) * D[None, :, :]).sum(axis=(0, 1))


def covariance_health(U: Array, D: Array) -> tuple[Array, Array]:
    """Trace and condition number (2-norm) of ``P = U diag(D) Uᵀ`` per member.

    ``U`` is ``(n, n, S)`` unit upper triangular, ``D`` ``(n, S)``. Returns two ``(S,)``
    arrays; the condition number is NaN where P's smallest eigenvalue is not positive or
    its factors are not finite.
    """
    trace = covariance_trace(U, D)
    L = np.moveaxis(U * np.sqrt(np.maximum(D, 0.0))[None, :, :], 2, 0)  # P = L Lᵀ
    cond = np.full(trace.shape, np.nan)
    ok = np.isfinite(L).all(axis=(1, 2))  # an SVD of non-finite numbers raises
    if ok.any():
        sv = np.linalg.svd(L[ok], compute_uv=False)  # (S_ok, n), descending
        with np.errstate(divide="ignore", invalid="ignore"):
            cond[ok] = np.where(sv[:, -1] > 0, (sv[:, 0] / sv[:, -1]) ** 2, np.nan)
    return trace, cond


def frozen_loop_matrix(
    A: Array,
    B: Array,
    d: int,
    tuning: Any,
    lam: float,
    *,
    absolute: bool,
    future_x: str = "held",
) -> Array:
    """The one-sample transition matrix of the frozen linear loop.

    Parameters
    ----------
    A, B
        The model ``A(q⁻¹) y(t) = B(q⁻¹) v(t−d−1)``, A monic.
    d
        Dead time beyond the hold delay.
    tuning
        The controller's :class:`~nlgpc.controllers.base.Tuning` (N1, N2, Nu, P).
    lam
        The weight λ on the decisions.
    absolute
        The decisions are the inputs v themselves (NLGPC's x, eq. 45) rather than
        their increments Δv (GPC's Δu).
    future_x
        NLGPC's inputs past the control horizon (A4): ``"held"`` or ``"zero"``.

    Returns
    -------
    numpy.ndarray
        ``M`` with ``ξ(t+1) = M ξ(t)``, ``ξ(t) = [y(t) … y(t−ny+1), v(t−1) … v(t−nv)]``.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    nA, nB = A.size - 1, B.size - 1
    N1, N2, Nu = tuning.N1, tuning.N2, tuning.Nu
    P = np.asarray(tuning.P, dtype=float)
    ny = max(nA + 2, P.size)
    nv = nB + d + 2
    nf = N2 - d  # future inputs v(t) … v(t+N2−d−1) reach ŷ(t+1) … ŷ(t+N2)
    block = first_block(tuning, d)
    M = decision_map(nf, Nu, block, future_x if absolute else "delta")

    def errors(xi: Array, z: Array) -> Array:
        """P ŷ(t+i), i = N1 … N2 (w = 0), with the incremental predictor, for the columns
        of ``xi`` ``(n, k)`` and ``z`` ``(Nu, k)`` at once (the map is linear)."""
        zero = np.zeros(xi.shape[1])
        yv = {-k: xi[k] for k in range(ny)}  # y(t−k)
        vv = {-1 - k: xi[ny + k] for k in range(nv)}  # v(t−1−k)
        mz = M @ z
        for j in range(nf):
            vv[j] = mz[j] if absolute else vv[j - 1] + mz[j]

        def dv(k: int) -> Array:
            return vv.get(k, zero) - vv.get(k - 1, zero) if k - 1 >= -nv else zero

        def dy(k: int) -> Array:
            return yv[k] - yv[k - 1] if k - 1 > -ny else zero

        for i in range(1, N2 + 1):
            acc = yv[i - 1].copy()
            for j in range(1, nA + 1):
                acc -= A[j] * dy(i - j)
            for j in range(nB + 1):
                acc += B[j] * dv(i - d - 1 - j)
            yv[i] = acc
        rows = [sum(P[k] * yv[i - k] for k in range(P.size)) for i in range(N1, N2 + 1)]
        return np.array(rows)

    n = ny + nv
    eye_x = np.eye(n)
    Lx = errors(eye_x, np.zeros((Nu, n)))  # (rows, n)
    Lz = errors(np.zeros((n, Nu)), np.eye(Nu))  # (rows, Nu)
    K = -np.linalg.solve(Lz.T @ Lz + lam * np.eye(Nu), Lz.T @ Lx)  # z* = K ξ
    v_t = M[0] @ K  # v(t) (absolute) or Δv(t), as a row over ξ
    if not absolute:
        v_t = v_t + eye_x[ny]  # v(t) = v(t−1) + Δv(t)
    # the model as the plant: y(t+1) = −Σ a_j y(t+1−j) + Σ b_j v(t−d−j)
    y_next = np.zeros(n)
    for j in range(1, nA + 1):
        y_next[j - 1] -= A[j]
    for j in range(nB + 1):
        lag = d + j  # v(t−lag)
        y_next += B[j] * (v_t if lag == 0 else eye_x[ny + lag - 1])
    out = np.zeros((n, n))
    out[0] = y_next
    out[1:ny] = eye_x[: ny - 1]
    out[ny] = v_t
    out[ny + 1 :] = eye_x[ny : n - 1]
    return out


def pole_radius(
    A: Array, B: Array, d: int, tuning: Any, lam: float, *, absolute: bool, future_x: str = "held"
) -> float:
    """Largest closed-loop pole modulus ρ of the frozen loop (:func:`frozen_loop_matrix`),
    with the observer T's roots; NaN if the numbers are not finite or the law is singular."""
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        return np.nan
    try:
        Mx = frozen_loop_matrix(A, B, d, tuning, lam, absolute=absolute, future_x=future_x)
        rho = float(np.max(np.abs(np.linalg.eigvals(Mx))))
    except np.linalg.LinAlgError:
        return np.nan
    T = np.asarray(tuning.T, dtype=float)
    if T.size > 1:
        rho = max(rho, float(np.max(np.abs(np.roots(T)))))
    return rho


def pole_radius_series(controller: Any, theta: Array, lam: float | None = None) -> Array:
    """ρ(t) for each row of ``theta`` ``(samples, n_params)``: the frozen loop of
    ``controller`` (NLGPC with the finite-memory predictor, or GPC) at each θ̂(t).

    NaN throughout for any other controller; ``lam`` overrides the tuning's λ.
    """
    theta = np.asarray(theta, dtype=float)
    out = np.full(theta.shape[0], np.nan)
    if isinstance(controller, NLGPC) and controller.predictor_form == "finite_memory":
        absolute, future = True, controller.future_x
    elif isinstance(controller, GPC):
        absolute, future = False, "held"
    else:
        return out
    s, tn = controller.structure, controller.tuning
    lam = tn.lam if lam is None else float(lam)
    last, rho = None, np.nan
    for t, th in enumerate(theta):
        if last is None or not np.array_equal(th, last):  # an update skipped: the same loop
            A, Bs, _ = s.split(th)
            B = np.ones(1) if absolute else Bs[0]
            rho = pole_radius(A, B, s.d, tn, lam, absolute=absolute, future_x=future)
            last = th
        out[t] = rho
    return out
