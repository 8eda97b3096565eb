"""Nonlinear GPC of Katende & Jutan (1996), method §3–§7.

The linear predictive law is derived for the pseudo-input x (eq. 8), with the
weight on x itself (eq. 33), and the optimal x(t) is turned into u(t) by
:class:`~nlgpc.controllers.inversion.Inverter` (eq. 53–57).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nlgpc.controllers.base import (
    FUTURE_MODES,
    Decision,
    RecedingHorizonCost,
    Tuning,
    check_du_max,
    decision_map,
    first_block,
    history_pad,
    left_matmul,
    setpoint_window,
    stops,
)
from nlgpc.controllers.inversion import FALLBACKS, Inverter
from nlgpc.prediction import CarimaPredictor, ParallelModelPredictor, matvec
from nlgpc.qp import box_lsq
from nlgpc.result import controller_trouble
from nlgpc.structure import ModelStructure
from nlgpc.validation import check_choice, check_int

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]
PREDICTORS = ("finite_memory", "parallel")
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

    The law is vectorised over the members of a batch (method §9): :meth:`start`
    attaches it to the loop's buffers, :meth:`step` decides for every member at once.
    With ``Nu > 1`` the bounded least squares runs member by member, for the members
    whose unconstrained optimum leaves the box.

    Attributes
    ----------
    decision_map
        ``(N2 − d, Nu)``: the future pseudo-inputs as a function of the decisions (A4).
    x
        Realised pseudo-input per buffer index and member (valid after :meth:`step`).
    """

    uses_pseudo_input = True
    fallbacks = FALLBACKS  # the kinds of Decision.fallback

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
        self.future_x = check_choice("future_x", future_x, FUTURE_MODES)
        self.du_max = check_du_max(du_max)
        d = structure.d
        self.block = first_block(tuning, d)
        # the Nu decisions → the N2 − d future pseudo-inputs (A4, the first held, method §6.1)
        self.decision_map = decision_map(tuning.N2 - d, tuning.Nu, self.block, future_x)
        self.memory = None if memory is None else check_int("memory", memory, minimum=1)
        self.pad_needed = history_pad(structure, tuning, self.memory)

    @property
    def bounds(self) -> tuple[float, float]:
        """Input bounds (controller units): the inverter's."""
        return self.inverter.lo, self.inverter.hi

    def start(self, y: Array, u: Array, lam: Array | None = None) -> None:
        """Attach to the loop's signal buffers ``(length, S)`` for a run of S members.

        The buffers hold :attr:`pad_needed` samples of pre-history before t = 0;
        ``lam`` gives each member its own weight λ (default: the tuning's).
        """
        tn, s = self.tuning, self.structure
        self.y, self.u = y, u
        self.x = np.zeros_like(y)  # realised pseudo-input per buffer index
        self.cost = RecedingHorizonCost(tn, lam)
        if self.predictor_form == "finite_memory":
            self._fm = CarimaPredictor(tn.N2, s.d, tn.T, memory=self.memory)
            self._one = np.ones((1, y.shape[1]))  # B = 1: x drives the linear part itself
        else:
            self._par = ParallelModelPredictor(tn.N2, s.d, tn.T, y0=float(y[0, 0]))
            self._started = False

    # ------------------------------------------------------------------ law
    def predictions(self, theta: Array, t: int) -> tuple[Array, Array]:
        """``(G, f)`` with ŷ(t+i) = (G x)_i + f_i, i = 1 … N2, x the Nu decisions (eq. 30–32).

        ``G`` is ``(N2, Nu, S)``, ``f`` ``(N2, S)``. The parallel form advances its
        state: call it once per sample, as :meth:`step` does.
        """
        return self._predict(self.structure.split(theta), t)

    def _predict(self, model: Model, t: int) -> tuple[Array, Array]:
        s, y, u, X = self.structure, self.y, self.u, self.x
        k = self.pad_needed + t
        A, B, Bbl = model
        if self.predictor_form == "parallel":  # eq. 23, driven by the realised x
            par = self._par
            par.set_model(A)
            if not self._started:
                x_rest = s.pseudo_input_series(B, Bbl, y, u, k - 1, k)[0]  # the rest before t = 0
                par.start(x_rest)
                X[:k] = x_rest
                self._started = True
            par.observe(X[k - 1], y[k])
            return left_matmul(par.G, self.decision_map), par.free_response()
        p = self._fm  # finite memory: x(t−n) … x(t−1) recomputed with the current estimates
        p.set_model(A, self._one)
        # x is recomputable from index max_lag on (the buffer's pre-history is at rest)
        nx = p.dv_window(k - s.max_lag - 1) + 1
        xw = s.pseudo_input_series(B, Bbl, y, u, k - nx, k)  # x(t−nx) … x(t−1)
        ny = p.y_window(k + 1)
        f_dx = p.free_response(y[k - ny + 1 : k + 1], np.diff(xw, axis=0))
        # ŷ = G_Δ Δx + f_Δ with Δx = Dm x − e1 x(t−1): G_Δ·Dm is the impulse-response matrix
        GD = p.G.copy()
        GD[:, :-1] -= p.G[:, 1:]
        return left_matmul(GD, self.decision_map), f_dx - p.G[:, 0] * xw[-1]

    def step(self, t: int, theta: Array, w: Array, active: Mask) -> Decision:
        """u(t) of every member from θ̂ ``(n_params, S)`` and the setpoint schedule ``w``
        (controller units; method §9 step 3). Inactive members are computed but ignored."""
        s, tn, y, u = self.structure, self.tuning, self.y, self.u
        k = self.pad_needed + t
        model = s.split(theta)
        G, f = self._predict(model, t)
        wf = setpoint_window(w, t, tn)
        Gs, r, bad = self.cost.reduce(G, f, y[k - self.cost.y_window + 1 : k + 1], wf)
        z = self.cost.solve(Gs, r)
        c = s.input_polynomial(*model[1:], y, u, k)
        u_prev = u[k - 1]
        du = self.du_max
        within = None if du is None else (u_prev - du, u_prev + du)
        live = active & ~bad
        halt: dict[int, str] = {}
        clipped = np.zeros(u_prev.shape, dtype=bool)
        if tn.Nu > 1:
            z, clipped = self._bounded(Gs, r, z, c, u_prev, live, halt)
        inv = self.inverter.solve(c, z[0], u_prev, live, within)
        self.x[k] = inv.x
        z = z.copy()
        z[0] = inv.x
        yhat = matvec(G, z) + f
        halt = {**stops(active, bad, inv.u, yhat), **halt}
        return Decision(
            inv.u, inv.x, yhat[tn.N1 - 1 : tn.N2], inv.clipped | clipped, inv.fallback, halt
        )

    def x_box(self, c: Array, u_prev: Array) -> tuple[Mask, Array, Array]:
        """Bounds on the Nu decisions in x (method §6.1): ``(found, lo, hi)``, ``(Nu, S)``.

        Decision 0 is x(t): the exact image of the admissible interval inside the bounds
        and the rate limit. Decision j >= 1 is the input m = block + j − 1 samples later,
        which the rate limit keeps within ``(m + 1)·du_max`` of u(t−1); its x interval is
        taken under the current polynomial ``c`` (the approximation). ``found`` is false
        for a member without an admissible interval.
        """
        inv, du, Nu = self.inverter, self.du_max, self.tuning.Nu
        S = u_prev.shape[0]
        found = np.ones(S, dtype=bool)
        lo, hi = np.empty((Nu, S)), np.empty((Nu, S))
        for j in range(Nu):
            if du is None:
                within = None
            else:
                m = 0 if j == 0 else self.block + j - 1
                within = (u_prev - (m + 1) * du, u_prev + (m + 1) * du)
            ok, lo[j], hi[j] = inv.feasible_x(c, u_prev, *inv.limits(S, within))
            found &= ok
        return found, lo, hi

    def _bounded(
        self,
        Gs: Array,
        r: Array,
        z: Array,
        c: Array,
        u_prev: Array,
        live: Mask,
        halt: dict[int, str],
    ) -> tuple[Array, Mask]:
        """Nu > 1: the cost in x minimised over :meth:`x_box` (bounded least squares).

        Members whose unconstrained minimiser ``z`` lies in the box keep it; the others
        are solved one by one (:func:`~nlgpc.qp.box_lsq`). A member without an
        admissible interval keeps ``z``: the inverter's closest-x fallback decides.
        """
        found, lo, hi = self.x_box(c, u_prev)
        outside = live & found & ((z < lo) | (z > hi)).any(axis=0)
        clipped = np.zeros(u_prev.shape, dtype=bool)
        if not outside.any():
            return z, clipped
        z = z.copy()
        lam = np.broadcast_to(np.asarray(self.cost.lam, dtype=float), u_prev.shape)
        for i in np.flatnonzero(outside):
            try:
                # contiguous copies: a member's products do not depend on the batch's layout
                Gi, ri, li, hi_ = (np.ascontiguousarray(v[..., i]) for v in (Gs, r, lo, hi))
                zb = box_lsq(Gi, ri, float(lam[i]), li, hi_)
            except (ValueError, np.linalg.LinAlgError) as exc:
                halt[int(i)] = controller_trouble(str(exc))
                continue
            clipped[i] = not (lo[0, i] <= z[0, i] <= hi[0, i])
            z[:, i] = zb
        return z, clipped
