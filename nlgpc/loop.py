"""The closed loop of method §9 and its result.

One sample t: (1) the plant produces y(t); (2) the estimator updates θ̂ with
φ(t), y(t) unless the dead zone skips it; (3) the controller computes u(t)
from θ̂, the setpoint schedule and past data; (4) u(t) is clipped to the bounds
and held until t+1.

Signals go through an affine :class:`Scaling` between the plant's units and
the controller's (A12: the CSTR's deviation variables); the result holds both.
An output outside the plant's envelope, or a non-finite number anywhere in the
loop, stops the run and flags it (method §13): nothing escapes to the caller.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from nlgpc.controllers.base import StepRecord, Tuning
from nlgpc.estimation import Update
from nlgpc.plants.base import Plant
from nlgpc.structure import History, ModelStructure
from nlgpc.validation import check_bounds, check_float

Array = NDArray[np.float64]


class Controller(Protocol):
    """What the loop needs of a controller (:class:`~nlgpc.controllers.NLGPC`, :class:`GPC`).

    The loop reads nothing else: each step returns its :class:`StepRecord`, and the
    loop keeps the counts.
    """

    structure: ModelStructure  # the model it controls with (θ's layout, dead time)
    tuning: Tuning  # horizons (the columns of the predictions), setpoint preview
    pad_needed: int  # pre-history samples its buffers need before t = 0

    @property
    def bounds(self) -> tuple[float, float]:
        """Input bounds, controller units (checked against the loop's)."""
        ...

    def reset(self, history: History) -> None:
        """Attach to the loop's signal buffers, ready for t = 0."""
        ...

    def step(self, t: int, theta: Array, w: Array) -> StepRecord:
        """Decide u(t) from θ̂ and the setpoint schedule (controller units)."""
        ...


class Estimator(Protocol):
    """What the loop needs of an estimator (:class:`~nlgpc.estimation.RLSEstimator`)."""

    @property
    def theta(self) -> Array:
        """The current estimate θ̂."""
        ...

    trouble: str | None  # the first rejected update's reason, if any

    def start(self, structure: ModelStructure) -> None:
        """Reset to the initial state and take the structure whose regressor it builds."""
        ...

    def observe(self, y: Array, u: Array, k: int) -> Update:
        """Take sample t (buffer index ``k``); say what it did."""
        ...


@dataclass(frozen=True)
class Scaling:
    """Affine map plant units → controller units: ``c = (value − offset) / scale``."""

    y_offset: float = 0.0  # output offset, plant units
    y_scale: float = 1.0  # output unit, plant units per controller unit
    u_offset: float = 0.0  # input offset, plant units
    u_scale: float = 1.0  # input unit, plant units per controller unit

    def __post_init__(self) -> None:
        check_float("y_scale", self.y_scale, low=0.0, low_open=True)
        check_float("u_scale", self.u_scale, low=0.0, low_open=True)

    def y_to(self, y: ArrayLike) -> Any:
        return (np.asarray(y, dtype=float) - self.y_offset) / self.y_scale

    def u_to(self, u: ArrayLike) -> Any:
        return (np.asarray(u, dtype=float) - self.u_offset) / self.u_scale

    def u_from(self, u: ArrayLike) -> Any:
        return np.asarray(u, dtype=float) * self.u_scale + self.u_offset


@dataclass
class Result:
    """One closed-loop run; arrays have time on axis 0 and stop where the run stopped.

    Attributes
    ----------
    t, w, y, u
        Sample index, setpoint, output and input in plant units.
    x
        Signal driving the controller's linear model (NLGPC: realised pseudo-input;
        GPC: u), controller units.
    yhat
        Predictions ŷ(t+N1) … ŷ(t+N2) made at sample t, controller units.
    theta
        θ̂ used at sample t (after that sample's update).
    param_names
        Names of θ's entries.
    unstable
        The run was stopped (output outside the envelope or non-finite numbers).
    unstable_at
        The sample where it stopped, or -1.
    reason
        Why it stopped ("" if it ran to the end).
    counters
        Estimator updates and skips, x clips, root-rule fallbacks, and ``saturated``
        (samples at an input bound, counted in controller units).
    horizon
        ``(N1, N2)`` of the controller's cost: the columns of ``yhat``.
    samples
        Length of the setpoint schedule (the run's intended length).
    schedule
        The whole setpoint schedule, plant units (``w`` is its part that ran).
    d, preview
        The controller's dead time and whether it previewed the setpoint (A17),
        which fix the metrics' offset windows (method §13).
    dead_zone
        Per sample: the estimator's update was skipped by the dead zone (A8);
        None for a fixed-model run.
    true_theta
        The plant's parameters in the controller's structure, if they match.
    bounds
        Input bounds, plant units.
    """

    t: Array
    w: Array
    y: Array
    u: Array
    x: Array
    yhat: Array
    theta: Array
    param_names: list[str]
    horizon: tuple[int, int]
    samples: int
    unstable: bool = False
    unstable_at: int = -1
    reason: str = ""
    counters: dict[str, int] = field(default_factory=dict)
    true_theta: Array | None = None
    bounds: tuple[float, float] = (-np.inf, np.inf)
    schedule: Array | None = None
    d: int = 0
    preview: bool = True
    dead_zone: NDArray[np.bool_] | None = None

    def __post_init__(self) -> None:
        if self.schedule is None:  # a hand-built result that ran to the end
            self.schedule = np.asarray(self.w, dtype=float).copy()

    def to_frame(self) -> pd.DataFrame:
        """One row per sample: ``t, w, y, u, x, yhat_<i>…, <θ names>…``."""
        cols: dict[str, Array] = {"t": self.t, "w": self.w, "y": self.y, "u": self.u, "x": self.x}
        for j, i in enumerate(range(self.horizon[0], self.horizon[1] + 1)):
            cols[f"yhat_{i}"] = self.yhat[:, j]
        for j, name in enumerate(self.param_names):
            cols[f"theta_{name}"] = self.theta[:, j]
        return pd.DataFrame(cols)


def check_loop_inputs(
    controller: Any, w: ArrayLike, bounds: tuple[float, float], scaling: Scaling
) -> tuple[Array, tuple[float, float], tuple[float, float]]:
    """Validate a loop's setpoints and bounds (single and batched loops alike).

    Returns ``w`` as a float array, the bounds in plant units and in controller
    units; the controller's own bounds must be the latter.
    """
    lo, hi = check_bounds("bounds", bounds)
    w = np.asarray(w, dtype=float)
    if w.ndim != 1 or w.size < 1 or not np.all(np.isfinite(w)):
        raise ValueError("w: must be a non-empty 1-D array of finite setpoints")
    b_lo, b_hi = sorted(float(v) for v in scaling.u_to([lo, hi]))
    c_lo, c_hi = controller.bounds
    if not np.allclose([c_lo, c_hi], [b_lo, b_hi], rtol=1e-12, atol=1e-12):
        raise ValueError(
            f"bounds: must be the controller's input bounds in plant units; the controller has "
            f"[{c_lo:g}, {c_hi:g}] (controller units), these scale to [{b_lo:g}, {b_hi:g}]"
        )
    return w, (lo, hi), (b_lo, b_hi)


def run_closed_loop(
    plant: Plant,
    controller: Controller,
    w: ArrayLike,
    *,
    rng: np.random.Generator,
    bounds: tuple[float, float],
    estimator: Estimator | None = None,
    theta: ArrayLike | None = None,
    scaling: Scaling = Scaling(),
    u_init: float | None = None,
    y_init: float | None = None,
    true_theta: ArrayLike | None = None,
) -> Result:
    """Run the closed loop over the setpoint schedule ``w`` (plant units, one per sample).

    Parameters
    ----------
    plant
        The simulated process.
    controller
        NLGPC or GPC, not yet reset.
    w
        Setpoint per sample; its length is the number of samples.
    rng
        Source of every random number in the run (the plant's noise).
    bounds
        Input bounds in plant units.
    estimator
        Adaptive run: θ̂ from this estimator, updated each sample.
    theta
        Fixed-model run: these parameters (e.g. the plant's true ones). Exactly
        one of ``estimator`` and ``theta`` is given.
    scaling
        Plant units → controller units.
    u_init, y_init
        The plant at rest before t = 0 (plant units); ``None`` takes the plant's
        ``u_rest``/``y_rest`` (0 if it has none; y(0) for ``y_init``).
    true_theta
        The plant's parameters in the controller's structure, for the metrics.
    """
    if (estimator is None) == (theta is None):
        raise ValueError("estimator: give exactly one of estimator (adaptive) or theta (fixed)")
    w, (lo, hi), (b_lo, b_hi) = check_loop_inputs(controller, w, bounds, scaling)
    s = controller.structure
    npar = s.n_params
    if estimator is not None:
        estimator.start(s)  # every run starts from the estimator's initial state
    th_fixed = None if theta is None else np.asarray(theta, dtype=float)
    if th_fixed is not None and (th_fixed.shape != (npar,) or not np.all(np.isfinite(th_fixed))):
        raise ValueError(
            f"theta: must be {npar} finite numbers for the structure, got {th_fixed.tolist()}"
        )
    n = w.size
    w_c = scaling.y_to(w)

    y0 = plant.reset(rng)
    if u_init is None:
        u_init = float(plant.u_rest)
    if y_init is None:
        y_init = float(plant.y_rest)
    h = History(n, controller.pad_needed, float(scaling.y_to(y_init)), float(scaling.u_to(u_init)))
    controller.reset(h)

    tn = controller.tuning
    nh = tn.N2 - tn.N1 + 1
    Y, U, X = np.empty(n), np.empty(n), np.empty(n)
    YH, TH = np.empty((n, nh)), np.empty((n, npar))
    DZ = np.zeros(n, dtype=bool)
    env_lo, env_hi = plant.envelope
    stop, reason = n, ""
    n_sat = n_clips = 0
    fallbacks: dict[str, int] = {}
    done = [0, 0, 0, 0]  # estimator calls by Update code
    DEAD_ZONE = Update.DEAD_ZONE
    u_phys = float(u_init)
    for t in range(n):
        try:
            y = y0 if t == 0 else plant.step(u_phys)
        except ValueError as exc:
            stop, reason = t, f"the plant rejected the input {u_phys:.6g}: {exc}"
            break
        if not (np.isfinite(y) and env_lo <= y <= env_hi):
            stop, reason = t, f"output {y:.6g} left the envelope [{env_lo:g}, {env_hi:g}]"
            break
        k = h.index(t)
        h.y[k] = (y - scaling.y_offset) / scaling.y_scale
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                if estimator is not None:
                    done_t = estimator.observe(h.y, h.u, k)
                    done[done_t] += 1
                    DZ[t] = done_t is DEAD_ZONE
                    th = estimator.theta
                else:
                    assert th_fixed is not None  # exactly one of estimator and theta is given
                    th = th_fixed
                rec = controller.step(t, th, w_c)
        except (FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError) as exc:
            stop, reason = t, f"numerical trouble in the controller: {exc}"
            break
        u_c = rec.u
        if not np.isfinite(u_c):
            stop, reason = t, "the controller returned a non-finite input"
            break
        n_clips += rec.clipped
        if rec.fallback:
            fallbacks[rec.fallback] = fallbacks.get(rec.fallback, 0) + 1
        u_c = min(max(u_c, b_lo), b_hi)
        h.u[k] = u_c
        u_phys = float(u_c * scaling.u_scale + scaling.u_offset)
        n_sat += u_c <= b_lo or u_c >= b_hi
        Y[t], U[t], X[t] = y, u_phys, rec.x
        YH[t], TH[t] = rec.yhat, th
    counters = {
        "x_clips": int(n_clips),
        "fallbacks": sum(fallbacks.values()),
        "saturated": int(n_sat),
    }
    for kind, cnt in fallbacks.items():
        counters[f"fallback_{kind}"] = cnt
    if estimator is not None:
        counters.update(
            updates=done[Update.APPLIED],
            dead_zone_skips=done[Update.DEAD_ZONE],
            rejected_updates=done[Update.REJECTED],
        )
        if estimator.trouble and not reason:
            reason = f"estimator: {estimator.trouble}"
    return Result(
        t=np.arange(stop),
        w=w[:stop].copy(),
        y=Y[:stop],
        u=U[:stop],
        x=X[:stop],
        yhat=YH[:stop],
        theta=TH[:stop],
        param_names=s.param_names,
        horizon=(tn.N1, tn.N2),
        samples=n,
        unstable=stop < n,
        unstable_at=stop if stop < n else -1,
        reason=reason,
        counters=counters,
        true_theta=None if true_theta is None else np.asarray(true_theta, dtype=float),
        bounds=(lo, hi),
        schedule=w.copy(),
        d=s.d,
        preview=tn.preview,
        dead_zone=None if estimator is None else DZ[:stop],
    )
