"""What the predictive controllers share: the tuning, the receding-horizon quadratic cost
and what a step returns.

A controller of the package (:class:`~nlgpc.controllers.NLGPC`,
:class:`~nlgpc.controllers.GPC`) decides for every member of a batch at once and
returns a :class:`Decision`; a controller that decides for one loop at a time
(:class:`~nlgpc.controllers.NMPC`, a user's own) returns a :class:`StepRecord`,
and the closed loop runs one copy of it per member.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nlgpc.polynomial import dot, is_stable
from nlgpc.result import NON_FINITE_COST, NON_FINITE_INPUT, NON_FINITE_PREDICTIONS
from nlgpc.structure import ModelStructure
from nlgpc.validation import as_poly, check_choice, check_float, check_int, check_lam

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


class Decision(NamedTuple):
    """What one step of a vectorised controller decided, per member (controller units).

    Attributes
    ----------
    u
        ``(S,)`` inputs u(t), inside the controller's bounds (NaN for a member in trouble).
    model_input
        ``(S,)`` the realised signal driving the controller's linear model, the
        paper's x(t) of eq. 8 for NLGPC (the pseudo-input ``Σ_j B_j u^j …`` that u(t)
        realises), u(t) itself for GPC; stored as :attr:`~nlgpc.result.Result.x`.
    yhat
        ``(N2 − N1 + 1, S)`` predictions ŷ(t+N1) … ŷ(t+N2) made with the decision.
    clipped
        ``(S,)``: the optimal x(t) was outside the feasible interval and was clipped.
    fallback
        ``(S,)`` codes: 0, or ``1 + i`` when the x → u rule fell back for the reason
        ``FALLBACKS[i]`` of the controller.
    stops
        Member → why it must stop (a sentence of :mod:`nlgpc.result`).
    """

    u: Array
    model_input: Array
    yhat: Array
    clipped: NDArray[np.bool_]
    fallback: NDArray[np.int8]
    stops: dict[int, str]


def stops(
    active: NDArray[np.bool_], bad_cost: NDArray[np.bool_], u: Array, yhat: Array
) -> dict[int, str]:
    """Why the active members whose numbers went wrong stop: the cost, else u, else ŷ."""
    bad_u = ~np.isfinite(u)
    bad_y = ~np.isfinite(yhat).all(axis=0)
    out: dict[int, str] = {}
    for i in np.flatnonzero(active & (bad_cost | bad_u | bad_y)):
        if bad_cost[i]:
            out[int(i)] = NON_FINITE_COST
        elif bad_u[i]:
            out[int(i)] = NON_FINITE_INPUT
        else:
            out[int(i)] = NON_FINITE_PREDICTIONS
    return out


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
        check_lam(self.lam)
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


FUTURE_MODES = ("held", "zero")  # A4: the pseudo-input beyond the control horizon


def decision_map(n: int, Nu: int, block: int = 1, mode: str = "held") -> Array:
    """Map the Nu decisions to the ``n = N2 − d`` future inputs, the first held ``block``.

    ``mode`` is ``"held"`` (inputs past the last decision keep it; for a Δ decision
    the standard GPC assumption Δv = 0), ``"zero"`` (they are 0, ambiguity A4) or
    ``"delta"`` (GPC's Δu: the held samples of a block have Δu = 0). ``block = 1`` is
    the paper's map: decision j is the input at t + j.
    """
    check_choice("future_x", mode, (*FUTURE_MODES, "delta"))
    M = np.zeros((n, Nu))
    if mode == "delta":
        M[0, 0] = 1.0
        for j in range(1, Nu):
            M[block + j - 1, j] = 1.0
        return M
    M[:block, 0] = 1.0
    for j in range(1, Nu):
        M[block + j - 1, j] = 1.0
    if mode == "held":
        M[block + Nu - 1 :, Nu - 1] = 1.0
    return M


class RecedingHorizonCost:
    """Eq. 33–45: ``J = Σ_{i=N1..N2} [P ŷ(t+i) − P(1) w(t+i)]² + λ Σ z_j²`` over decisions z.

    The predictions are affine in the decisions, ``ŷ = G z + f`` for i = 1 … N2;
    the filter ``P`` reads the measured y for ``t+i−k <= t`` (eq. 34). The
    minimiser is ``z = (GᵀG + λI)^-1 Gᵀ(w* − f*)`` (eq. 45).

    Every array has the members of a batch on its last axis (``G`` is
    ``(N2, Nu, S)``, ``f`` ``(N2, S)``); ``lam`` gives each member its own weight λ
    (default: the tuning's). Sums run in a fixed order, so a member's decision does
    not depend on the other members.
    """

    def __init__(self, tuning: Tuning, lam: Array | None = None) -> None:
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
        self.lam: Array | float = tuning.lam if lam is None else lam

    @property
    def y_window(self) -> int:
        """Samples of measured y (ending at y(t)) the P filter reads."""
        return max(self.P.size - 1, 1)

    def reduce(
        self, G: Array, f: Array, y_past: Array, w: Array
    ) -> tuple[Array, Array, NDArray[np.bool_]]:
        """``(Gs, r, bad)`` with ``J = ‖Gs z − r‖² + λ‖z‖²`` (rows N1 … N2, filtered by P).

        ``y_past`` is the :attr:`y_window` latest measured outputs, ``w`` the setpoints
        w(t+N1) … w(t+N2); ``bad`` flags the members whose predictions are not finite.
        """
        rows = self.rows
        if self.P.size > 1:
            Gs = right_matmul(self.Pm, G)[rows]
            # Σ_{k>=i} p_k y(t+i−k) for i = 1 … N2: the measured part of P ŷ(t+i)
            past = np.zeros_like(f)
            P = self.P
            for i in range(1, min(self.tuning.N2, P.size - 1) + 1):
                for k in range(i, P.size):
                    past[i - 1] = past[i - 1] + P[k] * y_past[-1 - (k - i)]
            fs = (right_matmul(self.Pm, f) + past)[rows]
        else:
            Gs, fs = G[rows], f[rows]
        r = self.P1 * w[:, None] - fs
        bad = ~(np.isfinite(Gs).all(axis=(0, 1)) & np.isfinite(r).all(axis=0))
        return Gs, r, bad

    def solve(self, Gs: Array, r: Array) -> Array:
        """The unconstrained minimiser of :meth:`reduce`'s cost (eq. 45), ``(Nu, S)``."""
        Nu = Gs.shape[1]
        if Nu == 1:
            g = Gs[:, 0]
            den = dot(g, g) + self.lam
            with np.errstate(all="ignore"):
                z = np.where(den > 0, dot(g, r) / np.where(den > 0, den, 1.0), 0.0)
            return z[None]
        S = r.shape[1]
        lam = np.broadcast_to(np.asarray(self.lam, dtype=float), (S,))
        M = np.zeros((Nu, Nu, S))  # GsᵀGs + λI, summed over the rows in ascending order
        rhs = np.zeros((Nu, S))
        for row in range(Gs.shape[0]):
            g = Gs[row]
            M += g[:, None] * g[None, :]
            rhs += g * r[row]
        M[np.arange(Nu), np.arange(Nu)] += lam
        Mt, bt = np.moveaxis(M, 2, 0), rhs.T
        z = np.zeros((S, Nu))
        ok = np.isfinite(Mt).all(axis=(1, 2)) & np.isfinite(bt).all(axis=1)
        try:
            z[ok] = np.linalg.solve(Mt[ok], bt[ok][..., None])[..., 0]
        except np.linalg.LinAlgError:  # a singular member: least squares, one by one
            for i in np.flatnonzero(ok):
                z[i] = np.linalg.lstsq(Mt[i], bt[i], rcond=None)[0]
        return z.T


def left_matmul(G: Array, M: Array) -> Array:
    """``G_s @ M`` per member: ``(r, m, S)`` times a constant ``(m, c)`` → ``(r, c, S)``.

    Summed in ascending m, skipping zeros of M, so that a member's numbers do not
    depend on how many members there are (einsum's inner loops do).
    """
    out = np.zeros((G.shape[0], M.shape[1], *G.shape[2:]))
    for c in range(M.shape[1]):
        for m in np.flatnonzero(M[:, c]):
            out[:, c] += M[m, c] * G[:, m]
    return out


def right_matmul(M: Array, G: Array) -> Array:
    """``M @ G_s`` per member: a constant ``(r, m)`` times ``(m, …, S)`` → ``(r, …, S)``."""
    out = np.zeros((M.shape[0], *G.shape[1:]))
    for i in range(M.shape[0]):
        for m in np.flatnonzero(M[i]):
            out[i] += M[i, m] * G[m]
    return out


def history_pad(structure: ModelStructure, tuning: Tuning, memory: int | None) -> int:
    """Pre-history samples a controller reads before t = 0 (lags, horizon, filters)."""
    return structure.max_lag + (memory or 0) + tuning.N2 + len(tuning.P) + len(tuning.T)


def setpoint_window(w: Array, t: int, tuning: Tuning) -> Array:
    """w(t+N1) … w(t+N2) from the schedule (held past its end), or w(t) repeated (A17)."""
    idx = np.arange(t + tuning.N1, t + tuning.N2 + 1)
    if not tuning.preview:
        idx[:] = t
    return w[np.minimum(idx, w.size - 1)]
