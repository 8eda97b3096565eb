"""Adaptive GPC of Clarke, Mohtadi & Tuffs (1987), the paper's baseline (method §8).

Linear CARIMA model ``A Δy = B Δu(t−d−1) + T ξ``; decision Δu over the control
horizon (Δu = 0 beyond it); cost ``Σ (P ŷ − P(1) w)² + λ Σ Δu²``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nlgpc.controllers.base import (
    Decision,
    RecedingHorizonCost,
    Tuning,
    check_du_max,
    first_block,
    history_pad,
    right_matmul,
    setpoint_window,
    stops,
)
from nlgpc.prediction import CarimaPredictor, matvec
from nlgpc.qp import ineq_qp, rate_constraints
from nlgpc.structure import ModelStructure
from nlgpc.validation import check_bounds, check_int

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]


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
    sample and the rate limit on every move, by :func:`~nlgpc.qp.ineq_qp` (method §6.1),
    member by member for the members whose unconstrained optimum breaks them. The law is
    vectorised over the members of a batch: :meth:`start` attaches it to the loop's
    buffers, :meth:`step` decides for every member at once.
    """

    uses_pseudo_input = False
    fallbacks: tuple[str, ...] = ()  # no x → u rule, so no fallback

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

    def start(self, y: Array, u: Array, lam: Array | None = None) -> None:
        """Attach to the loop's signal buffers ``(length, S)`` for a run of S members.

        The buffers hold :attr:`pad_needed` samples of pre-history before t = 0;
        ``lam`` gives each member its own weight λ (default: the tuning's).
        """
        tn = self.tuning
        self.y, self.u = y, u
        self.cost = RecedingHorizonCost(tn, lam)
        self._p = CarimaPredictor(tn.N2, self.structure.d, tn.T, memory=self.memory)

    def predictions(self, theta: Array, t: int) -> tuple[Array, Array]:
        """``(G, f)`` with ŷ(t+i) = (G Δu)_i + f_i, i = 1 … N2, Δu the Nu decisions.

        ``G`` is ``(N2, Nu, S)``, ``f`` ``(N2, S)``.
        """
        p, u = self._p, self.u
        k = self.pad_needed + t
        A, (B,), _ = self.structure.split(theta)
        p.set_model(A, B)
        nd = p.dv_window(k - 1)
        du = np.diff(u[k - nd - 1 : k], axis=0)  # Δu(t−nd) … Δu(t−1)
        ny = p.y_window(k + 1)
        f = p.free_response(self.y[k - ny + 1 : k + 1], du)
        if self.tuning.Nu == 1:
            return p.G[:, :1], f
        return p.G[:, self.cols], f

    def step(self, t: int, theta: Array, w: Array, active: Mask) -> Decision:
        """u(t) = u(t−1) + Δu(t) of every member, clipped to the bounds."""
        tn, y = self.tuning, self.y
        k = self.pad_needed + t
        G, f = self.predictions(theta, t)
        wf = setpoint_window(w, t, tn)
        Gs, r, bad = self.cost.reduce(G, f, y[k - self.cost.y_window + 1 : k + 1], wf)
        z = self.cost.solve(Gs, r)
        u_prev = self.u[k - 1]
        du = self.du_max
        if tn.Nu > 1:
            z = self._constrained(Gs, r, z, u_prev, active & ~bad)
        if du is not None:  # Nu = 1: the exact constrained minimum; else round-off of the QP
            z[0] = np.minimum(np.maximum(z[0], -du), du)
        uu = np.minimum(np.maximum(u_prev + z[0], self.lo), self.hi)
        z[0] = uu - u_prev
        yhat = matvec(G, z) + f
        S = uu.shape[0]
        return Decision(
            uu,
            uu,
            yhat[tn.N1 - 1 : tn.N2],
            np.zeros(S, dtype=bool),
            np.zeros(S, dtype=np.int8),
            stops(active, bad, uu, yhat),
        )

    def _constrained(self, Gs: Array, r: Array, z: Array, u_prev: Array, live: Mask) -> Array:
        """Nu > 1: members whose unconstrained Δu breaks the bounds or the rate limit solve
        the QP of method §6.1 one by one (:func:`~nlgpc.qp.ineq_qp`, from Δu = 0)."""
        Nu = self.tuning.Nu
        C, b = rate_constraints(Nu, u_prev, self.lo, self.hi, self.du_max)
        with np.errstate(all="ignore"):
            breaks = live & (right_matmul(C, z) > b).any(axis=0)
        lam = np.broadcast_to(np.asarray(self.cost.lam, dtype=float), u_prev.shape)
        for i in np.flatnonzero(breaks):
            # contiguous copies: a member's products do not depend on the batch's layout
            Gi, ri, bi = (np.ascontiguousarray(v[..., i]) for v in (Gs, r, b))
            z[:, i] = ineq_qp(Gi, ri, float(lam[i]), C, bi, np.zeros(Nu))
        return z
