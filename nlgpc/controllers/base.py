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
        """Reject a control horizon longer than the horizon the input can reach."""
        if self.Nu > self.N2 - d:
            raise ValueError(f"Nu: must be <= N2 − d = {self.N2 - d}, got {self.Nu}")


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

    def solve(self, G: Array, f: Array, y_past: Array, w: Array) -> Array:
        """Optimal decisions for predictions ``G z + f`` and setpoints ``w`` (N1 … N2)."""
        if self.P.size > 1:
            Gs = (self.Pm @ G)[self.rows]
            fs = (self.Pm @ f + self.past_terms(y_past))[self.rows]
        else:
            Gs, fs = G[self.rows], f[self.rows]
        r = self.P1 * w - fs
        if not (np.all(np.isfinite(Gs)) and np.all(np.isfinite(r))):
            raise FloatingPointError("non-finite predictions in the cost")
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
