"""The linear ARX model of the order selection: regressors, least-squares fit, free run.

    A(q^-1) y(t) = B(q^-1) u(t−d−1) + e(t),   θ = [a1 … a_nA, b0 … b_nB],

the layout of ``ModelStructure(nA, (nB,), d=d)`` that the GPC estimates on line.
:mod:`nlgpc.identification` scores each candidate order by the free-run error of its
fit on validation data (method §8, A15). Signals are 1-D arrays on a common time axis,
``u[t]`` held from t to t+1 and first seen in ``y[t+d+1]``; the plant is at rest
(y = u = 0) before t = 0.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nlgpc.validation import check_int

Array = NDArray[np.float64]

__all__ = ["arx_regressors", "fit_arx", "free_run"]


def _check_signal(name: str, x: ArrayLike) -> Array:
    arr = np.asarray(x, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"{name}: must be a 1-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite")
    return arr


def _check_orders(nA: int, nB: int, d: int) -> tuple[int, int, int]:
    return (
        check_int("nA", nA, minimum=0),
        check_int("nB", nB, minimum=0),
        check_int("d", d, minimum=0),
    )


def _max_lag(nA: int, nB: int, d: int) -> int:
    """Largest lag of the ARX regressor: ``y(t−nA)`` or ``u(t−d−1−nB)``."""
    return max(nA, d + 1 + nB)


def arx_regressors(y: ArrayLike, u: ArrayLike, nA: int, nB: int, d: int = 0) -> Array:
    """Regressor matrix of the ARX model, one row per sample ``t = L … N−1``.

    Row t is ``φ(t) = [−y(t−1) … −y(t−nA), u(t−d−1) … u(t−d−1−nB)]`` (method §4
    with one input power), ``L = max(nA, d + 1 + nB)`` the largest lag, so that
    ``y[L:] ≈ Φ θ``.
    """
    nA, nB, d = _check_orders(nA, nB, d)
    y = _check_signal("y", y)
    u = _check_signal("u", u)
    if u.size != y.size:
        raise ValueError(f"u: must have the length of y ({y.size}), got {u.size}")
    L = _max_lag(nA, nB, d)
    t = np.arange(L, y.size)
    cols = [-y[t - i] for i in range(1, nA + 1)]
    cols += [u[t - d - 1 - k] for k in range(nB + 1)]
    return np.column_stack(cols) if t.size else np.empty((0, nA + nB + 1))


def fit_arx(y: ArrayLike, u: ArrayLike, nA: int, nB: int, d: int = 0) -> Array:
    """Least-squares θ of the linear ARX model ``A y(t) = B u(t−d−1) + e(t)``.

    θ = [a1 … a_nA, b0 … b_nB], the layout of ``ModelStructure(nA, (nB,), d=d)``;
    no intercept (the GPC's CARIMA model has none; its integrator absorbs
    offsets in closed loop). The first ``max(nA, d + 1 + nB)`` samples only
    serve as lags.

    Parameters
    ----------
    y, u
        Output and input on a common time axis (module docstring).
    nA
        Number of ``a`` coefficients, ``>= 0``.
    nB
        Degree of ``B``, ``>= 0`` (``nB + 1`` coefficients).
    d
        Dead time beyond the one-sample hold delay, ``>= 0``.

    Returns
    -------
    ndarray
        θ of length ``nA + nB + 1``.
    """
    Phi = arx_regressors(y, u, nA, nB, d)
    n = Phi.shape[1]
    if Phi.shape[0] < n:
        raise ValueError(
            f"y: needs at least max lag + {n} = {_max_lag(nA, nB, d) + n} samples "
            f"for {n} parameters, got {len(np.asarray(y))}"
        )
    y_fit = np.asarray(y, dtype=float)[_max_lag(nA, nB, d) :]
    # θ = argmin ‖y − Φ θ‖²
    theta, *_ = np.linalg.lstsq(Phi, y_fit, rcond=None)
    return theta


def free_run(
    theta: ArrayLike, nA: int, nB: int, u: ArrayLike, y_init: ArrayLike, d: int = 0
) -> Array:
    """Simulate the fitted ARX model on ``u`` (not a one-step prediction).

    ``ŷ(t) = −Σ a_i ŷ(t−i) + Σ b_k u(t−d−1−k)`` for ``t ≥ L = max(nA, d+1+nB)``;
    ``ŷ(t) = y_init[t]`` for ``t < L``. Only the first ``L`` entries of
    ``y_init`` are read, so the measured ``y`` may be passed whole.

    Parameters
    ----------
    theta
        ``[a1 … a_nA, b0 … b_nB]``.
    nA, nB, d
        Orders and dead time as in :func:`fit_arx`.
    u
        Input sequence.
    y_init
        Outputs that start the simulation, at least ``L`` of them.

    Returns
    -------
    ndarray
        ``ŷ`` of the length of ``u``.
    """
    nA, nB, d = _check_orders(nA, nB, d)
    theta = _check_signal("theta", theta)
    if theta.size != nA + nB + 1:
        raise ValueError(f"theta: must have nA + nB + 1 = {nA + nB + 1} entries, got {theta.size}")
    u = _check_signal("u", u)
    y_init = _check_signal("y_init", y_init)
    L = _max_lag(nA, nB, d)
    if y_init.size < min(L, u.size):
        raise ValueError(f"y_init: needs the first {L} outputs, got {y_init.size}")
    a, b = theta[:nA], theta[nA:]
    yhat = np.empty(u.size)
    yhat[:L] = y_init[: min(L, u.size)]
    for t in range(L, u.size):
        past_y = yhat[t - nA : t][::-1] if nA else yhat[:0]
        past_u = u[t - d - 1 - nB : t - d][::-1]
        # A ŷ(t) = B u(t−d−1)
        yhat[t] = b @ past_u - a @ past_y
    return yhat
