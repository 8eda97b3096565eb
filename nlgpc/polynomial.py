"""Polynomials in the backward shift q^-1 and the Diophantine identities.

A polynomial ``P(q^-1) = p0 + p1 q^-1 + ... + pn q^-n`` is the float array
``[p0, p1, ..., pn]`` (ascending powers of q^-1), as everywhere in `nlgpc`.
Every identity here is solved by polynomial long division in ascending powers,
which is the recursion of Clarke et al. (1987): the quotient's first k
coefficients are the first k coefficients of the power series of ``N / D``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.signal import lfilter

from nlgpc.validation import as_poly

Poly = NDArray[np.float64]

DELTA: Poly = np.array([1.0, -1.0])
"""The difference operator Δ = 1 − q^-1."""


def polymul(a: ArrayLike, b: ArrayLike) -> Poly:
    """Product of two polynomials in q^-1 (a convolution of their coefficients)."""
    return np.convolve(np.asarray(a, dtype=float), np.asarray(b, dtype=float))


def series(num: ArrayLike, den: ArrayLike, k: int) -> Poly:
    """First ``k`` coefficients of the power series of ``num / den`` in q^-1.

    ``den`` must be monic. For ``num = 1`` this is the impulse response of
    ``1 / den``; for ``num = B`` and ``den = ΔA`` it is the step response of
    ``B / A``.
    """
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    out = np.zeros(k)
    for j in range(k):
        # q_j = n_j − Σ_{m=1..min(j, nD)} d_m q_{j−m}
        m = min(j, den.size - 1)
        acc = num[j] if j < num.size else 0.0
        if m > 0:
            acc -= den[1 : m + 1] @ out[j - m : j][::-1]
        out[j] = acc
    return out


def divide(num: ArrayLike, den: ArrayLike, k: int) -> tuple[Poly, Poly]:
    """Long division in ascending powers: ``num = Q·den + q^-k·R``.

    Parameters
    ----------
    num, den
        Polynomials in q^-1; ``den`` monic.
    k
        Number of quotient coefficients (k >= 0).

    Returns
    -------
    Q, R
        ``Q`` has degree k − 1 (``k`` coefficients), ``R`` degree
        ``max(deg num − k, deg den − 1)``.
    """
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    q = series(num, den, k)
    width = max(num.size, den.size + k)
    rem = np.zeros(width)
    rem[: num.size] = num
    prod = np.convolve(q, den) if k > 0 else np.zeros(0)
    rem[: prod.size] -= prod
    r_len = max(num.size - k, den.size - 1, 1)
    return q, rem[k : k + r_len].copy()


def diophantine_E_F(T: ArrayLike, A: ArrayLike, i: int) -> tuple[Poly, Poly]:
    """Solve eq. 13 of Katende & Jutan (1996): ``T = E_i·ΔA + q^-i·F_i``.

    Parameters
    ----------
    T
        Monic observer polynomial.
    A
        Monic plant denominator; ``D = ΔA``.
    i
        Prediction step, ``i >= 1``.

    Returns
    -------
    E_i, F_i
        ``deg E_i = i − 1``, ``deg F_i = max(nT − i, nA)``.
    """
    T = as_poly("T", T, monic=True)
    D = polymul(DELTA, as_poly("A", A, monic=True))
    return divide(T, D, i)


def diophantine_G_H(A: ArrayLike, i: int, d: int = 0) -> tuple[Poly, Poly]:
    """Solve eq. 21 of Katende & Jutan (1996): ``1 = G'_i·A + q^-(i−d)·H_i``.

    ``G'_i`` (degree ``i − d − 1``) holds the impulse response ``g_0 = 1, g_1,
    ...`` of ``1/A``; ``H_i`` has degree ``nA − 1``.

    Parameters
    ----------
    A
        Monic plant denominator.
    i
        Prediction step, ``i >= d + 1``.
    d
        Dead time beyond the sample-and-hold delay.
    """
    A = as_poly("A", A, monic=True)
    k = i - d
    if k < 1:
        raise ValueError(f"i: must be >= d + 1 = {d + 1}, got {i}")
    G, H = divide([1.0], A, k)
    return G, H[: max(A.size - 1, 1)]


def gpc_G_Gamma(E: ArrayLike, B: ArrayLike, T: ArrayLike, k: int) -> tuple[Poly, Poly]:
    """Clarke's second identity: ``E_i·B = G_i·T + q^-k·Γ_i`` (Clarke et al. 1987, part II).

    It separates the future input increments (``G_i``, ``k`` coefficients, the
    step response of ``B/A``) from the past ones filtered by ``1/T`` (``Γ_i``).
    For ``k <= 0`` (a prediction step within the dead time) every term is past:
    ``G_i`` is empty and ``Γ_i = q^-(−k)·E_i·B``.
    """
    EB = polymul(E, B)
    if k <= 0:
        return np.zeros(0), np.concatenate([np.zeros(-k), EB])
    return divide(EB, T, k)


def is_stable(A: ArrayLike) -> bool:
    """All roots of ``A(z)`` (``A`` monic in q^-1) strictly inside the unit circle.

    The one stability test of the package: the plant's ``A`` for the noise
    threshold, the observer ``T``, the identified models of the order selection.
    A constant (degree 0) is stable.
    """
    a = np.asarray(A, dtype=float)
    if a.size <= 1:
        return True
    return bool(np.max(np.abs(np.roots(a))) < 1.0)


def impulse_response(A: ArrayLike, n: int) -> Poly:
    """The first ``n`` coefficients ``g_0 = 1, g_1, …`` of ``1/A`` (``A`` monic, stable).

    The same numbers as :func:`series` ``([1], A, n)``, computed by a linear filter
    so that long responses (thousands of samples) cost microseconds.
    """
    a = as_poly("A", A, monic=True)
    if not is_stable(a):
        raise ValueError(f"A: must be stable (roots inside the unit circle), got {a.tolist()}")
    imp = np.zeros(n)
    if n:
        imp[0] = 1.0
    return lfilter([1.0], a, imp)


def step_response(B: ArrayLike, A: ArrayLike, n: int, d: int = 0) -> Poly:
    """The first ``n`` samples ``s_0, s_1, …`` of the unit step response of ``q^-(d+1)·B/A``.

    ``s_k = Σ_{j<=k} h_j`` with ``h`` the impulse response of ``q^-(d+1)·B/A``; the
    sample-and-hold delay makes ``s_0 = … = s_d = 0``.
    """
    a = as_poly("A", A, monic=True)
    b = np.concatenate([np.zeros(d + 1), np.asarray(B, dtype=float)])
    imp = np.zeros(n)
    if n:
        imp[0] = 1.0
    return np.cumsum(lfilter(b, a, imp))
