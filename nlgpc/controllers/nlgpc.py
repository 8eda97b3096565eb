"""Nonlinear GPC of Katende & Jutan (1996), SPEC §3–§7.

The linear predictive law is derived for the pseudo-input x (eq. 8), with the
weight on x itself (eq. 33), and the optimal x(t) is turned into u(t) by
:class:`~nlgpc.controllers.inversion.Inverter` (eq. 53–57).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nlgpc.controllers.base import (
    RecedingHorizonCost,
    StepRecord,
    Tuning,
    check_du_max,
    decision_map,
    first_block,
    history_pad,
    setpoint_window,
)
from nlgpc.controllers.inversion import Inverter
from nlgpc.prediction import CarimaPredictor, ParallelModelPredictor, future_input_map
from nlgpc.qp import box_lsq
from nlgpc.structure import History, ModelStructure
from nlgpc.validation import check_choice, check_int

Array = NDArray[np.float64]
PREDICTORS = ("finite_memory", "parallel")
_ONE = np.ones(1)  # B = 1: the linear part of the model is driven by x itself
Model = tuple[Array, list[Array], Array | None]  # (A, [B_j], B_bl) from ModelStructure.split


class NLGPC:
    """Adaptive (or fixed-model) nonlinear generalized predictive controller.

    Parameters
    ----------
    structure
        The controller's model structure (orders, input powers, bilinear term, d).
    tuning
        Horizons, weights, P, T and setpoint preview.
    inverter
        The x → u rule with the input bounds (controller units).
    predictor
        ``"finite_memory"`` (default, A6) or ``"parallel"`` (eq. 23).
    future_x
        Pseudo-input beyond the control horizon: ``"held"`` (default, A4) or ``"zero"``.
    memory
        Window of the 1/T filters of the finite-memory form when T ≠ 1; ``None``
        (default) filters the whole run (see :class:`CarimaPredictor`).
    du_max
        Rate limit ``|u(t) − u(t−1)| <= du_max`` (controller units); ``None``: none.

    Notes
    -----
    ``Nu = 1`` keeps the closed form (eq. 45) and the clip of x(t) into the feasible
    interval, which is the exact constrained minimum of a one-dimensional convex
    cost. ``Nu > 1`` solves the cost in x as a bounded least-squares problem
    (method §6.1): x(t) in the exact image of the admissible input interval (the
    bounds, narrowed by the rate limit); the later x's in the image, under the
    current x(u) polynomial, of the bounds narrowed by the accumulated rate limit
    (an approximation: their polynomial will have other past inputs).

    Attributes
    ----------
    x
        Realised pseudo-input per buffer index (valid after :meth:`step`).
    yhat
        The predictions ŷ(t+N1) … ŷ(t+N2) made at the last step.
    """

    uses_pseudo_input = True

    def __init__(
        self,
        structure: ModelStructure,
        tuning: Tuning,
        inverter: Inverter,
        *,
        predictor: str = "finite_memory",
        future_x: str = "held",
        memory: int | None = None,
        du_max: float | None = None,
    ) -> None:
        self.structure = structure
        self.tuning = tuning
        tuning.check_delay(structure.d)
        self.inverter = inverter
        self.predictor_form = check_choice("predictor", predictor, PREDICTORS)
        self.future_x = future_x
        self.du_max = check_du_max(du_max)
        d = structure.d
        self.block = first_block(tuning, d)
        if tuning.Nu == 1:
            self.S = future_input_map(tuning.N2, d, tuning.Nu, future_x)
        else:
            check_choice("future_x", future_x, ("held", "zero"))
            self.S = decision_map(tuning.N2 - d, tuning.Nu, self.block, future_x)
        n = tuning.N2 - d
        # Δx = Dm x − e1 x(t−1): first differences of the future x sequence
        self.Dm = np.eye(n) - np.eye(n, k=-1)
        self.cost = RecedingHorizonCost(tuning)
        self.memory = None if memory is None else check_int("memory", memory, minimum=1)
        self.pad_needed = history_pad(structure, tuning, self.memory)

    @property
    def bounds(self) -> tuple[float, float]:
        """Input bounds (controller units): the inverter's."""
        return self.inverter.lo, self.inverter.hi

    def reset(self, history: History) -> None:
        """Attach to the loop's signal buffers and clear counters."""
        tn, s = self.tuning, self.structure
        self.h = history
        self.x = np.zeros_like(history.y)
        self.yhat = np.zeros(tn.N2 - tn.N1 + 1)
        if self.predictor_form == "finite_memory":
            self._fm = CarimaPredictor(tn.N2, s.d, tn.T, memory=self.memory)
            self._predict = self._predict_finite_memory
        else:
            self._par = ParallelModelPredictor(tn.N2, s.d, tn.T, y0=history.y0)
            self._predict = self._predict_parallel
        self._Gx_version = -1  # which predictor model self._Gx was built from
        self._started = False

    # ------------------------------------------------------------------ law
    def predictions(self, theta: Array, t: int) -> tuple[Array, Array]:
        """``(G, f)`` with ŷ(t+i) = (G x)_i + f_i, i = 1 … N2, x the Nu decisions (eq. 30–32).

        The parallel form advances its state: call it once per sample, as :meth:`step` does.
        """
        return self._predict(self.structure.split(theta), t)

    def _forced(self, G: Array, version: int) -> Array:
        """The decision matrix G·S (x held or zeroed beyond Nu, A4), rebuilt on a new model."""
        if version != self._Gx_version:
            self._Gx = G @ self.S
            self._Gx_version = version
        return self._Gx

    def _predict_finite_memory(self, model: Model, t: int) -> tuple[Array, Array]:
        """Finite-memory form: x(t−n) … x(t−1) recomputed with the current estimates."""
        s, h, p = self.structure, self.h, self._fm
        A, B, Bbl = model
        k = h.index(t)
        p.set_model(A, _ONE)
        # x is recomputable from index max_lag on (the buffer's pre-history is at rest)
        nx = p.dv_window(k - s.max_lag - 1) + 1
        xw = s.pseudo_input_series(B, Bbl, h.y, h.u, k - nx, k)  # x(t−nx) … x(t−1)
        ny = p.y_window(k + 1)
        f_dx = p.free_response(h.y[k - ny + 1 : k + 1], np.diff(xw))
        # ŷ = G_Δ Δx + f_Δ with Δx = Dm x − e1 x(t−1): G_Δ·Dm is the impulse-response matrix
        G = self._forced(p.G @ self.Dm, p.version)
        return G, f_dx - p.G[:, 0] * xw[-1]

    def _predict_parallel(self, model: Model, t: int) -> tuple[Array, Array]:
        """Parallel-model form (eq. 23), driven by the realised x."""
        s, h, par = self.structure, self.h, self._par
        A, B, Bbl = model
        k = h.index(t)
        par.set_model(A)
        if not self._started:
            x_rest = s.pseudo_input(B, Bbl, h.y, h.u, k - 1)  # the pre-history is at rest
            par.start(x0=x_rest)
            self.x[:k] = x_rest
            self._started = True
        par.observe(self.x[k - 1], h.y[k])
        return self._forced(par.G, par.version), par.free_response()

    def step(self, t: int, theta: Array, w: Array) -> StepRecord:
        """Compute u(t) from the current θ̂ and the setpoint schedule ``w`` (SPEC §9 step 3)."""
        s, h, tn = self.structure, self.h, self.tuning
        k = h.index(t)
        model = s.split(theta)
        G, f = self._predict(model, t)
        wf = setpoint_window(w, t, tn)
        y_past = h.y[k - self.cost.y_window + 1 : k + 1]
        _, B, Bbl = model
        c = s.input_polynomial(B, Bbl, h.y, h.u, k)
        u_prev = float(h.u[k - 1])
        du = self.du_max
        within = None if du is None else (u_prev - du, u_prev + du)
        if tn.Nu == 1:
            z = self.cost.solve(G, f, y_past, wf)
            clipped = False
        else:
            z, clipped = self._bounded(G, f, y_past, wf, c, u_prev)
        res = self.inverter.solve(c, float(z[0]), u_prev, within)
        self.x[k] = res.x
        z = z.copy()
        z[0] = res.x
        self.yhat = (G @ z + f)[tn.N1 - 1 : tn.N2]
        return StepRecord(res.u, res.x, self.yhat, res.clipped or clipped, res.fallback)

    def x_box(self, c: Array, u_prev: float) -> tuple[Array, Array] | None:
        """Bounds on the Nu decisions in x (method §6.1); None without an admissible branch.

        Decision 0 is x(t): the exact image of the admissible interval inside the bounds
        and the rate limit. Decision j >= 1 is the input m = block + j − 1 samples later,
        which the rate limit keeps within ``(m + 1)·du_max`` of u(t−1); its x interval is
        taken under the current polynomial ``c`` (the approximation).
        """
        inv, du = self.inverter, self.du_max
        Nu = self.tuning.Nu
        lo, hi = np.empty(Nu), np.empty(Nu)
        for j in range(Nu):
            if du is None:
                within = None
            else:
                m = 0 if j == 0 else self.block + j - 1
                within = (u_prev - (m + 1) * du, u_prev + (m + 1) * du)
            box = inv.feasible_x(c, u_prev, within)
            if box is None:
                return None
            lo[j], hi[j] = box
        return lo, hi

    def _bounded(
        self, G: Array, f: Array, y_past: Array, wf: Array, c: Array, u_prev: float
    ) -> tuple[Array, bool]:
        """Nu > 1: the cost in x minimised over :meth:`x_box` (bounded least squares)."""
        Gs, r = self.cost.reduce(G, f, y_past, wf)
        z = self.cost.solve_reduced(Gs, r)
        box = self.x_box(c, u_prev)
        if box is None:  # no admissible branch: the inverter's closest-x fallback decides
            return z, False
        lo, hi = box
        outside = bool(np.any(z < lo) or np.any(z > hi))
        if not outside:
            return z, False
        zb = box_lsq(Gs, r, self.tuning.lam, lo, hi)
        return zb, not (lo[0] <= z[0] <= hi[0])
