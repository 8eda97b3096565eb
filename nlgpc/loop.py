"""The closed loop of method §9, for S members at once; a single run is a batch of one.

One sample t, for every member still running: (1) the plant produces y(t); (2) the
estimator updates θ̂ with φ(t), y(t) unless the dead zone skips it; (3) the
controller computes u(t) from θ̂, the setpoint schedule and past data; (4) u(t) is
clipped to the bounds and held until t+1.

Members differ only in their random streams (one Generator each) and, optionally,
in the control weight λ and the forgetting factor λ_f. Every array has the members
on its *last* axis (time, when there is one, on axis 0): a signal buffer is
``(samples, S)``, θ̂ ``(n_params, S)``. A member's numbers do not depend on the
other members (every sum runs in a fixed order).

Signals go through an affine :class:`Scaling` between the plant's units and the
controller's (A12: the CSTR's deviation variables); the result holds both. A member
whose output leaves the plant's envelope, whose plant refuses its input, or whose
numbers stop being finite is stopped and flagged there (method §13, the reasons of
:mod:`nlgpc.result`); the others go on, and nothing escapes to the caller.

The package's plants, estimator and controllers (NLGPC, GPC) are vectorised over
the members; NMPC and a user's own plant, controller or estimator run as one copy
per member (:mod:`nlgpc.members`).

    res = run_batch(plant, controller, w, rngs=[np.random.default_rng(s) for s in seeds],
                    bounds=(-100, 100), estimator=est)
    res.member(3)  # the Result of the fourth member
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nlgpc.controllers.base import Decision, StepRecord, Tuning
from nlgpc.estimation import DEAD_ZONE, Update
from nlgpc.health import covariance_health, covariance_trace
from nlgpc.members import EachController, EachEstimator, EachPlant
from nlgpc.plants.base import Plant, check_generators
from nlgpc.result import BatchResult, Result, estimator_trouble, left_envelope, plant_rejected
from nlgpc.structure import History, ModelStructure
from nlgpc.validation import check_bounds, check_float

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]

__all__ = [
    "BatchResult",
    "Controller",
    "Estimator",
    "Law",
    "LoopCore",
    "Result",
    "Scaling",
    "check_loop_inputs",
    "run_batch",
    "run_closed_loop",
]


@runtime_checkable
class Law(Protocol):
    """A controller that decides for every member at once (:class:`~nlgpc.controllers.NLGPC`,
    :class:`~nlgpc.controllers.GPC`)."""

    structure: ModelStructure  # the model it controls with (θ's layout, dead time)
    tuning: Tuning  # horizons (the columns of the predictions), setpoint preview
    pad_needed: int  # pre-history samples its buffers need before t = 0
    fallbacks: tuple[str, ...]  # the kinds of its Decision.fallback codes

    @property
    def bounds(self) -> tuple[float, float]:
        """Input bounds, controller units (checked against the loop's)."""
        ...

    def start(self, y: Array, u: Array, lam: Array | None = None) -> None:
        """Attach to the loop's buffers ``(length, S)``; ``lam``: per-member weights λ."""
        ...

    def step(self, t: int, theta: Array, w: Array, active: Mask) -> Decision:
        """Decide u(t) of every member from θ̂ ``(n_params, S)`` and the setpoints ``w``."""
        ...


class Controller(Protocol):
    """A controller that decides for one loop (:class:`~nlgpc.controllers.NMPC`, a user's own);
    the loop runs one copy per member."""

    structure: ModelStructure
    tuning: Tuning
    pad_needed: int

    @property
    def bounds(self) -> tuple[float, float]:
        """Input bounds, controller units."""
        ...

    def reset(self, history: History) -> None:
        """Attach to one member's signal buffers, ready for t = 0."""
        ...

    def step(self, t: int, theta: Array, w: Array) -> StepRecord:
        """Decide u(t) from θ̂ ``(n_params,)`` and the setpoint schedule (controller units)."""
        ...


class Estimator(Protocol):
    """A one-loop estimator of the user's own (the package's is
    :class:`~nlgpc.estimation.RLSEstimator`); the loop runs one copy per member."""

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


def check_loop_inputs(
    controller: Any, w: ArrayLike, bounds: tuple[float, float], scaling: Scaling
) -> tuple[Array, tuple[float, float], tuple[float, float]]:
    """Validate a loop's setpoints and bounds.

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


class LoopCore:
    """The closed loop's one sample after the plant (method §9 steps 2–4), for S members.

    :func:`run_batch` calls :meth:`sample` once per sample with the plant's outputs;
    :class:`~nlgpc.online.OnlineController` calls it with the output a user measured.
    There is one copy of the algorithm: both loops are this object.

    Parameters
    ----------
    controller
        NLGPC, GPC (a :class:`Law`) or any one-loop :class:`Controller`.
    S
        Number of members.
    estimator, theta
        Exactly one: an estimator (adaptive) or fixed parameters θ (``(n_params,)``).
    forgetting
        Per-member forgetting factors ``(S,)`` (an :class:`~nlgpc.estimation.RLSEstimator`).
    """

    def __init__(
        self,
        controller: Law | Controller,
        S: int,
        *,
        estimator: Any = None,
        theta: ArrayLike | None = None,
        forgetting: Array | None = None,
    ) -> None:
        if (estimator is None) == (theta is None):
            raise ValueError("estimator: give exactly one of estimator (adaptive) or theta (fixed)")
        s = controller.structure
        npar = s.n_params
        self.structure = s
        self.estimator: Any
        if estimator is None:
            self.estimator = None
            th = np.asarray(theta, dtype=float)
            if th.shape != (npar,) or not np.all(np.isfinite(th)):
                raise ValueError(
                    f"theta: must be {npar} finite numbers for the structure, got {th.tolist()}"
                )
            self.theta = np.repeat(th[:, None], S, axis=1)
        elif hasattr(estimator, "members"):
            self.estimator = estimator.members(s, S, forgetting)
        elif forgetting is not None:
            raise ValueError("forgetting: per-member factors need an RLSEstimator")
        else:
            self.estimator = EachEstimator(estimator, s, S)
        self.controller: Any = (
            controller if isinstance(controller, Law) else EachController(controller)
        )
        self.S = S
        self.pad = int(self.controller.pad_needed)
        start = self.theta if self.estimator is None else self.estimator.theta
        self.theta0 = np.array(start, dtype=float)  # θ̂ before t = 0, ``(n_params, S)``
        self.has_ud = self.estimator is not None and hasattr(self.estimator, "D")

    def covariance(self, cond: bool = True) -> tuple[Array, Array]:
        """Trace and condition number of each member's covariance P now (NaN where the
        estimator has no UD factors; the condition number also when ``cond`` is false,
        as it costs an SVD per member)."""
        nan = np.full(self.S, np.nan)
        if not self.has_ud:
            return nan, nan
        est = self.estimator
        if cond:
            return covariance_health(est.U, est.D)
        return covariance_trace(est.U, est.D), nan

    def start(
        self,
        samples: int,
        scaling: Scaling,
        y_init: float,
        u_init: float,
        c_bounds: tuple[float, float],
        lam: Array | None = None,
    ) -> None:
        """Allocate the signal buffers for ``samples`` samples (the plant at rest before
        t = 0, plant units) and attach the controller; ``c_bounds``: controller units."""
        S, pad = self.S, self.pad
        self.scaling = scaling
        self.b_lo, self.b_hi = c_bounds
        self.Hy = np.full((pad + samples + 1, S), float(scaling.y_to(y_init)))
        self.Hu = np.full((pad + samples + 1, S), float(scaling.u_to(u_init)))
        self.controller.start(self.Hy, self.Hu, lam)

    def sample(
        self, t: int, y: Array, w_c: Array, active: Mask
    ) -> tuple[Array, Decision, NDArray[np.int8] | None]:
        """Sample t after the plant: record y(t) (plant units, ``(S,)``), update θ̂ (the
        estimator's :class:`~nlgpc.estimation.Update` codes, or None for a fixed model),
        decide and clip u(t). Returns u(t) in plant units, the decision and the codes;
        :attr:`theta` is the θ̂ the decision used."""
        sc = self.scaling
        k = self.pad + t
        self.Hy[k] = (y - sc.y_offset) / sc.y_scale
        status = None
        if self.estimator is not None:
            status = self.estimator.observe(self.Hy, self.Hu, k, active)
            self.theta = self.estimator.theta
        dec = self.controller.step(t, self.theta, w_c, active)
        u_c = np.minimum(np.maximum(dec.u, self.b_lo), self.b_hi)
        self.Hu[k] = u_c
        return u_c * sc.u_scale + sc.u_offset, dec, status


def run_closed_loop(
    plant: Plant,
    controller: Law | Controller,
    w: ArrayLike,
    *,
    rng: np.random.Generator,
    bounds: tuple[float, float],
    estimator: Any = None,
    theta: ArrayLike | None = None,
    scaling: Scaling = Scaling(),
    u_init: float | None = None,
    y_init: float | None = None,
    true_theta: ArrayLike | None = None,
    health: bool = True,
) -> Result:
    """Run the closed loop over the setpoint schedule ``w`` (plant units, one per sample).

    The run is the one member of :func:`run_batch` with ``rngs=[rng]``.

    Parameters
    ----------
    plant
        The simulated process.
    controller
        NLGPC, GPC, NMPC or any :class:`Controller`.
    w
        Setpoint per sample; its length is the number of samples.
    rng
        Source of every random number in the run (the plant's noise).
    bounds
        Input bounds in plant units.
    estimator
        Adaptive run: θ̂ from this estimator (:class:`~nlgpc.estimation.RLSEstimator`),
        updated each sample.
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
    health
        Record the covariance's condition number per sample (an SVD per sample;
        the trace, the dead zone and ‖Δθ̂‖ are always recorded).
    """
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng: must be a numpy.random.Generator, got {rng!r}")
    return run_batch(
        plant, controller, w, rngs=[rng], bounds=bounds, estimator=estimator, theta=theta,
        scaling=scaling, u_init=u_init, y_init=y_init, true_theta=true_theta, health=health,
    ).member(0)  # fmt: skip


def run_batch(
    plant: Plant,
    controller: Law | Controller,
    w: ArrayLike,
    *,
    rngs: Sequence[np.random.Generator],
    bounds: tuple[float, float],
    estimator: Any = None,
    theta: ArrayLike | None = None,
    scaling: Scaling = Scaling(),
    u_init: float | None = None,
    y_init: float | None = None,
    true_theta: ArrayLike | None = None,
    lam: ArrayLike | None = None,
    forgetting: ArrayLike | None = None,
    health: bool = False,
) -> BatchResult:
    """Run ``len(rngs)`` closed loops of one configuration at once.

    The arguments are those of :func:`run_closed_loop`, with one Generator per
    member, plus optional per-member numeric tunings: ``lam`` (the controller's
    weight λ, NLGPC and GPC) and ``forgetting`` (the estimator's λ_f), each ``(S,)``.
    ``health`` is off by default here: the condition numbers cost an SVD per member
    and sample (NaN when off).
    """
    rngs = check_generators(rngs)
    S = len(rngs)
    lam_m = _per_member("lam", lam, S, low=0.0, low_open=False)
    ff_m = _per_member("forgetting", forgetting, S, low=0.0, low_open=True)
    w, (lo, hi), (b_lo, b_hi) = check_loop_inputs(controller, w, bounds, scaling)
    core = LoopCore(controller, S, estimator=estimator, theta=theta, forgetting=ff_m)
    s, ctl, est = core.structure, core.controller, core.estimator
    npar = s.n_params
    n = w.size
    w_c = scaling.y_to(w)
    pl = plant.members(rngs, n) if hasattr(plant, "members") else EachPlant(plant, rngs)
    if u_init is None:
        u_init = float(getattr(plant, "u_rest", 0.0))
    if y_init is None:
        y_init = float(getattr(plant, "y_rest", pl.y0[0]))
    core.start(n, scaling, y_init, u_init, (b_lo, b_hi), lam_m)
    pad, Hu = core.pad, core.Hu

    tn = ctl.tuning
    Y, U, X = np.empty((n, S)), np.empty((n, S)), np.empty((n, S))
    YH = np.empty((n, tn.N2 - tn.N1 + 1, S))
    TH = np.empty((n, npar, S))
    DZ = np.zeros((n, S), dtype=bool)
    CL = np.zeros((n, S), dtype=bool)  # x(t) was clipped
    FB = np.zeros((n, S), dtype=np.int8)  # the x → u rule's fallback code
    PT, PC = np.full((n, S), np.nan), np.full((n, S), np.nan)  # trace, cond of P
    stop = np.full(S, n, dtype=np.int64)
    reason = [""] * S
    active = np.ones(S, dtype=bool)
    envelope = plant.envelope

    def halt(t: int, why: dict[int, str]) -> None:
        for i, msg in why.items():
            if active[i]:
                stop[i], reason[i] = t, msg
                active[i] = False

    u_phys = np.full(S, float(u_init))
    y = pl.y0
    with np.errstate(all="ignore"):
        for t in range(n):
            if t:
                y, refused = pl.step(u_phys, active)
                halt(t, {i: plant_rejected(u_phys[i], m) for i, m in refused.items()})
            out = active & ~(np.isfinite(y) & (y >= envelope[0]) & (y <= envelope[1]))
            halt(t, {int(i): left_envelope(y[i], envelope) for i in np.flatnonzero(out)})
            if not active.any():
                break
            u_phys, dec, status = core.sample(t, y, w_c, active)
            halt(t, dec.stops)
            if status is not None:
                DZ[t] = status == DEAD_ZONE
                if core.has_ud:
                    PT[t], PC[t] = core.covariance(health)
            Y[t], U[t], X[t], YH[t], TH[t] = y, u_phys, dec.model_input, dec.yhat, core.theta
            CL[t], FB[t] = dec.clipped, dec.fallback
    # a member's samples from its stop on are NaN (it was frozen there) and count for nothing
    ran = np.arange(n)[:, None] < stop[None, :]
    for arr in (Y, U, X):
        arr[~ran] = np.nan
    YH[~np.broadcast_to(ran[:, None], YH.shape)] = np.nan
    TH[~np.broadcast_to(ran[:, None], TH.shape)] = np.nan
    DZ &= ran
    # ‖θ̂(t) − θ̂(t−1)‖ from θ̂(−1) = the start
    DTH = np.sqrt((np.diff(TH, axis=0, prepend=core.theta0[None]) ** 2).sum(axis=1))
    for arr in (PT, PC, DTH):
        arr[~ran] = np.nan
    u_c = Hu[pad : pad + n]
    counters: dict[str, NDArray[np.int64]] = {
        "x_clips": (CL & ran).sum(axis=0),
        "fallbacks": ((FB > 0) & ran).sum(axis=0),
        "saturated": (((u_c <= b_lo) | (u_c >= b_hi)) & ran).sum(axis=0),
    }
    for code, kind in enumerate(ctl.fallbacks, start=1):
        counters[f"fallback_{kind}"] = ((code == FB) & ran).sum(axis=0)
    if est is not None:
        counters.update(
            updates=est.n_updates.copy(),
            dead_zone_skips=est.n_dead_zone.copy(),
            rejected_updates=est.n_rejected.copy(),
        )
        for i, trouble in enumerate(est.trouble):
            if trouble and not reason[i]:
                reason[i] = estimator_trouble(trouble)
    return BatchResult(
        w=w.copy(),
        y=Y,
        u=U,
        x=X,
        yhat=YH,
        theta=TH,
        stop=stop,
        reason=reason,
        counters=counters,
        param_names=s.param_names,
        horizon=(tn.N1, tn.N2),
        bounds=(lo, hi),
        d=s.d,
        preview=tn.preview,
        dead_zone=None if est is None else DZ,
        true_theta=None if true_theta is None else np.asarray(true_theta, dtype=float),
        p_trace=PT,
        p_cond=PC,
        dtheta=DTH,
    )


def _per_member(
    name: str, v: ArrayLike | None, S: int, *, low: float, low_open: bool
) -> Array | None:
    """A per-member tuning: S finite numbers above ``low`` (and at most 1 for λ_f)."""
    if v is None:
        return None
    a = np.asarray(v, dtype=float)
    high = 1.0 if name == "forgetting" else np.inf
    bad = a.shape != (S,) or not np.all(np.isfinite(a))
    if not bad:
        bad = bool(np.any(a <= low if low_open else a < low) or np.any(a > high))
    if bad:
        where = f"({low:g}, 1]" if name == "forgetting" else f"[{low:g}, inf)"
        hint = "; λ = inf is refused: 0 for no weight, a large finite value to penalise" * (
            name == "lam"
        )
        raise ValueError(f"{name}: must be {S} finite numbers in {where}, one per member{hint}")
    return a
