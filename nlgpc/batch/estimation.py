"""Batched UD-RLS: Bierman's update for S members at once, with the dead zone and checks.

Mirrors :class:`~nlgpc.estimation.RLSEstimator` member by member: the same UD
arithmetic (:func:`~nlgpc.estimation.ud_update`, in the same order), the same dead
zone (A8), incremental regressors (A7) and rejection of troubled updates. Each call
returns what it did per member as a status code (:data:`APPLIED` …).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nlgpc.estimation import RLSEstimator, Update

Array = NDArray[np.float64]

APPLIED, DEAD_ZONE, WARM_UP, REJECTED = (int(v) for v in Update)
"""Status codes of one update, those of :class:`~nlgpc.estimation.Update`."""


def ud_update_batch(
    U: Array, D: Array, theta: Array, phi: Array, y: Array, lam: Array | float
) -> tuple[Array, Array, Array]:
    """:func:`~nlgpc.estimation.ud_update` for S members (last axis): new ``U, D, θ``.

    ``U`` is ``(n, n, S)``, ``D``, ``θ`` and ``φ`` are ``(n, S)``, ``y`` and ``lam`` ``(S,)``
    (or a scalar forgetting factor).
    """
    n = D.shape[0]
    Un = U.copy()
    Dn = D.copy()
    # f = Uᵀ φ (U unit upper triangular), v = D f
    f = np.empty_like(D)
    for j in range(n):  # ascending i, as a dot product sums
        acc = U[0, j] * phi[0]
        for i in range(1, j + 1):
            acc = acc + U[i, j] * phi[i]
        f[j] = acc
    v = D * f
    b = np.zeros_like(D)
    alpha = np.broadcast_to(np.asarray(lam, dtype=float), y.shape).copy()
    for j in range(n):
        alpha_next = alpha + f[j] * v[j]
        Dn[j] = D[j] * alpha / (alpha_next * lam)
        if j:
            col = U[:j, j]
            Un[:j, j] = col - b[:j] * (f[j] / alpha)
            b[:j] += col * v[j]
        b[j] = v[j]
        alpha = alpha_next
    e = y - _dot(phi, theta)
    return Un, Dn, theta + b * (e / alpha)


def _dot(a: Array, b: Array) -> Array:
    """``Σ_j a_j b_j`` per member, ascending j (``(n, S)`` each)."""
    acc = a[0] * b[0]
    for j in range(1, a.shape[0]):
        acc = acc + a[j] * b[j]
    return acc


class BatchRLS:
    """S copies of an :class:`~nlgpc.estimation.RLSEstimator` started from its initial state.

    Parameters
    ----------
    est
        The single estimator whose settings (θ0, P0, forgetting, dead zone,
        incremental, d_max) every member takes.
    S
        Number of members.
    forgetting
        Optional per-member forgetting factors ``(S,)`` instead of ``est.forgetting``.
    """

    def __init__(self, est: RLSEstimator, S: int, forgetting: Array | None = None) -> None:
        n = est.n_params
        self.n = n
        self.S = S
        self.lam: Array | float = est.forgetting if forgetting is None else forgetting
        self.dead_zone = est.dead_zone
        self.incremental = est.incremental
        self.d_max = est.d_max
        self.theta = np.repeat(est.theta[:, None], S, axis=1)
        self.U = np.repeat(np.eye(n)[:, :, None], S, axis=2)
        self.D = np.full((n, S), est.P0)
        self.prev: tuple[Array, Array] | None = None
        self.n_calls = np.zeros(S, dtype=np.int64)
        self.n_updates = np.zeros(S, dtype=np.int64)
        self.n_dead_zone = np.zeros(S, dtype=np.int64)
        self.n_warmup = np.zeros(S, dtype=np.int64)
        self.n_rejected = np.zeros(S, dtype=np.int64)
        self.trouble: list[str | None] = [None] * S

    def update(self, phi: Array, y: Array, du: Array, active: NDArray[np.bool_]) -> NDArray:
        """Take ``(φ(t), y(t))`` for the active members; return each member's status code.

        Inactive (frozen) members keep their state and get status ``REJECTED`` without
        being counted.
        """
        self.n_calls += active
        status = np.full(self.S, APPLIED, dtype=np.int8)
        if self.incremental:
            prev = self.prev
            self.prev = (phi.copy(), y.copy())
            if prev is None:
                status[:] = WARM_UP
                self.n_warmup += active
                return status
            phi = phi - prev[0]
            y = y - prev[1]
        finite = np.isfinite(phi).all(axis=0) & np.isfinite(y) & np.isfinite(du)
        dz = finite & (np.abs(du) < self.dead_zone)
        U, D, theta = ud_update_batch(self.U, self.D, self.theta, phi, y, self.lam)
        ok_res = np.isfinite(U).all(axis=(0, 1)) & np.isfinite(D).all(axis=0)
        ok_res &= np.isfinite(theta).all(axis=0)
        d_hi = D.max(axis=0)
        d_lo = D.min(axis=0)
        blow = ok_res & (d_hi > self.d_max)
        lost = ok_res & ~blow & (d_lo <= 0.0)
        apply = active & finite & ~dz & ok_res & ~blow & ~lost
        status[dz] = DEAD_ZONE
        rejected = active & ~apply & ~dz
        status[rejected | ~active] = REJECTED
        self.n_dead_zone += active & dz
        self.n_updates += apply
        self.n_rejected += rejected
        if rejected.any():
            for i in np.flatnonzero(rejected):
                self._note(int(i), finite[i], ok_res[i], blow[i], d_hi[i], d_lo[i])
        if apply.all():
            self.U, self.D, self.theta = U, D, theta
        elif apply.any():
            self.U[:, :, apply] = U[:, :, apply]
            self.D[:, apply] = D[:, apply]
            self.theta[:, apply] = theta[:, apply]
        return status

    def _note(self, i: int, finite: bool, ok: bool, blow: bool, d_hi: float, d_lo: float) -> None:
        """Remember member i's first rejection in the single estimator's words."""
        if self.trouble[i] is not None:
            return
        if not finite:
            reason = "non-finite data (phi, y or du)"
        elif not ok:
            reason = "non-finite result"
        elif blow:
            reason = f"covariance blow-up: max D = {d_hi:.3g} > d_max = {self.d_max:g}"
        else:
            reason = f"covariance lost positive definiteness: min D = {d_lo:.3g}"
        self.trouble[i] = f"update call {int(self.n_calls[i])}: {reason}"
