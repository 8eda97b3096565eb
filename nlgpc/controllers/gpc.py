"""Adaptive GPC of Clarke, Mohtadi & Tuffs (1987), the paper's baseline (SPEC §8).

Linear CARIMA model ``A Δy = B Δu(t−d−1) + T ξ``; decision Δu over the control
horizon (Δu = 0 beyond it); cost ``Σ (P ŷ − P(1) w)² + λ Σ Δu²``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nlgpc.controllers.base import (
    RecedingHorizonCost,
    StepRecord,
    Tuning,
    check_du_max,
    first_block,
    history_pad,
    setpoint_window,
)
from nlgpc.prediction import CarimaPredictor
from nlgpc.qp import ineq_qp, rate_constraints
from nlgpc.structure import History, ModelStructure
from nlgpc.validation import check_bounds, check_int

Array = NDArray[np.float64]


class GPC:
    """Generalized predictive controller on a linear model.

    Parameters
    ----------
    structure
        Linear model structure: one input power, no bilinear term.
    tuning
        Horizons, weight λ on Δu, P, T and setpoint preview.
    bounds
        Input bounds ``(u_min, u_max)`` in controller units; u(t) is clipped.
    memory
        Window of the 1/T filters when T ≠ 1; ``None`` (default) filters the whole run.
    du_max
        Rate limit ``|Δu(t)| <= du_max`` (controller units); ``None``: none.

    Notes
    -----
    ``Nu = 1``: the closed form, Δu(t) clipped into the interval the bounds and the
    rate limit leave (exact for a one-dimensional convex cost). ``Nu > 1``: the cost
    is minimised over the Δu decisions subject to the input bounds at every future
    sample and the rate limit on every move, by :func:`~nlgpc.qp.ineq_qp` (method §6.1).
    """

    uses_pseudo_input = False

    def __init__(
        self,
        structure: ModelStructure,
        tuning: Tuning,
        bounds: tuple[float, float],
        *,
        memory: int | None = None,
        du_max: float | None = None,
    ) -> None:
        if structure.n != 1 or structure.nBbl is not None:
            raise ValueError(
                "structure: GPC needs a linear model (one input power, no bilinear term), "
                f"got nB = {list(structure.nB)}, nBbl = {structure.nBbl}"
            )
        tuning.check_delay(structure.d)
        self.structure = structure
        self.tuning = tuning
        self.lo, self.hi = check_bounds("bounds", bounds)
        self.cost = RecedingHorizonCost(tuning)
        self.du_max = check_du_max(du_max)
        block = first_block(tuning, structure.d)
        # Δu decisions at t, t+block, t+block+1, …; Δu = 0 in between (method §6.1)
        self.cols = [0] + [block + j - 1 for j in range(1, tuning.Nu)]
        self.memory = None if memory is None else check_int("memory", memory, minimum=1)
        self.pad_needed = history_pad(structure, tuning, self.memory)

    @property
    def bounds(self) -> tuple[float, float]:
        """Input bounds (controller units)."""
        return self.lo, self.hi

    def reset(self, history: History) -> None:
        """Attach to the loop's signal buffers."""
        tn = self.tuning
        self.h = history
        self.x = history.u  # the linear part is driven by u itself
        self.yhat = np.zeros(tn.N2 - tn.N1 + 1)
        self._p = CarimaPredictor(tn.N2, self.structure.d, tn.T, memory=self.memory)

    def predictions(self, theta: Array, t: int) -> tuple[Array, Array]:
        """``(G, f)`` with ŷ(t+i) = (G Δu)_i + f_i, i = 1 … N2, Δu the Nu decisions."""
        h, p = self.h, self._p
        k = h.index(t)
        A, (B,), _ = self.structure.split(theta)
        p.set_model(A, B)
        nd = p.dv_window(k - 1)
        du = np.diff(h.u[k - nd - 1 : k])  # Δu(t−nd) … Δu(t−1)
        ny = p.y_window(k + 1)
        f = p.free_response(h.y[k - ny + 1 : k + 1], du)
        if self.tuning.Nu == 1:
            return p.G[:, :1], f
        return p.G[:, self.cols], f

    def step(self, t: int, theta: Array, w: Array) -> StepRecord:
        """Compute u(t) = u(t−1) + Δu(t), clipped to the bounds."""
        h, tn = self.h, self.tuning
        k = h.index(t)
        G, f = self.predictions(theta, t)
        wf = setpoint_window(w, t, tn)
        y_past = h.y[k - self.cost.y_window + 1 : k + 1]
        u_prev = float(h.u[k - 1])
        du = self.du_max
        if tn.Nu == 1:
            z = self.cost.solve(G, f, y_past, wf)
            if du is not None:
                z = z.copy()
                z[0] = min(max(float(z[0]), -du), du)
        else:
            Gs, r = self.cost.reduce(G, f, y_past, wf)
            C, b = rate_constraints(tn.Nu, u_prev, self.lo, self.hi, du)
            z = self.cost.solve_reduced(Gs, r)
            if np.any(C @ z > b):
                z = ineq_qp(Gs, r, tn.lam, C, b, np.zeros(tn.Nu))
            if du is not None:  # round-off of the active-set steps
                z[0] = min(max(float(z[0]), -du), du)
        u = min(max(u_prev + float(z[0]), self.lo), self.hi)
        z = z.copy()
        z[0] = u - u_prev
        self.yhat = (G @ z + f)[tn.N1 - 1 : tn.N2]
        return StepRecord(u, u, self.yhat)
