"""Real polynomials in u for many members at once: evaluation, roots and Newton polish.

The x → u step (method §7) solves a polynomial per member of a batch. A
polynomial here is the array of its ascending coefficients ``[c0 … cn]`` along
axis 0, one column per member (``(n + 1, S)``). Sums run in a fixed order, so a
member's numbers do not depend on the other members.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nlgpc.polynomial import derivative, horner

Array = NDArray[np.float64]


def companion_roots(c: Array) -> Array:
    """Roots of each member's polynomial ``c`` ``(n+1, S)`` (``c[n] != 0``), ``(S, n)``.

    ``numpy.polynomial.polynomial.polyroots`` for a stack: the same companion
    matrices, eigenvalues of each, sorted the same way. A member with non-finite
    coefficients gets NaN roots.
    """
    n = c.shape[0] - 1
    S = c.shape[1]
    if n == 1:
        return (-c[0] / c[1])[:, None].astype(complex)
    mat = np.zeros((S, n, n))
    mat[:, np.arange(1, n), np.arange(n - 1)] = 1.0
    mat[:, :, -1] -= (c[:-1] / c[-1]).T
    ok = np.isfinite(mat).all(axis=(1, 2))
    r = np.full((S, n), np.nan, dtype=complex)
    if ok.any():
        ev = np.linalg.eigvals(mat[ok])
        ev.sort(axis=1)
        r[ok] = ev
    return r


def polish(p: Array, u: Array, a: Array, b: Array, steps: int = 8) -> Array:
    """Refine roots ``u`` of ``p`` by Newton steps kept in ``[a, b]``, each taken only when
    it reduces ``|p(u)|``.

    The eigenvalue roots lose accuracy when the leading coefficient is tiny (a
    nearly linear model, e.g. an estimated b_02 near zero): the small root then
    carries an absolute error of about eps·|c1/c_n|, which a few Newton steps
    remove; the closed-form root of a quadratic is refined the same way.
    """
    dp = derivative(p)
    pu = horner(p, u)
    live = pu != 0.0  # the members still being refined
    idx = None  # None: the working arrays are every member's; else the members ``idx``
    out = u
    for _ in range(steps):
        if not live.any():
            break
        if 4 * live.sum() < live.size:  # few left: go on with those only
            if idx is None:
                out = u.copy()
            else:
                out[idx] = u
            sel = np.flatnonzero(live)
            idx = sel if idx is None else idx[sel]
            p, dp, u, pu, a, b = p[:, sel], dp[:, sel], u[sel], pu[sel], a[sel], b[sel]
            live = np.ones(sel.size, dtype=bool)
        du = horner(dp, u)
        v = np.minimum(np.maximum(u - pu / du, a), b)
        pv = horner(p, v)
        # a step is taken when it reduces |p(u)| (a non-finite du cannot: then v = u or NaN)
        taken = live & (du != 0.0) & (np.abs(pv) < np.abs(pu))
        u = np.where(taken, v, u)
        pu = np.where(taken, pv, pu)
        live = taken & (pv != 0.0)  # an exact root ends the refinement
    if idx is None:
        return u
    out[idx] = u
    return out


def real_in(r: Array, lo: Array, hi: Array, rel: float) -> NDArray[np.bool_]:
    """Which roots ``r`` ``(S, n)`` are real (|imag| <= rel·(1 + |real|)) and in ``[lo, hi]``."""
    rr = r.real
    return (np.abs(r.imag) <= rel * (1 + np.abs(rr))) & (rr >= lo) & (rr <= hi)
