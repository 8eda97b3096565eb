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
    history_pad,
    setpoint_window,
)
from nlgpc.controllers.inversion import Inverter
from nlgpc.prediction import CarimaPredictor, ParallelModelPredictor, future_input_map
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
    ) -> None:
        self.structure = structure
        self.tuning = tuning
        tuning.check_delay(structure.d)
        self.inverter = inverter
        self.predictor_form = check_choice("predictor", predictor, PREDICTORS)
        self.future_x = future_x
        d = structure.d
        self.S = future_input_map(tuning.N2, d, tuning.Nu, future_x)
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
        z = self.cost.solve(G, f, h.y[k - self.cost.y_window + 1 : k + 1], wf)
        _, B, Bbl = model
        c = s.input_polynomial(B, Bbl, h.y, h.u, k)
        res = self.inverter.solve(c, float(z[0]), float(h.u[k - 1]))
        self.x[k] = res.x
        z = z.copy()
        z[0] = res.x
        self.yhat = (G @ z + f)[tn.N1 - 1 : tn.N2]
        return StepRecord(res.u, res.x, self.yhat, res.clipped, res.fallback)
