"""Recursive least squares for the ARX regression ``y(t) = phi(t)^T theta + e(t)`` (method §4).

The core is :func:`ud_update`, Bierman's UD measurement update with exponential
forgetting, for one estimate or for S members at once (members on the last
axis). :class:`RLSMembers` is the state of S estimators that the closed loop
updates once per sample: it adds the dead zone (ambiguity A8), the optional
incremental regressors (A7) and the rejection of numerically troubled updates.
:class:`RLSEstimator` holds the settings, makes the members of a run
(:meth:`RLSEstimator.members`) and is itself one estimator (a member of one) for
use outside the loop.

References
----------
G. J. Bierman, *Factorization Methods for Discrete Sequential Estimation*,
Academic Press, 1977 (UD measurement update, ch. V).
"""

from __future__ import annotations

from enum import IntEnum
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nlgpc.polynomial import dot
from nlgpc.validation import as_poly, check_float

if TYPE_CHECKING:
    from nlgpc.structure import ModelStructure

__all__ = ["RLSEstimator", "RLSMembers", "Update", "ud_update"]

FloatArray = NDArray[np.float64]


class Update(IntEnum):
    """What one estimator call did with its sample."""

    APPLIED = 0  # θ and P were updated
    DEAD_ZONE = 1  # skipped: |Δu| below the dead zone (A8)
    WARM_UP = 2  # skipped: the incremental regressors' first sample (A7)
    REJECTED = 3  # not applied: non-finite data or result, or a troubled covariance
    INACTIVE = 4  # not offered: the member is frozen (its loop has stopped); not counted


APPLIED, DEAD_ZONE, WARM_UP, REJECTED, INACTIVE = (int(v) for v in Update)


def ud_update(
    U: FloatArray,
    D: FloatArray,
    theta: FloatArray,
    phi: FloatArray,
    y: float | FloatArray,
    forgetting: float | FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One RLS step in UD form with forgetting factor λ_f = ``forgetting`` (Bierman 1977).

    With ``P = U diag(D) U^T`` (``U`` unit upper triangular) this computes the
    factors of

        P' = (P - P phi phi^T P / (λ_f + phi^T P phi)) / λ_f
        theta' = theta + P phi (y - phi^T theta) / (λ_f + phi^T P phi)

    without forming ``P``, so ``P'`` stays symmetric and, as long as every
    ``D > 0``, positive definite whatever the round-off.

    Parameters
    ----------
    U
        ``(n, n)`` unit upper triangular factor, or ``(n, n, S)`` for S members.
    D
        ``(n,)`` diagonal factor (all positive), or ``(n, S)``.
    theta
        ``(n,)`` current estimate, or ``(n, S)``.
    phi
        ``(n,)`` regressor, or ``(n, S)``.
    y
        Measured output (``(S,)`` for S members).
    forgetting
        Forgetting factor λ_f in (0, 1] (a number, or one per member).

    Returns
    -------
    U, D, theta
        New arrays; the inputs are not modified.

    Notes
    -----
    Bierman's algorithm with ``alpha_0 = λ_f``: ``f = U^T phi``, ``v = D f``;
    for ``j = 1..n``: ``alpha_j = alpha_{j-1} + f_j v_j``,
    ``D'_j = D_j alpha_{j-1} / (alpha_j λ_f)``, ``p_j = -f_j / alpha_{j-1}``,
    ``U'_ij = U_ij + b_i p_j`` and ``b_i <- b_i + U_ij v_j`` for ``i < j``,
    ``b_j = v_j``. At the end ``b = P phi`` and ``alpha_n = λ_f + phi^T P phi``,
    so the gain is ``K = b / alpha_n``. Every sum runs in ascending index, so a
    member's numbers do not depend on the other members.
    """
    n = D.shape[0]
    # f = U^T phi (U unit upper triangular): f_j = Σ_{i<=j} U_ij phi_i, ascending i
    f = U[0] * phi[0]
    for i in range(1, n):
        f[i:] += U[i, i:] * phi[i]
    v = D * f
    # alpha_j = alpha_{j-1} + f_j v_j from alpha_0 = λ_f: a running sum (ascending j)
    alpha = np.empty((n + 1, *D.shape[1:]))
    alpha[0] = forgetting
    alpha[1:] = f * v
    np.cumsum(alpha, axis=0, out=alpha)
    # D'_j = D_j alpha_{j-1} / (alpha_j λ_f)
    D_new = D * alpha[:-1] / (alpha[1:] * forgetting)
    # U'_ij = U_ij + b_i p_j,  p_j = -f_j / alpha_{j-1};  then b_i += U_ij v_j   (i < j);
    # b_j = v_j, and at the end b = P phi
    r = f / alpha[:-1]  # r_j = f_j / alpha_{j-1} = −p_j
    U_new = U.copy()
    b = v.copy()
    for j in range(1, n):
        col = U[:j, j]
        U_new[:j, j] = col - b[:j] * r[j]
        b[:j] += col * v[j]
    # theta' = theta + K e,  K = P phi / (λ_f + phi^T P phi)
    e = y - dot(phi, theta)
    return U_new, D_new, theta + b * (e / alpha[n])


class RLSMembers:
    """S estimators with the settings of one :class:`RLSEstimator`, from its initial state.

    The closed loop calls :meth:`observe` once per sample. Arrays have the members
    on the last axis: :attr:`theta` is ``(n, S)``, :attr:`U` ``(n, n, S)``, :attr:`D`
    ``(n, S)``, each counter ``(S,)``.

    Parameters
    ----------
    est
        The settings (θ0, P0, forgetting, dead zone, incremental, D_max).
    structure
        The model structure whose regressor :meth:`observe` builds, or None
        (then only :meth:`update` can be used).
    S
        Number of members.
    forgetting
        Per-member forgetting factors ``(S,)`` instead of ``est.forgetting``.
    """

    def __init__(
        self,
        est: RLSEstimator,
        structure: ModelStructure | None,
        S: int,
        forgetting: FloatArray | None = None,
    ) -> None:
        n = est.n_params
        self.structure = structure
        self.S = S
        self.forgetting: FloatArray | float = est.forgetting if forgetting is None else forgetting
        self.dead_zone = est.dead_zone
        self.incremental = est.incremental
        self.D_max = est.D_max
        self.theta = np.repeat(est._theta0[:, None], S, axis=1)
        self.U = np.repeat(np.eye(n)[:, :, None], S, axis=2)
        self.D = np.full((n, S), est.P0)
        self.phi = np.empty((n, S))
        self.prev: tuple[FloatArray, FloatArray] | None = None
        self.n_calls = np.zeros(S, dtype=np.int64)
        self.n_updates = np.zeros(S, dtype=np.int64)
        self.n_dead_zone = np.zeros(S, dtype=np.int64)
        self.n_warmup = np.zeros(S, dtype=np.int64)
        self.n_rejected = np.zeros(S, dtype=np.int64)
        self.trouble: list[str | None] = [None] * S

    def observe(self, y: FloatArray, u: FloatArray, k: int, active: NDArray[np.bool_]) -> NDArray:
        """Take sample t from the loop's buffers ``(length, S)`` (time t at index ``k``).

        Builds φ(t) and the dead-zone test's ``Δu = u(t−d−1) − u(t−d−2)`` and
        updates; returns each member's :class:`Update` code (:meth:`update`).
        """
        s = self.structure
        assert s is not None, "RLSMembers.observe needs the structure"
        phi = s.regressor(y, u, k, out=self.phi)
        return self.update(phi, y[k], u[k - s.d - 1] - u[k - s.d - 2], active)

    def update(
        self, phi: FloatArray, y: FloatArray, du: FloatArray, active: NDArray[np.bool_]
    ) -> NDArray:
        """Take ``(φ(t), y(t))`` and the dead zone's Δu for the active members.

        Returns each member's :class:`Update` code. Inactive (frozen) members keep
        their state and get ``INACTIVE`` without being counted. A troubled update
        (non-finite data or result, ``D`` above ``D_max`` or not positive) is not
        applied; it is counted and the member's first one described in :attr:`trouble`.
        """
        self.n_calls += active
        with np.errstate(all="ignore"):
            if self.incremental:
                prev = self.prev
                self.prev = (phi.copy(), y.copy())  # every call: consecutive samples
                if prev is None:
                    self.n_warmup += active
                    return np.where(active, WARM_UP, INACTIVE).astype(np.int8)
                phi = phi - prev[0]
                y = y - prev[1]
            finite = np.isfinite(phi).all(axis=0) & np.isfinite(y) & np.isfinite(du)
            dz = active & finite & (np.abs(du) < self.dead_zone)
            U, D, theta = ud_update(self.U, self.D, self.theta, phi, y, self.forgetting)
            ok = np.isfinite(U).all(axis=(0, 1)) & np.isfinite(D).all(axis=0)
            ok &= np.isfinite(theta).all(axis=0)
        d_hi = D.max(axis=0)
        d_lo = D.min(axis=0)
        apply = active & finite & ~dz & ok & (d_hi <= self.D_max) & (d_lo > 0.0)
        rejected = active & ~apply & ~dz
        status = np.where(active, REJECTED, INACTIVE).astype(np.int8)
        status[dz] = DEAD_ZONE
        status[apply] = APPLIED
        self.n_dead_zone += dz
        self.n_updates += apply
        self.n_rejected += rejected
        if rejected.any():
            for i in np.flatnonzero(rejected):
                self._note(int(i), finite[i], ok[i], d_hi[i], d_lo[i])
        if apply.all():
            self.U, self.D, self.theta = U, D, theta
        elif apply.any():
            np.copyto(self.U, U, where=apply)
            np.copyto(self.D, D, where=apply)
            np.copyto(self.theta, theta, where=apply)
        return status

    def _note(self, i: int, finite: bool, ok: bool, d_hi: float, d_lo: float) -> None:
        """Remember member i's first rejected update and why."""
        if self.trouble[i] is not None:
            return
        if not finite:
            reason = "non-finite data (phi, y or du)"
        elif not ok:
            reason = "non-finite result"
        elif d_hi > self.D_max:
            reason = f"covariance blow-up: max D = {d_hi:.3g} > D_max = {self.D_max:g}"
        else:
            reason = f"covariance lost positive definiteness: min D = {d_lo:.3g}"
        self.trouble[i] = f"update call {int(self.n_calls[i])}: {reason}"


def _count(name: str, doc: str) -> property:
    """A counter of the lone estimator: member 0's entry of :class:`RLSMembers`'s array."""
    return property(lambda self: int(getattr(self._m, name)[0]), doc=doc)


class RLSEstimator:
    """RLS in UD form with forgetting, dead zone and trouble checks (method §4).

    The settings of the closed loop's estimators (:meth:`members`), and one
    estimator itself (:meth:`apply`, :meth:`observe`): the same update, for a
    member of one.

    Parameters
    ----------
    theta0
        Initial estimate (non-empty, finite, 1-D). Its length fixes the
        number of parameters.
    P0
        Initial covariance ``P0 * I`` (> 0).
    forgetting
        Exponential forgetting factor λ_f in (0, 1] (A9).
    dead_zone
        Skip the update when ``|du| < dead_zone`` (A8); 0 turns it off.
    incremental
        Regress ``phi(t) - phi(t-1)`` on ``y(t) - y(t-1)`` instead of the
        positional signals (A7). The first call only stores the sample.
    D_max
        Bound on the diagonal ``D`` of the covariance's factors ``P = U diag(D) Uᵀ``
        (not a delay): an update that would make any element of ``D`` exceed it
        (covariance blow-up) is rejected.

    Notes
    -----
    A troubled update (non-finite data, non-finite result, ``D`` above
    ``D_max`` or not positive) is never applied: the previous state is kept,
    :attr:`n_rejected` counts it and :attr:`trouble` describes the first one.
    """

    def __init__(
        self,
        theta0: ArrayLike,
        *,
        P0: float = 1e4,
        forgetting: float = 1.0,
        dead_zone: float = 1e-3,
        incremental: bool = False,
        D_max: float = 1e12,
    ) -> None:
        self._theta0 = as_poly("theta0", theta0)
        if np.ndim(theta0) != 1:
            raise ValueError(f"theta0: must be a 1-D list of numbers, got {theta0!r}")
        self.P0 = check_float("P0", P0, low=0, low_open=True)
        self.forgetting = check_float("forgetting", forgetting, low=0, high=1, low_open=True)
        self.dead_zone = check_float("dead_zone", dead_zone, low=0)
        if not isinstance(incremental, bool | np.bool_):
            raise ValueError(f"incremental: must be True or False, got {incremental!r}")
        self.incremental = bool(incremental)
        self.D_max = check_float("D_max", D_max, low=0, low_open=True)
        self._structure: ModelStructure | None = None
        self.reset()

    @property
    def n_params(self) -> int:
        """Number of estimated parameters."""
        return self._theta0.size

    def members(
        self, structure: ModelStructure, S: int, forgetting: FloatArray | None = None
    ) -> RLSMembers:
        """S estimators with these settings from the initial state, for one run.

        ``forgetting``: one factor per member instead of :attr:`forgetting`.
        """
        if structure.n_params != self.n_params:
            raise ValueError(
                f"estimator: must estimate the controller's {structure.n_params} parameters, "
                f"got {self.n_params}"
            )
        return RLSMembers(self, structure, S, forgetting)

    # ----------------------------------------------------- one estimator
    def reset(self) -> None:
        """Return to the initial estimate and covariance, and zero every counter."""
        self._m = RLSMembers(self, self._structure, 1)

    def start(self, structure: ModelStructure) -> None:
        """Reset, and take the model structure whose regressor :meth:`observe` builds."""
        self._m = self.members(structure, 1)
        self._structure = structure

    def observe(self, y: FloatArray, u: FloatArray, k: int) -> Update:
        """Take sample t from 1-D signal buffers (time t at index ``k``): build φ(t) and the
        dead-zone test's ``Δu = u(t−d−1) − u(t−d−2)`` and update; say what was done.

        Call :meth:`start` first.
        """
        return Update(int(self._m.observe(y[:, None], u[:, None], k, _ONE)[0]))

    def update(self, phi: ArrayLike, y: float, du: float) -> bool:
        """Take ``(phi(t), y(t))``; return True when θ was updated (see :meth:`apply`)."""
        return self.apply(phi, y, du) is Update.APPLIED

    def apply(self, phi: ArrayLike, y: float, du: float) -> Update:
        """Take the sample ``(phi(t), y(t))``; return what was done with it.

        Parameters
        ----------
        phi
            Regressor φ(t), length :attr:`n_params`.
        y
            Output y(t).
        du
            Input increment ``u(t-d-1) - u(t-d-2)`` tested by the dead zone.

        Returns
        -------
        Update
            ``APPLIED``; ``WARM_UP`` or ``DEAD_ZONE`` when skipped; ``REJECTED`` for
            numerical trouble.
        """
        phi_arr = np.asarray(phi, dtype=float)
        if phi_arr.shape != (self.n_params,):
            raise ValueError(
                f"phi: must be a 1-D array of length {self.n_params}, got shape {phi_arr.shape}"
            )
        y1 = np.array([float(y)])
        du1 = np.array([float(du)])
        return Update(int(self._m.update(phi_arr[:, None].copy(), y1, du1, _ONE)[0]))

    @property
    def theta(self) -> FloatArray:
        """Current estimate θ (a copy)."""
        return self._m.theta[:, 0].copy()

    @property
    def U(self) -> FloatArray:
        """Unit upper triangular factor of P (a copy)."""
        return self._m.U[:, :, 0].copy()

    @property
    def D(self) -> FloatArray:
        """Diagonal factor of P as a 1-D array (a copy)."""
        return self._m.D[:, 0].copy()

    @property
    def covariance(self) -> FloatArray:
        """The parameter covariance ``P = U diag(D) U^T`` (not the controller's output
        filter ``P(q^-1)``, :attr:`nlgpc.controllers.Tuning.P`)."""
        U = self.U
        return (U * self.D) @ U.T

    n_calls = _count("n_calls", "Samples taken since the last reset.")
    n_updates = _count("n_updates", "Updates applied.")
    n_skipped_dead_zone = _count("n_dead_zone", "Samples skipped by the dead zone.")
    n_skipped_warmup = _count(
        "n_warmup", "Samples only stored (the incremental regressors' first)."
    )
    n_rejected = _count("n_rejected", "Updates rejected for numerical trouble.")

    @property
    def trouble(self) -> str | None:
        """The first rejected update's reason, if any."""
        return self._m.trouble[0]


_ONE = np.ones(1, dtype=bool)  # the one member of a lone estimator is active
