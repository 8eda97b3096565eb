"""How large a steady-state offset the noise alone explains, and NLGPC's λ bias (method §13).

Both are closed forms of the plant's known model. They set the threshold under
which a measured offset counts as "no offset": the run status of every run
(:func:`nlgpc.metrics.run_status`) and the claim verdicts use the same numbers.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from nlgpc.polynomial import impulse_response, is_stable

NOISE_K = 3.0  # standard errors of a window mean that count as noise
OFFSET_FLOOR = 0.01  # offsets below this fraction of the setpoint span are always "no offset"
IMPULSE_SAMPLES = 5000  # length of 1/A's impulse response behind the variance sums


def offset_noise_threshold(
    A: ArrayLike, noise_var: float, window: int = 10, k: float = NOISE_K
) -> float:
    """``k`` standard errors of a ``window``-sample mean of the open-loop output noise ξ/A.

    With ``v = ξ/A`` and ξ white of variance σ², the mean of ``window``
    consecutive samples of v is ξ filtered by ``h = g * box/window`` (``g`` the
    impulse response of 1/A), whose variance is ``σ² Σ h_k²``. ``A`` must be
    stable: an unstable open loop has no stationary output noise (use
    :func:`offset_threshold`, which falls back to the white-noise bound).
    """
    g = impulse_response(A, IMPULSE_SAMPLES)
    h = np.convolve(g, np.ones(window) / window)
    return float(k * math.sqrt(noise_var * float(np.sum(h**2))))


def offset_threshold(
    A: ArrayLike, noise_var: float, span: float, window: int = 10, k: float = NOISE_K
) -> float:
    """The offset a run may keep and still count as tracking (method §13).

    The larger of :func:`offset_noise_threshold` and ``OFFSET_FLOOR · span``
    (``span``: the distance between the lowest and highest setpoint), so that a
    noise-free run is not flagged for round-off. For an unstable or marginal
    ``A`` the noise part is the white-noise bound ``k σ / √window`` (ξ enters
    y(t) with unit gain), a lower bound of the open-loop figure.
    """
    if is_stable(A):
        tau = offset_noise_threshold(A, noise_var, window, k)
    else:
        tau = k * math.sqrt(noise_var / window)
    return max(tau, OFFSET_FLOOR * abs(span))


def lambda_bias(A: ArrayLike, lam: float, N1: int, N2: int, d: int, w: float) -> float:
    """Steady-state error w − y of NLGPC with a perfect model and weight λ on x (Nu = 1).

    At a steady state (y_ss, x_ss = A(1) y_ss) with x held over the horizon
    (A4), ŷ(t+i) − y_ss = s_i (x − x_ss) with s_i = Σ_{k<i−d} g_k the step
    response of q^-(d+1)/A. Setting ∂J/∂x = 0 at x = x_ss in eq. 33 gives
    ``(w − y_ss) Σ s_i = λ x_ss``, so with κ = λ A(1) / Σ s_i::

        w − y_ss = w κ / (1 + κ)

    zero only for λ = 0: weighting x itself (not Δx) biases the steady state.
    """
    g = impulse_response(A, N2 + 1)
    s = sum(float(np.sum(g[: i - d])) for i in range(N1, N2 + 1))
    kappa = lam * float(np.sum(np.asarray(A, dtype=float))) / s
    return float(w * kappa / (1.0 + kappa))
