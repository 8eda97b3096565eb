"""Polynomials in the backward shift q^-1 and the Diophantine identities.

A polynomial ``P(q^-1) = p0 + p1 q^-1 + ... + pn q^-n`` is the float array
``[p0, p1, ..., pn]`` (ascending powers of q^-1), as everywhere in `nlgpc`.
Every identity here is solved by polynomial long division in ascending powers,
which is the recursion of Clarke et al. (1987): the quotient's first k
coefficients are the first k coefficients of the power series of ``N / D``.

The evaluation helpers :func:`dot`, :func:`horner` and :func:`derivative` (the one copy
of each, used by the estimator, the predictor, the controllers and the x → u step) come
first. Coefficients run along axis 0; any trailing axes are the members of a batch
(method §9: S closed loops at once), so one call solves an identity for every
member. Sums run in a fixed order, so a member's numbers do not depend on the
others.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nlgpc.validation import as_poly

Poly = NDArray[np.float64]

DELTA: Poly = np.array([1.0, -1.0])
"""The difference operator Δ = 1 − q^-1."""
_ONE: Poly = np.ones(1)


def dot(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``Σ_j a_j b_j`` along axis 0, summed in ascending j (per member: trailing axes
    broadcast), so a member's number does not depend on the other members."""
    acc = a[0] * b[0]
    for j in range(1, a.shape[0]):
        acc = acc + a[j] * b[j]
    return acc


def horner(c: NDArray[np.float64], u: ArrayLike) -> NDArray[np.float64]:
    """``Σ_j c_j u^j`` by Horner's scheme, ``c_n`` first (as ``numpy.polynomial.polyval``).

    ``c`` holds the ascending coefficients along axis 0 (a polynomial in u, not in q^-1),
    one column per member; ``u`` a number or an array that broadcasts against ``c[j]``.
    """
    acc = np.zeros_like(u)
    for j in range(c.shape[0] - 1, -1, -1):
        acc = acc * u + c[j]
    return acc


def derivative(c: NDArray[np.float64]) -> NDArray[np.float64]:
    """Coefficients ``j c_j`` of dc/du per member of ``c`` ``(n + 1, S)`` (``polyder``):
    ``(n, S)``."""
    return c[1:] * np.arange(1, c.shape[0])[:, None]


def polymul(a: ArrayLike, b: ArrayLike) -> Poly:
    """Product of two polynomials in q^-1 (a convolution of their coefficients).

    Coefficients run along axis 0; trailing axes (members of a batch) broadcast.
    The sum of each coefficient runs over ascending powers of ``a``, so a member's
    numbers do not depend on the other members.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    na, nb = a.shape[0], b.shape[0]
    out = np.zeros((na + nb - 1, *_trailing(a, b)))
    if nb < na:  # loop over the shorter one, last first: the same sums in the same order
        for j in range(nb - 1, -1, -1):
            out[j : j + na] += a * b[j]
        return out
    for i in range(na):
        out[i : i + nb] += a[i] * b
    return out


def _trailing(a: Poly, b: Poly) -> tuple[int, ...]:
    """The broadcast shape of the two polynomials' trailing (member) axes."""
    if a.shape[1:] == b.shape[1:]:
        return a.shape[1:]
    return np.broadcast_shapes(a.shape[1:], b.shape[1:])


def series(num: ArrayLike, den: ArrayLike, k: int) -> Poly:
    """First ``k`` coefficients of the power series of ``num / den`` in q^-1.

    ``den`` must be monic. For ``num = 1`` this is the impulse response of
    ``1 / den``; for ``num = B`` and ``den = ΔA`` it is the step response of
    ``B / A``. Coefficients run along axis 0, trailing axes broadcast.

    Hand-written rather than :func:`scipy.signal.lfilter`: the members of a
    batch each have their own
    ``den`` along the trailing axes, which lfilter's one-dimensional ``a`` cannot
    take, and lfilter sums the recurrence in another order, so even for one
    member its last bits differ (``B = [1, 0.5]``, ``den = ΔA``, ``A = [1, −1.5,
    0.7]``: from the 12th coefficient on, by 2e-14), while a member of a batch
    must be its single run bit for bit (tests/nlgpc/test_polynomial.py).
    """
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    out = np.zeros((k, *_trailing(num, den)))
    for j in range(k):
        # q_j = n_j − Σ_{m=1..min(j, nD)} d_m q_{j−m}, summed in ascending m
        if j < num.shape[0]:
            out[j] += num[j]
        for m in range(1, min(j, den.shape[0] - 1) + 1):
            out[j] -= den[m] * out[j - m]
    return out


def divide(num: ArrayLike, den: ArrayLike, k: int) -> tuple[Poly, Poly]:
    """Long division in ascending powers: ``num = Q·den + q^-k·R``.

    Parameters
    ----------
    num, den
        Polynomials in q^-1 (coefficients along axis 0, trailing axes broadcast);
        ``den`` monic.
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
    rem = np.zeros((max(num.shape[0], den.shape[0] + k), *q.shape[1:]))
    rem[: num.shape[0]] = num
    if k > 0:
        prod = polymul(q, den)
        rem[: prod.shape[0]] -= prod
    r_len = max(num.shape[0] - k, den.shape[0] - 1, 1)
    return q, rem[k : k + r_len].copy()


def diophantine_series(T: ArrayLike, D: ArrayLike, N2: int) -> tuple[Poly, Poly]:
    """Eq. 13 for every step at once: ``T = E_i·D + q^-i·F_i``, ``i = 1 … N2``.

    Clarke's recursion (Clarke et al. 1987): ``F_0 = T``; ``e_i`` is the leading
    coefficient of ``F_{i−1}``, and ``F_i`` is ``F_{i−1} − e_i D`` shifted by one
    power, so ``E_i`` is ``E_{i−1}`` with one more coefficient.

    Parameters
    ----------
    T
        Monic observer polynomial (1-D).
    D
        Monic ``ΔA``, coefficients along axis 0 (trailing axes: members).
    N2
        Largest step.

    Returns
    -------
    E, F
        ``E[:i]`` are the coefficients of ``E_i`` (``(N2, …)``); ``F[i − 1]`` those
        of ``F_i``, padded with zeros to a common width ``max(nT, nD − 1)``
        (``(N2, width, …)``).
    """
    T = np.asarray(T, dtype=float)
    D = np.asarray(D, dtype=float)
    nD = D.shape[0]
    width = max(T.size - 1, nD - 1)
    F = np.zeros((width + 1, *D.shape[1:]))
    F[: T.size] = T.reshape(T.size, *(1,) * (D.ndim - 1))
    E = np.zeros((N2, *D.shape[1:]))
    Fm = np.zeros((N2, width, *D.shape[1:]))
    for i in range(N2):
        e = F[0].copy()
        E[i] = e
        F[:nD] -= e * D
        F[:-1] = F[1:]
        F[-1] = 0.0
        Fm[i] = F[:width]
    return E, Fm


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
        ``deg E_i = i − 1``, ``deg F_i = max(nT − i, nA)``
        (by :func:`diophantine_series`).
    """
    T = as_poly("T", T, monic=True)
    A = as_poly("A", A, monic=True)
    E, F = diophantine_series(T, polymul(DELTA, A), i)
    return E, F[i - 1, : max(T.size - i, A.size)].copy()


def diophantine_G_H(A: ArrayLike, i: int, d: int = 0) -> tuple[Poly, Poly]:
    """Solve eq. 21 of Katende & Jutan (1996): ``1 = G'_i·A + q^-(i−d)·H_i``.

    ``G'_i`` (degree ``i − d − 1``) holds the impulse response ``g_0 = 1, g_1,
    ...`` of ``1/A``; ``H_i`` has degree ``nA − 1``. ``A`` may carry members on
    its trailing axes (then it is not checked).

    Parameters
    ----------
    A
        Monic plant denominator.
    i
        Prediction step, ``i >= d + 1``.
    d
        Dead time beyond the sample-and-hold delay.
    """
    A = as_poly("A", A, monic=True) if np.ndim(A) <= 1 else np.asarray(A, dtype=float)
    k = i - d
    if k < 1:
        raise ValueError(f"i: must be >= d + 1 = {d + 1}, got {i}")
    G, H = divide(_ONE.reshape(1, *(1,) * (A.ndim - 1)), A, k)
    return G, H[: max(A.shape[0] - 1, 1)]


def gpc_G_Gamma(E: ArrayLike, B: ArrayLike, T: ArrayLike, k: int) -> tuple[Poly, Poly]:
    """Clarke's second identity: ``E_i·B = G_i·T + q^-k·Γ_i`` (Clarke et al. 1987, part II).

    It separates the future input increments (``G_i``, ``k`` coefficients, the
    step response of ``B/A``) from the past ones filtered by ``1/T`` (``Γ_i``).
    For ``k <= 0`` (a prediction step within the dead time) every term is past:
    ``G_i`` is empty and ``Γ_i = q^-(−k)·E_i·B``. ``E`` and ``B`` may carry
    members on their trailing axes; ``T`` is 1-D.
    """
    EB = polymul(E, B)
    if k <= 0:
        return np.zeros((0, *EB.shape[1:])), np.concatenate([np.zeros((-k, *EB.shape[1:])), EB])
    T = np.asarray(T, dtype=float)
    if T.size > 1:
        return divide(EB, T.reshape(T.size, *(1,) * (EB.ndim - 1)), k)
    # T = 1: no division; G_i is the first k coefficients of E_i·B and Γ_i the rest
    n = EB.shape[0]
    G = EB[:k] if n >= k else np.concatenate([EB, np.zeros((k - n, *EB.shape[1:]))])
    Gam = EB[k:] if n > k else np.zeros((1, *EB.shape[1:]))
    return G, Gam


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

    The same numbers as :func:`series` ``([1], A, n)``. Computed by the transposed
    direct form II recursion of :func:`scipy.signal.lfilter` (``z_i ← z_{i+1} − a_{i+1}
    g_k``, ``g_{k+1} = z_0``), operation for operation, so the result is lfilter's bit
    for bit (tests/nlgpc/test_polynomial.py) without importing scipy.signal (~1.6 s), which
    every run would otherwise pay for its offset threshold: 5000 samples of a
    second-order A cost about 3 ms.
    """
    a = as_poly("A", A, monic=True)
    if not is_stable(a):
        raise ValueError(f"A: must be stable (roots inside the unit circle), got {a.tolist()}")
    g = np.zeros(n)
    if n == 0:
        return g
    g[0] = 1.0
    coef = [float(c) for c in a[1:]]
    p = len(coef)
    if p == 0:
        return g
    z = [0.0] * p
    y = 1.0
    for k in range(1, n):
        for i in range(p - 1):
            z[i] = z[i + 1] - coef[i] * y
        z[p - 1] = -coef[p - 1] * y
        y = z[0]
        g[k] = y
    return g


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
    from scipy.signal import lfilter

    return np.cumsum(lfilter(b, a, imp))
