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
``t … t+N2−d−1`` (column ``m``); polynomials ascending in q^-1.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.signal import lfilter, lfilter_zi

from nlgpc.polynomial import DELTA, divide, gpc_G_Gamma, polymul, series
from nlgpc.validation import as_poly, check_choice, check_int

Array = NDArray[np.float64]

FUTURE_MODES = ("held", "zero")


def toeplitz_response(h: Array, N2: int, d: int) -> Array:
    """Matrix of the forced response: row ``i−1``, column ``m`` holds ``h[i−d−1−m]``.

    ``h`` is an impulse response (x-form) or a step response (Δ-form) of
    length ``N2 − d``; rows ``i <= d`` are zero (no input reaches them).
    """
    ncols = N2 - d
    G = np.zeros((N2, ncols))
    for i in range(d + 1, N2 + 1):
        k = i - d
        G[i - 1, :k] = h[:k][::-1]
    return G


def future_input_map(N2: int, d: int, Nu: int, mode: str = "held") -> Array:
    """Map the Nu decisions to the ``N2 − d`` future inputs (ambiguity A4).

    ``held``: inputs beyond the control horizon stay at the last decision (for
    a Δ decision this is the standard GPC assumption Δv = 0); ``zero``: they are 0.
    """
    check_choice("future_x", mode, FUTURE_MODES)
    n = N2 - d
    S = np.zeros((n, Nu))
    S[np.arange(min(Nu, n)), np.arange(min(Nu, n))] = 1.0
    if mode == "held" and n > Nu:
        S[Nu:, Nu - 1] = 1.0
    return S


def _filter_window(T: Array, seg: Array) -> Array:
    """Filter ``seg`` by 1/T assuming the signal was constant at ``seg[0]`` before it."""
    zi = lfilter_zi([1.0], T) * seg[0]
    return lfilter([1.0], T, seg, zi=zi)[0]


def _tail(EB: Array, k: int) -> Array:
    """Γ_i for T = 1: ``E_i B = G_i + q^-k Γ_i`` (``k <= 0``: all of E_i B, delayed)."""
    if k <= 0:
        return np.concatenate([np.zeros(-k), EB])
    return EB[k:]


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
    (E_i is E_{i−1} with one more coefficient, F_i follows from F_{i−1}), and a
    model equal to the previous one costs nothing. With T ≠ 1 Clarke's second
    identity is still one short division per i.
    """

    def __init__(
        self, N2: int, d: int = 0, T: ArrayLike = (1.0,), *, memory: int | None = None
    ) -> None:
        self.N2 = check_int("N2", N2, minimum=1)
        self.d = check_int("d", d, minimum=0)
        self.T = as_poly("T", T, monic=True)
        self.memory = None if memory is None else check_int("memory", memory, minimum=1)
        self.plain = self.T.size == 1

    def set_model(self, A: Array, B: Array) -> None:
        """Recompute E_i, F_i, G_i, Γ_i for a new model ``(A, B)`` (eq. 13, Clarke's identity).

        A model equal to the previous one (an update skipped by the dead zone) costs
        nothing.
        """
        key = (A.tobytes(), B.tobytes())
        if key == getattr(self, "_key", None):
            return
        self._key = key
        self.version = getattr(self, "version", -1) + 1  # bumped on every new model
        N2, d, T = self.N2, self.d, self.T
        D = polymul(DELTA, A)
        nF = max(T.size - 1, D.size - 1)  # number of F_i coefficients
        # recursion: F_0 = T, e_i = F_{i-1}[0], F_i = (F_{i-1} − e_i D) shifted by one
        F = np.zeros(nF + 1)
        F[: T.size] = T
        E = np.zeros(N2)
        Fm = np.zeros((N2, nF))
        for i in range(1, N2 + 1):
            e = F[0]
            E[i - 1] = e
            F[: D.size] -= e * D
            F[:-1] = F[1:]
            F[-1] = 0.0
            Fm[i - 1] = F[:nF]
        self.E, self.Fm = E, Fm
        # step response of B/A: first N2 − d coefficients of B/(ΔA)
        self.s = series(B, D, max(N2 - d, 1))
        self.G = toeplitz_response(self.s, N2, d)
        if self.plain:
            # T = 1: Γ_i is the tail of E_i·B beyond its first k = i − d coefficients
            gam = [_tail(np.convolve(E[:i], B), i - d) for i in range(1, N2 + 1)]
        else:
            gam = [gpc_G_Gamma(E[:i], B, T, i - d)[1] for i in range(1, N2 + 1)]
        width = max(1, max(g.size for g in gam))
        self.Gm = np.zeros((N2, width))
        for i, g in enumerate(gam):
            self.Gm[i, : g.size] = g

    def y_window(self, available: int) -> int:
        """Samples of y (ending at y(t)) to pass to :meth:`free_response`, of ``available``."""
        need = self.Fm.shape[1]
        if self.plain:
            return need
        return available if self.memory is None else min(available, max(self.memory, need))

    def dv_window(self, available: int) -> int:
        """Samples of Δv (ending at Δv(t−1)) to pass to :meth:`free_response`, of ``available``."""
        need = self.Gm.shape[1]
        if self.plain:
            return need
        return available if self.memory is None else min(available, max(self.memory, need))

    def free_response(self, y_past: Array, dv_past: Array) -> Array:
        """Predictions with all future Δv = 0: ``Γ_i Δv^f(t−1) + F_i y^f(t)``, i = 1 … N2.

        Parameters
        ----------
        y_past
            ``[…, y(t−1), y(t)]``, the :meth:`y_window` latest samples.
        dv_past
            ``[…, Δv(t−2), Δv(t−1)]``, the :meth:`dv_window` latest samples.
        """
        if not self.plain:
            y_past = _filter_window(self.T, y_past)
            dv_past = _filter_window(self.T, dv_past)
        nf, ng = self.Fm.shape[1], self.Gm.shape[1]
        return self.Fm @ y_past[-1 : -nf - 1 : -1] + self.Gm @ dv_past[-1 : -ng - 1 : -1]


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
        self._x0, self._y0 = float(x0), float(y0)
        self._started = False

    def set_model(self, A: Array) -> None:
        """Recompute G'_i, H_i (eq. 21) and F_i (eq. 13) for a new A (a repeated A is free)."""
        key = A.tobytes()
        if key == getattr(self, "_key", None):
            return
        self._key = key
        self.version = getattr(self, "version", -1) + 1
        N2, d = self.N2, self.d
        self.A = A
        D = polymul(DELTA, A)
        nF = max(self.T.size - 1, D.size - 1)
        self.Fm = np.zeros((N2, nF))
        for i in range(1, N2 + 1):
            F = divide(self.T, D, i)[1]
            self.Fm[i - 1, : F.size] = F
        nH = max(A.size - 1, 1)
        self.Hm = np.zeros((N2, nH))
        for i in range(d + 1, N2 + 1):
            H = divide([1.0], A, i - d)[1][:nH]
            self.Hm[i - 1, : H.size] = H
        self.g = series([1.0], A, max(N2 - d, 1))  # impulse response of 1/A (G'_i)
        self.G = toeplitz_response(self.g, N2, d)
        if not self._started:
            self.start()

    def start(self, x0: float | None = None, y0: float | None = None) -> None:
        """Put the model at rest: x̄ = x0/A(1), c absorbs y0 − x̄ (after :meth:`set_model`).

        ``None`` keeps the value given to the constructor. :meth:`set_model` calls it
        on first use.
        """
        if x0 is not None:
            self._x0 = float(x0)
        if y0 is not None:
            self._y0 = float(y0)
        depth = max(self.Hm.shape[1], self.d + 1, self.A.size) + 1
        a1 = float(self.A.sum())
        xbar0 = self._x0 / a1 if a1 != 0 else 0.0
        self.xbar = np.full(depth, xbar0)  # [x̄(t−1), x̄(t−2), …]
        # at rest the model output equals y0 exactly only for a consistent x0; c absorbs the rest
        self.c = np.full(max(self.Fm.shape[1], self.T.size), 0.0)  # [c(t), c(t−1), …]
        c_rest = (self._y0 - xbar0) / float(self.T.sum())
        self.c[:] = c_rest
        self._started = True

    def observe(self, x_prev: float, y_now: float) -> None:
        """Advance to time t given the realised x(t−1) and the measured y(t)."""
        A, T = self.A, self.T
        xb = self.xbar
        nA = A.size - 1
        new = x_prev - (A[1:] @ xb[:nA] if nA else 0.0)
        xb[1:] = xb[:-1]
        xb[0] = new  # x̄(t−1)
        ym = xb[self.d]  # ŷ_m(t) = x̄(t−d−1)
        c = self.c
        nT = T.size - 1
        c_new = (y_now - ym) - (T[1:] @ c[:nT] if nT else 0.0)
        c[1:] = c[:-1]
        c[0] = c_new

    def free_response(self) -> Array:
        """Predictions with all future x = 0: ``H_i x̄(t−1) + F_i c(t)``, i = 1 … N2.

        Rows ``i <= d`` have no forced part; their prediction is the parallel
        model's own x̄(t+i−d−1), a past value, plus the correction.
        """
        nH, nF = self.Hm.shape[1], self.Fm.shape[1]
        f = self.Hm @ self.xbar[:nH] + self.Fm @ self.c[:nF]
        for i in range(1, min(self.d, self.N2) + 1):
            f[i - 1] = self.xbar[self.d - i] + self.Fm[i - 1] @ self.c[:nF]
        return f
