"""Recursive least squares for the ARX regression ``y(t) = phi(t)^T theta + e(t)`` (method §4).

The pure core is :func:`ud_update` (Bierman's UD measurement update with
exponential forgetting); :func:`covariance_update` is the textbook covariance
form, kept as the reference the tests compare against. :class:`RLSEstimator`
is the thin stateful wrapper the closed loop calls once per sample: it adds the
dead zone (ambiguity A8), the optional incremental regressors (A7) and the
rejection of numerically troubled updates.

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

from nlgpc.validation import as_poly, check_float

if TYPE_CHECKING:
    from nlgpc.structure import ModelStructure

__all__ = ["RLSEstimator", "Update", "covariance_update", "ud_update"]


class Update(IntEnum):
    """What one estimator call did with its sample (the batched engine uses the same codes)."""

    APPLIED = 0  # θ and P were updated
    DEAD_ZONE = 1  # skipped: |Δu| below the dead zone (A8)
    WARM_UP = 2  # skipped: the incremental regressors' first sample (A7)
    REJECTED = 3  # not applied: non-finite data or result, or a troubled covariance


FloatArray = NDArray[np.float64]


def ud_update(
    U: FloatArray,
    D: FloatArray,
    theta: FloatArray,
    phi: FloatArray,
    y: float,
    lam: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One RLS step in UD form with forgetting factor ``lam`` (Bierman 1977).

    With ``P = U diag(D) U^T`` (``U`` unit upper triangular) this computes the
    factors of

        P' = (P - P phi phi^T P / (lam + phi^T P phi)) / lam
        theta' = theta + P phi (y - phi^T theta) / (lam + phi^T P phi)

    without forming ``P``, so ``P'`` stays symmetric and, as long as every
    ``D > 0``, positive definite whatever the round-off.

    Parameters
    ----------
    U
        ``(n, n)`` unit upper triangular factor.
    D
        ``(n,)`` diagonal factor (all positive).
    theta
        ``(n,)`` current estimate.
    phi
        ``(n,)`` regressor.
    y
        Measured output.
    lam
        Forgetting factor in (0, 1].

    Returns
    -------
    U, D, theta
        New arrays; the inputs are not modified.

    Notes
    -----
    Bierman's algorithm with ``alpha_0 = lam``: ``f = U^T phi``, ``v = D f``;
    for ``j = 1..n``: ``alpha_j = alpha_{j-1} + f_j v_j``,
    ``D'_j = D_j alpha_{j-1} / (alpha_j lam)``, ``p_j = -f_j / alpha_{j-1}``,
    ``U'_ij = U_ij + b_i p_j`` and ``b_i <- b_i + U_ij v_j`` for ``i < j``,
    ``b_j = v_j``. At the end ``b = P phi`` and ``alpha_n = lam + phi^T P phi``,
    so the gain is ``K = b / alpha_n``.
    """
    n = D.shape[0]
    U_new = U.copy()
    D_new = D.copy()
    # f = U^T phi ;  v = D f
    f = U.T @ phi
    v = D * f
    b = np.zeros(n)
    alpha = lam
    for j in range(n):
        # alpha_j = alpha_{j-1} + f_j v_j
        alpha_next = alpha + f[j] * v[j]
        # D'_j = D_j alpha_{j-1} / (alpha_j lam)
        D_new[j] = D[j] * alpha / (alpha_next * lam)
        # U'_ij = U_ij + b_i p_j,  p_j = -f_j / alpha_{j-1};  then b_i += U_ij v_j   (i < j)
        col = U[:j, j]
        U_new[:j, j] = col - b[:j] * (f[j] / alpha)
        b[:j] += col * v[j]
        b[j] = v[j]
        alpha = alpha_next
    # theta' = theta + K e,  K = P phi / (lam + phi^T P phi)
    e = y - phi @ theta
    theta_new = theta + b * (e / alpha)
    return U_new, D_new, theta_new


def covariance_update(
    P: FloatArray,
    theta: FloatArray,
    phi: FloatArray,
    y: float,
    lam: float,
) -> tuple[FloatArray, FloatArray]:
    """One textbook covariance-form RLS step with forgetting factor ``lam``.

    The reference for :func:`ud_update`; it does not re-symmetrise ``P``, so
    on ill-conditioned data it can lose symmetry and positive definiteness.

    Parameters
    ----------
    P
        ``(n, n)`` covariance.
    theta
        ``(n,)`` current estimate.
    phi
        ``(n,)`` regressor.
    y
        Measured output.
    lam
        Forgetting factor in (0, 1].

    Returns
    -------
    P, theta
        New arrays; the inputs are not modified.
    """
    Pphi = P @ phi
    # K = P phi / (lam + phi^T P phi)
    K = Pphi / (lam + phi @ Pphi)
    # theta' = theta + K (y - phi^T theta)
    theta_new = theta + K * (y - phi @ theta)
    # P' = (P - K phi^T P) / lam
    P_new = (P - np.outer(K, Pphi)) / lam
    return P_new, theta_new


class RLSEstimator:
    """Stateful RLS in UD form with forgetting, dead zone and trouble checks (method §4).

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
    d_max
        An update that would make any element of ``D`` exceed this (covariance
        blow-up) is rejected.

    Notes
    -----
    A troubled update (non-finite data, non-finite result, ``D`` above
    ``d_max`` or not positive) is never applied: the previous state is kept,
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
        d_max: float = 1e12,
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
        self.d_max = check_float("d_max", d_max, low=0, low_open=True)
        self.reset()

    @property
    def n_params(self) -> int:
        """Number of estimated parameters."""
        return self._theta0.size

    def reset(self) -> None:
        """Return to the initial estimate and covariance, and zero every counter."""
        n = self._theta0.size
        self._theta = self._theta0.copy()
        self._U = np.eye(n)
        self._D = np.full(n, self.P0)
        self._prev: tuple[FloatArray, float] | None = None
        self.n_calls = 0
        self.n_updates = 0
        self.n_skipped_dead_zone = 0
        self.n_skipped_warmup = 0
        self.n_rejected = 0
        self.trouble: str | None = None

    def start(self, structure: ModelStructure) -> None:
        """Reset, and take the model structure whose regressor :meth:`observe` builds."""
        if structure.n_params != self.n_params:
            raise ValueError(
                f"estimator: must estimate the controller's {structure.n_params} parameters, "
                f"got {self.n_params}"
            )
        self.reset()
        self._structure = structure
        self._phi = np.empty(self.n_params)

    def observe(self, y: FloatArray, u: FloatArray, k: int) -> Update:
        """Take sample t from the loop's buffers (time t at index ``k``): build φ(t) and the
        dead-zone test's ``Δu = u(t−d−1) − u(t−d−2)`` and update; say what was done.

        Call :meth:`start` first.
        """
        s = self._structure
        phi = s.regressor(y, u, k, out=self._phi)
        return self.apply(phi, y[k], u[k - s.d - 1] - u[k - s.d - 2])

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
        y_val = float(y)
        du_val = float(du)
        self.n_calls += 1

        if self.incremental:
            prev = self._prev
            # Stored every call, so the difference is always of consecutive samples.
            self._prev = (phi_arr.copy(), y_val)
            if prev is None:
                self.n_skipped_warmup += 1
                return Update.WARM_UP
            with np.errstate(all="ignore"):
                phi_arr = phi_arr - prev[0]
                y_val = y_val - prev[1]

        if not (np.all(np.isfinite(phi_arr)) and np.isfinite(y_val) and np.isfinite(du_val)):
            return self._reject("non-finite data (phi, y or du)")

        if abs(du_val) < self.dead_zone:
            self.n_skipped_dead_zone += 1
            return Update.DEAD_ZONE

        with np.errstate(all="ignore"):
            U, D, theta = ud_update(self._U, self._D, self._theta, phi_arr, y_val, self.forgetting)
        if not (np.all(np.isfinite(U)) and np.all(np.isfinite(D)) and np.all(np.isfinite(theta))):
            return self._reject("non-finite result")
        d_hi = float(D.max())
        if d_hi > self.d_max:
            return self._reject(f"covariance blow-up: max D = {d_hi:.3g} > d_max = {self.d_max:g}")
        d_lo = float(D.min())
        if d_lo <= 0.0:
            return self._reject(f"covariance lost positive definiteness: min D = {d_lo:.3g}")

        self._U, self._D, self._theta = U, D, theta
        self.n_updates += 1
        return Update.APPLIED

    def _reject(self, reason: str) -> Update:
        """Count a rejected update and remember the first reason."""
        self.n_rejected += 1
        if self.trouble is None:
            self.trouble = f"update call {self.n_calls}: {reason}"
        return Update.REJECTED

    @property
    def theta(self) -> FloatArray:
        """Current estimate θ (a copy)."""
        return self._theta.copy()

    @property
    def U(self) -> FloatArray:
        """Unit upper triangular factor of P (a copy)."""
        return self._U.copy()

    @property
    def D(self) -> FloatArray:
        """Diagonal factor of P as a 1-D array (a copy)."""
        return self._D.copy()

    @property
    def P(self) -> FloatArray:
        """Covariance ``P = U diag(D) U^T``."""
        return (self._U * self._D) @ self._U.T
