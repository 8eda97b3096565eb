"""Nonlinear GPC of Katende & Jutan (1996), SPEC §3–§7.

The linear predictive law is derived for the pseudo-input x (eq. 8), with the
weight on x itself (eq. 33), and the optimal x(t) is turned into u(t) by
:class:`~nlgpc.controllers.inversion.Inverter` (eq. 53–57).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nlgpc.controllers.base import RecedingHorizonCost, Tuning, setpoint_window
from nlgpc.controllers.inversion import Inverter
from nlgpc.prediction import CarimaPredictor, ParallelModelPredictor, future_input_map
from nlgpc.structure import History, ModelStructure
from nlgpc.validation import check_choice, check_int

Array = NDArray[np.float64]
PREDICTORS = ("finite_memory", "parallel")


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
    n_clips
        Samples at which the optimal x(t) was outside the feasible interval.
    fallbacks
        Count of root-rule fallbacks by kind (see :class:`InversionResult`).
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
        self.pad_needed = (
            structure.max_lag + (memory or 0) + tuning.N2 + len(tuning.P) + len(tuning.T)
        )

    def reset(self, history: History) -> None:
        """Attach to the loop's signal buffers and clear counters."""
        tn, s = self.tuning, self.structure
        self.h = history
        self.x = np.zeros_like(history.y)
        self.n_clips = 0
        self.fallbacks: dict[str, int] = {}
        self.yhat = np.zeros(tn.N2 - tn.N1 + 1)
        if self.predictor_form == "finite_memory":
            self._fm = CarimaPredictor(tn.N2, s.d, tn.T, memory=self.memory)
            self._par = None
        else:
            self._par = ParallelModelPredictor(tn.N2, s.d, tn.T, y0=history.y0)
            self._fm = None
        self._started = False

    # ------------------------------------------------------------------ law
    def _x_window(self, B: list[Array], Bbl: Array | None, k: int, n: int) -> Array:
        """x(t−n) … x(t−1) recomputed from past inputs with the current estimates."""
        return self.structure.pseudo_input_series(B, Bbl, self.h.y, self.h.u, k - n, k)

    def predictions(self, theta: Array, t: int) -> tuple[Array, Array]:
        """``(G, f)`` with ŷ(t+i) = (G x)_i + f_i, i = 1 … N2, x the Nu decisions (eq. 30–32)."""
        s, h = self.structure, self.h
        k = h.index(t)
        A, B, Bbl = s.split(theta)
        if self._fm is not None:
            p = self._fm
            p.set_model(A, np.ones(1))
            # x is recomputable from index max_lag on (the buffer's pre-history is at rest)
            nx = p.dv_window(k - s.max_lag - 1) + 1
            xw = self._x_window(B, Bbl, k, nx)  # x(t−nx) … x(t−1)
            ny = p.y_window(k + 1)
            f_dx = p.free_response(h.y[k - ny + 1 : k + 1], np.diff(xw))
            # ŷ = G_Δ Δx + f_Δ with Δx = Dm x − e1 x(t−1)
            GD = p.G
            G = GD @ self.Dm @ self.S
            f = f_dx - GD[:, 0] * xw[-1]
            return G, f
        par = self._par
        par.set_model(A)  # type: ignore[union-attr]
        if not self._started:
            x_rest = s.pseudo_input(B, Bbl, h.y, h.u, k - 1)  # the pre-history is at rest
            par.start(x0=x_rest)  # type: ignore[union-attr]
            self.x[:k] = x_rest
            self._started = True
        par.observe(self.x[k - 1], h.y[k])  # type: ignore[union-attr]
        return par.G @ self.S, par.free_response()  # type: ignore[union-attr]

    def step(self, t: int, theta: Array, w: Array) -> float:
        """Compute u(t) from the current θ̂ and the setpoint schedule ``w`` (SPEC §9 step 3)."""
        s, h, tn = self.structure, self.h, self.tuning
        k = h.index(t)
        G, f = self.predictions(theta, t)
        wf = setpoint_window(w, t, tn)
        z = self.cost.solve(G, f, h.y[k - self.cost.y_window + 1 : k + 1], wf)
        _, B, Bbl = s.split(theta)
        c = s.input_polynomial(B, Bbl, h.y, h.u, k)
        res = self.inverter.solve(c, float(z[0]), float(h.u[k - 1]))
        if res.clipped:
            self.n_clips += 1
        if res.fallback:
            self.fallbacks[res.fallback] = self.fallbacks.get(res.fallback, 0) + 1
        self.x[k] = res.x
        z = z.copy()
        z[0] = res.x
        self.yhat = (G @ z + f)[tn.N1 - 1 : tn.N2]
        return res.u
