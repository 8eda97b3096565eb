"""What GPC and NLGPC share: the tuning and the receding-horizon quadratic cost."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nlgpc.polynomial import is_stable
from nlgpc.structure import ModelStructure
from nlgpc.validation import as_poly, check_float, check_int

Array = NDArray[np.float64]


class StepRecord(NamedTuple):
    """What one controller step decided (all in controller units).

    Attributes
    ----------
    u
        The input u(t), inside the controller's bounds.
    x
        The realised signal driving the linear model (NLGPC: the pseudo-input; GPC: u).
    yhat
        Predictions ŷ(t+N1) … ŷ(t+N2) made with the decision.
    clipped
        The optimal x(t) was outside the feasible interval and was clipped (NLGPC).
    fallback
        ``""``, or why the x → u rule fell back (see
        :class:`~nlgpc.controllers.inversion.InversionResult`).
    """

    u: float
    x: float
    yhat: Array
    clipped: bool = False
    fallback: str = ""


@dataclass(frozen=True)
class Tuning:
    """Horizons and weights of a predictive controller (Table 1 of the paper).

    Parameters
    ----------
    N1, N2
        First and last prediction step of the cost (A16: Table 1 uses N1 = 2).
    Nu
        Control horizon, ``1 <= Nu <= N2 − d``.
    lam
        Control weight λ >= 0 (on x for NLGPC, on Δu for GPC).
    P
        Monic output filter of the cost (eq. 33–34).
    T
        Monic observer polynomial (C is set equal to T).
    preview
        The future setpoint w(t+i) is known over the horizon (A17); otherwise w(t+i) = w(t).
    """

    N1: int = 2
    N2: int = 3
    Nu: int = 1
    lam: float = 1e-4
    P: tuple[float, ...] = field(default=(1.0,))
    T: tuple[float, ...] = field(default=(1.0,))
    preview: bool = True

    def __post_init__(self) -> None:
        check_int("N1", self.N1, minimum=1)
        check_int("N2", self.N2, minimum=1)
        if self.N2 < self.N1:
            raise ValueError(f"N2: must be >= N1 = {self.N1}, got {self.N2}")
        check_int("Nu", self.Nu, minimum=1)
        check_float("lam", self.lam, low=0.0)
        # P shapes the closed loop's response (its zeros become closed-loop poles as
        # λ → 0), T filters the data (1/T): both must be stable.
        for name in ("P", "T"):
            poly = as_poly(name, getattr(self, name), monic=True)
            if not is_stable(poly):
                raise ValueError(
                    f"{name}: must be stable (all roots of {name}(z) inside the unit circle), "
                    f"got {poly.tolist()}"
                )
            object.__setattr__(self, name, tuple(poly.tolist()))
        if not isinstance(self.preview, bool | np.bool_):
            raise ValueError(f"preview: must be true or false, got {self.preview!r}")

    def check_delay(self, d: int) -> None:
        """Reject a control horizon longer than the horizon the input can reach.

        With ``Nu > 1`` and ``N1 > d + 1`` the first decision is held over the
        samples the cost does not see (:func:`first_block`, method §6.1), which
        leaves ``N2 − N1 + 1`` distinct future inputs.
        """
        if self.Nu > self.N2 - d:
            raise ValueError(f"Nu: must be <= N2 − d = {self.N2 - d}, got {self.Nu}")
        b = first_block(self, d)
        if self.Nu > 1 and b > 1 and self.Nu > self.N2 - self.N1 + 1:
            raise ValueError(
                f"Nu: must be <= N2 − N1 + 1 = {self.N2 - self.N1 + 1} when N1 > d + 1 "
                f"(the first move is held until it reaches ŷ(t+N1), method §6.1), got {self.Nu}"
            )


def check_du_max(du_max: float | None) -> float | None:
    """A rate limit is ``None`` (none) or a finite number > 0 (controller units per sample)."""
    if du_max is None:
        return None
    return check_float("du_max", du_max, low=0.0, low_open=True)


def first_block(tuning: Tuning, d: int) -> int:
    """Samples the first decision is held for: ``N1 − d`` when ``Nu > 1``, else 1 (method §6.1).

    With ``N1 > d + 1`` the cost starts after the first move's direct effect: the
    second decision reaches ŷ(t+N1) directly, the first only through the model's
    dynamics. The optimiser then loads the second move and keeps the first near
    zero, and at the next sample it plans the same again: the move is postponed
    for ever (with the initial model a ≈ 0 the first column of G is ≈ 0). Holding
    the first decision over x(t) … x(t+N1−d−1) makes it reach ŷ(t+N1) directly.
    ``Nu = 1`` is untouched (its one decision is held anyway, or zeroed, A4).
    """
    if tuning.Nu == 1:
        return 1
    return max(tuning.N1 - d, 1)


def decision_map(n: int, Nu: int, block: int, mode: str) -> Array:
    """Map the Nu decisions to the ``n = N2 − d`` future inputs with the first held ``block``.

    ``mode`` is ``"held"`` (inputs past the last decision keep it), ``"zero"``
    (they are 0) or ``"delta"`` (GPC's Δu: the held samples of a block have Δu = 0).
    Equals :func:`~nlgpc.prediction.future_input_map` when ``block == 1``.
    """
    S = np.zeros((n, Nu))
    if mode == "delta":
        S[0, 0] = 1.0
        for j in range(1, Nu):
            S[block + j - 1, j] = 1.0
        return S
    S[:block, 0] = 1.0
    for j in range(1, Nu):
        S[block + j - 1, j] = 1.0
    if mode == "held":
        S[block + Nu - 1 :, Nu - 1] = 1.0
    return S


class RecedingHorizonCost:
    """Eq. 33–45: ``J = Σ_{i=N1..N2} [P ŷ(t+i) − P(1) w(t+i)]² + λ Σ z_j²`` over decisions z.

    The predictions are affine in the decisions, ``ŷ = G z + f`` for i = 1 … N2;
    the filter ``P`` reads the measured y for ``t+i−k <= t`` (eq. 34). The
    minimiser is ``z = (GᵀG + λI)^-1 Gᵀ(w* − f*)`` (eq. 45).
    """

    def __init__(self, tuning: Tuning) -> None:
        self.tuning = tuning
        N2 = tuning.N2
        P = np.asarray(tuning.P)
        self.P = P
        self.P1 = float(P.sum())
        Pm = np.zeros((N2, N2))
        for k, pk in enumerate(P[:N2]):
            Pm += pk * np.eye(N2, k=-k)
        self.Pm = Pm
        self.rows = slice(tuning.N1 - 1, N2)
        self.lam_eye = tuning.lam * np.eye(tuning.Nu)

    @property
    def y_window(self) -> int:
        """Samples of measured y (ending at y(t)) the P filter reads."""
        return max(self.P.size - 1, 1)

    def past_terms(self, y_past: Array) -> Array:
        """Σ_{k>=i} p_k y(t+i−k) for i = 1 … N2: the measured part of P ŷ(t+i)."""
        N2, P = self.tuning.N2, self.P
        out = np.zeros(N2)
        for i in range(1, min(N2, P.size - 1) + 1):
            for k in range(i, P.size):
                out[i - 1] += P[k] * y_past[-1 - (k - i)]
        return out

    def reduce(self, G: Array, f: Array, y_past: Array, w: Array) -> tuple[Array, Array]:
        """``(Gs, r)`` with ``J = ‖Gs z − r‖² + λ‖z‖²`` (rows N1 … N2, filtered by P)."""
        if self.P.size > 1:
            Gs = (self.Pm @ G)[self.rows]
            fs = (self.Pm @ f + self.past_terms(y_past))[self.rows]
        else:
            Gs, fs = G[self.rows], f[self.rows]
        r = self.P1 * w - fs
        if not (np.all(np.isfinite(Gs)) and np.all(np.isfinite(r))):
            raise FloatingPointError("non-finite predictions in the cost")
        return Gs, r

    def solve(self, G: Array, f: Array, y_past: Array, w: Array) -> Array:
        """Optimal decisions for predictions ``G z + f`` and setpoints ``w`` (N1 … N2)."""
        return self.solve_reduced(*self.reduce(G, f, y_past, w))

    def solve_reduced(self, Gs: Array, r: Array) -> Array:
        """The unconstrained minimiser of :meth:`reduce`'s cost (eq. 45)."""
        if Gs.shape[1] == 1:
            g = Gs[:, 0]
            den = g @ g + self.tuning.lam
            return np.array([g @ r / den]) if den > 0 else np.zeros(1)
        M = Gs.T @ Gs + self.lam_eye
        return np.linalg.lstsq(M, Gs.T @ r, rcond=None)[0]


def history_pad(structure: ModelStructure, tuning: Tuning, memory: int | None) -> int:
    """Pre-history samples a controller reads before t = 0 (lags, horizon, filters)."""
    return structure.max_lag + (memory or 0) + tuning.N2 + len(tuning.P) + len(tuning.T)


def setpoint_window(w: Array, t: int, tuning: Tuning) -> Array:
    """w(t+N1) … w(t+N2) from the schedule (held past its end), or w(t) repeated (A17)."""
    idx = np.arange(t + tuning.N1, t + tuning.N2 + 1)
    if not tuning.preview:
        idx[:] = t
    return w[np.minimum(idx, w.size - 1)]
