"""Multi-step output prediction: one CARIMA predictor and the parallel-model form.

Both controllers predict with the same CARIMA algebra (method §5, §8) for

    A Δy(t) = B Δv(t−d−1) + T ξ(t)

GPC with ``v = u`` and its ``B``; NLGPC with ``v = x`` (the pseudo-input) and
``B = 1``. With ``D = ΔA`` and the identities

    T     = E_i D + q^-i F_i                     (eq. 13; Clarke et al. 1987)
    E_i B = G_i T + q^-k Γ_i,   k = i − d        (Clarke et al. 1987, part II)

the i-step prediction splits into a forced part (future Δv) and a free part

    ŷ(t+i) = G_i Δv(t+i−d−1) + Γ_i Δv^f(t−1) + F_i y^f(t),   y^f = y/T, Δv^f = Δv/T.

This is the *finite-memory* form: it reads finite windows of y and v only.
:class:`ParallelModelPredictor` is the paper's eq. 23, a parallel model driven
by x plus the correction ``F_i c(t)``; for a fixed model both give the same
predictions (tested), and ambiguity A6 chooses which one runs in the adaptive
loop.

Arrays: predictions are for ``i = 1 … N2`` (row ``i − 1``), future inputs for
``t … t+N2−d−1`` (column ``m``); polynomials ascending in q^-1. The model's
polynomials and the signals may carry members on a trailing axis (``A`` of shape
``(nA + 1, S)``, windows ``(length, S)``): every matrix then has the members last
(``G`` is ``(N2, N2 − d, S)``) and every sum runs in a fixed order, so a member's
predictions do not depend on the other members. The closed loop rebuilds them
every sample from the current estimates.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nlgpc.polynomial import DELTA, diophantine_G_H, diophantine_series, dot, gpc_G_Gamma, polymul
from nlgpc.polynomial import series as power_series
from nlgpc.validation import as_poly, check_int

Array = NDArray[np.float64]


def toeplitz_response(h: Array, N2: int, d: int) -> Array:
    """Matrix of the forced response: row ``i−1``, column ``m`` holds ``h[i−d−1−m]``.

    ``h`` is an impulse response (x-form) or a step response (Δ-form) of
    length ``N2 − d`` (trailing axes: members); rows ``i <= d`` are zero (no input
    reaches them).
    """
    G = np.zeros((N2, N2 - d, *h.shape[1:]))
    for i in range(d + 1, N2 + 1):
        k = i - d
        G[i - 1, :k] = h[:k][::-1]
    return G


def matvec(M: Array, v: Array) -> Array:
    """``M @ v`` per member: ``(r, c, …)`` times ``(c, …)``, summed in ascending column."""
    out = M[:, 0] * v[0]
    for j in range(1, M.shape[1]):
        out = out + M[:, j] * v[j]
    return out


def _same(old: tuple[Array, ...], new: tuple[Array, ...]) -> bool:
    """The arrays are equal, shape and every entry."""
    return all(a.shape == b.shape and bool((a == b).all()) for a, b in zip(old, new, strict=True))


class CarimaPredictor:
    """Finite-memory i-step predictor of ``A Δy = B Δv(t−d−1) + T ξ`` for i = 1 … N2.

    Parameters
    ----------
    N2
        Largest prediction step.
    d
        Dead time beyond the hold delay.
    T
        Monic observer polynomial.
    memory
        When T ≠ 1: the window (samples) over which y and Δv are filtered by
        1/T, assuming the signal constant before it; ``None`` (default) filters
        the whole history the caller passes, which is exact when that history
        starts at rest. A window shorter than the decay of 1/T makes the
        predictions wrong, so set one only to bound the cost of long runs.

    Notes
    -----
    :meth:`set_model` runs the Diophantine recursion of eq. 13 once for all i
    (:func:`~nlgpc.polynomial.diophantine_series`). With T ≠ 1 Clarke's second
    identity is one short division per i.
    """

    def __init__(
        self, N2: int, d: int = 0, T: ArrayLike = (1.0,), *, memory: int | None = None
    ) -> None:
        self.N2 = check_int("N2", N2, minimum=1)
        self.d = check_int("d", d, minimum=0)
        self.T = as_poly("T", T, monic=True)
        self.memory = None if memory is None else check_int("memory", memory, minimum=1)
        self.plain = self.T.size == 1
        if not self.plain:
            from scipy.signal import lfilter_zi  # lazily: scipy.signal costs ~1.6 s to import

            self._zi = lfilter_zi([1.0], self.T)
        self._model: tuple[Array, ...] | None = None

    def set_model(self, A: Array, B: Array) -> None:
        """E_i, F_i (eq. 13), the step response and Γ_i for the model ``(A, B)``.

        ``A`` is ``(nA + 1,)`` or ``(nA + 1, S)``, ``B`` likewise (``(m, 1)`` broadcasts).
        The model of the previous call again (every update skipped) costs nothing.
        """
        if self._model is not None and _same(self._model, (A, B)):
            return
        self._model = (A.copy(), B.copy())
        N2, d, T = self.N2, self.d, self.T
        D = polymul(DELTA, A)
        self.E, self.Fm = diophantine_series(T, D, N2)
        # step response of B/A: first N2 − d coefficients of B/(ΔA)
        self.s = power_series(B, D, max(N2 - d, 1))
        self.G = toeplitz_response(self.s, N2, d)
        gam = [gpc_G_Gamma(self.E[:i], B, T, i - d)[1] for i in range(1, N2 + 1)]
        Gm = np.zeros((N2, max(g.shape[0] for g in gam), *gam[0].shape[1:]))
        for i, g in enumerate(gam):
            Gm[i, : g.shape[0]] = g
        self.Gm = Gm

    def _window(self, need: int, available: int) -> int:
        if self.plain:
            return need
        return available if self.memory is None else min(available, max(self.memory, need))

    def y_window(self, available: int) -> int:
        """Samples of y (ending at y(t)) to pass to :meth:`free_response`, of ``available``."""
        return self._window(self.Fm.shape[1], available)

    def dv_window(self, available: int) -> int:
        """Samples of Δv (ending at Δv(t−1)) to pass to :meth:`free_response`, of ``available``."""
        return self._window(self.Gm.shape[1], available)

    def _filter(self, seg: Array) -> Array:
        """1/T along time, the signal taken constant at ``seg[0]`` before the window."""
        from scipy.signal import lfilter

        zi = self._zi.reshape(-1, *(1,) * (seg.ndim - 1)) * seg[0]
        return lfilter([1.0], self.T, seg, axis=0, zi=zi)[0]

    def free_response(self, y_past: Array, dv_past: Array) -> Array:
        """Predictions with all future Δv = 0: ``Γ_i Δv^f(t−1) + F_i y^f(t)``, i = 1 … N2.

        Parameters
        ----------
        y_past
            ``[…, y(t−1), y(t)]``, the :meth:`y_window` latest samples (time on axis 0).
        dv_past
            ``[…, Δv(t−2), Δv(t−1)]``, the :meth:`dv_window` latest samples.
        """
        if not self.plain:
            y_past = self._filter(y_past)
            dv_past = self._filter(dv_past)
        nf, ng = self.Fm.shape[1], self.Gm.shape[1]
        return matvec(self.Fm, y_past[::-1][:nf]) + matvec(self.Gm, dv_past[::-1][:ng])


class ParallelModelPredictor:
    """Eq. 23 of Katende & Jutan (1996): parallel model in x plus disturbance correction.

        ŷ(t+i) = G'_i x(t+i−d−1) + H_i x̄(t−1) + F_i c(t)
        x̄ = x/A,   ŷ_m(t) = x̄(t−d−1),   c(t) = (y(t) − ŷ_m(t)) / T   (eq. 20, 28, 29)

    The model state x̄ and the correction c are recursive (infinite memory);
    when A changes, the recursion continues with the new A.

    Parameters
    ----------
    N2, d, T
        As for :class:`CarimaPredictor`.
    x0
        The input at rest before t = 0 (the parallel model starts at its steady state).
    y0
        The output at rest before t = 0.
    """

    def __init__(
        self, N2: int, d: int = 0, T: ArrayLike = (1.0,), *, x0: float = 0.0, y0: float = 0.0
    ) -> None:
        self.N2 = check_int("N2", N2, minimum=1)
        self.d = check_int("d", d, minimum=0)
        self.T = as_poly("T", T, monic=True)
        self._x0: float | Array = float(x0)
        self._y0 = float(y0)
        self.started = False
        self._model: tuple[Array, ...] | None = None

    def set_model(self, A: Array) -> None:
        """G'_i, H_i (eq. 21) and F_i (eq. 13) for the model's ``A`` (``(nA + 1[, S])``).

        The ``A`` of the previous call again costs nothing.
        """
        if self._model is not None and _same(self._model, (A,)):
            return
        self._model = (A.copy(),)
        N2, d = self.N2, self.d
        self.A = A
        _, self.Fm = diophantine_series(self.T, polymul(DELTA, A), N2)
        nH = max(A.shape[0] - 1, 1)
        self.Hm = np.zeros((N2, nH, *A.shape[1:]))
        for i in range(d + 1, N2 + 1):
            H = diophantine_G_H(A, i, d)[1]
            self.Hm[i - 1, : H.shape[0]] = H
        one = np.ones((1, *(1,) * (A.ndim - 1)))
        self.g = power_series(one, A, max(N2 - d, 1))  # impulse response of 1/A (G'_i)
        self.G = toeplitz_response(self.g, N2, d)
        if not self.started:
            self.start()

    def start(self, x0: float | Array | None = None, y0: float | None = None) -> None:
        """Put the model at rest: x̄ = x0/A(1), c absorbs y0 − x̄ (after :meth:`set_model`).

        ``None`` keeps the value given to the constructor (``x0`` may be one per
        member). :meth:`set_model` calls it on first use.
        """
        if x0 is not None:
            self._x0 = x0
        if y0 is not None:
            self._y0 = float(y0)
        A, T = self.A, self.T
        depth = max(self.Hm.shape[1], self.d + 1, A.shape[0]) + 1
        a1 = A.sum(axis=0)
        x0 = np.asarray(self._x0, dtype=float)
        with np.errstate(all="ignore"):
            xbar0 = np.where(a1 != 0, x0 / np.where(a1 != 0, a1, 1.0), 0.0)
        self.xbar = np.repeat(xbar0[None], depth, axis=0)  # [x̄(t−1), x̄(t−2), …]
        # at rest the model output equals y0 exactly only for a consistent x0; c absorbs the rest
        c_rest = (self._y0 - xbar0) / float(T.sum())
        self.c = np.repeat(c_rest[None], max(self.Fm.shape[1], T.size), axis=0)  # [c(t), …]
        self.started = True

    def observe(self, x_prev: float | Array, y_now: float | Array) -> None:
        """Advance to time t given the realised x(t−1) and the measured y(t)."""
        A, T = self.A, self.T
        nA = A.shape[0] - 1
        xb = self.xbar
        new = x_prev - dot(A[1:], xb[:nA]) if nA else np.array(x_prev, dtype=float)
        xb[1:] = xb[:-1].copy()
        xb[0] = new  # x̄(t−1)
        ym = xb[self.d]  # ŷ_m(t) = x̄(t−d−1)
        c = self.c
        nT = T.size - 1
        c_new = (y_now - ym) - (dot(T[1:], c[:nT]) if nT else 0.0)
        c[1:] = c[:-1].copy()
        c[0] = c_new

    def free_response(self) -> Array:
        """Predictions with all future x = 0: ``H_i x̄(t−1) + F_i c(t)``, i = 1 … N2.

        Rows ``i <= d`` have no forced part; their prediction is the parallel
        model's own x̄(t+i−d−1), a past value, plus the correction.
        """
        nH, nF = self.Hm.shape[1], self.Fm.shape[1]
        f = matvec(self.Hm, self.xbar[:nH]) + matvec(self.Fm, self.c[:nF])
        for i in range(1, min(self.d, self.N2) + 1):
            f[i - 1] = self.xbar[self.d - i] + dot(self.Fm[i - 1], self.c[:nF])
        return f
