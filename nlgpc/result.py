"""What a closed-loop run produced: :class:`Result` (one run) and :class:`BatchResult`
(S members at once, method §9; member i is ``member(i)``), and why a run stops: the
sentences of :attr:`Result.reason`, each defined once at the end of this module."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from numpy.typing import NDArray

Array = NDArray[np.float64]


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
    p_trace, p_cond
        Per sample: trace and condition number of the estimator's covariance P after
        the sample's update (method §14; NaN without UD factors, e.g. a fixed model,
        and ``p_cond`` also when the run did not record it).
    dtheta
        Per sample: ‖θ̂(t) − θ̂(t−1)‖₂, θ̂(−1) the estimator's start (0 for a fixed model).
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
    p_trace: Array | None = None
    p_cond: Array | None = None
    dtheta: Array | None = None

    def __post_init__(self) -> None:
        if self.schedule is None:  # a hand-built result that ran to the end
            self.schedule = np.asarray(self.w, dtype=float).copy()

    def to_frame(self) -> pd.DataFrame:
        """One row per sample: ``t, w, y, u, x, yhat_<i>…, theta_<name>…`` and the estimator's
        health ``p_trace, p_cond, dead_zone, dtheta`` (method §14)."""
        cols: dict[str, Array] = {"t": self.t, "w": self.w, "y": self.y, "u": self.u, "x": self.x}
        for j, i in enumerate(range(self.horizon[0], self.horizon[1] + 1)):
            cols[f"yhat_{i}"] = self.yhat[:, j]
        for j, name in enumerate(self.param_names):
            cols[f"theta_{name}"] = self.theta[:, j]
        n = self.t.size
        nan = np.full(n, np.nan)
        cols["p_trace"] = nan if self.p_trace is None else self.p_trace
        cols["p_cond"] = nan if self.p_cond is None else self.p_cond
        dz = np.zeros(n, dtype=bool) if self.dead_zone is None else self.dead_zone
        cols["dead_zone"] = dz.astype(np.int64)
        cols["dtheta"] = nan if self.dtheta is None else self.dtheta
        return pd.DataFrame(cols)


@dataclass
class BatchResult:
    """S closed-loop runs of one structure; member i is ``member(i)``.

    Arrays have time on axis 0 and the members on the last axis; a member's
    samples from ``stop[i]`` on are NaN (it was frozen there).
    """

    w: Array  # (samples,) setpoint schedule, plant units
    y: Array  # (samples, S) plant units
    u: Array  # (samples, S) plant units
    x: Array  # (samples, S) controller units
    yhat: Array  # (samples, N2 − N1 + 1, S)
    theta: Array  # (samples, n_params, S)
    stop: NDArray[np.int64]  # (S,) samples each member ran
    reason: list[str]
    counters: dict[str, NDArray[np.int64]]  # name → (S,)
    param_names: list[str]
    horizon: tuple[int, int]
    bounds: tuple[float, float]
    d: int = 0
    preview: bool = True
    dead_zone: NDArray[np.bool_] | None = None  # (samples, S)
    true_theta: Array | None = None
    p_trace: Array | None = None  # (samples, S)
    p_cond: Array | None = None  # (samples, S)
    dtheta: Array | None = None  # (samples, S)
    extra: dict[str, object] = field(default_factory=dict)

    @property
    def size(self) -> int:
        """Number of members S."""
        return int(self.stop.size)

    @property
    def samples(self) -> int:
        """Length of the setpoint schedule."""
        return int(self.w.size)

    @property
    def unstable(self) -> NDArray[np.bool_]:
        """Per member: the run was stopped before the end."""
        return self.stop < self.samples

    def member(self, i: int) -> Result:
        """Member i as a :class:`Result` (the single run with its Generator)."""
        n = int(self.stop[i])
        counters = {}
        for name, vals in self.counters.items():
            if name.startswith("fallback_") and vals[i] == 0:
                continue  # the single run lists only the kinds that occurred
            counters[name] = int(vals[i])
        return Result(
            t=np.arange(n),
            w=self.w[:n].copy(),
            y=self.y[:n, i].copy(),
            u=self.u[:n, i].copy(),
            x=self.x[:n, i].copy(),
            yhat=self.yhat[:n, :, i].copy(),
            theta=self.theta[:n, :, i].copy(),
            param_names=list(self.param_names),
            horizon=self.horizon,
            samples=self.samples,
            unstable=n < self.samples,
            unstable_at=n if n < self.samples else -1,
            reason=self.reason[i],
            counters=counters,
            true_theta=None if self.true_theta is None else self.true_theta.copy(),
            bounds=self.bounds,
            schedule=self.w.copy(),
            d=self.d,
            preview=self.preview,
            dead_zone=None if self.dead_zone is None else self.dead_zone[:n, i].copy(),
            p_trace=None if self.p_trace is None else self.p_trace[:n, i].copy(),
            p_cond=None if self.p_cond is None else self.p_cond[:n, i].copy(),
            dtheta=None if self.dtheta is None else self.dtheta[:n, i].copy(),
        )

    def members(self) -> list[Result]:
        """Every member's :class:`Result`, in order."""
        return [self.member(i) for i in range(self.size)]


# --- why a run stops, or its estimator is flagged: every reason, defined once ---------------
#
# A member of the loop (method §9) is stopped at the first sample where one of these
# happens (method §13); :attr:`nlgpc.loop.Result.reason` holds the sentence, and the
# metrics' run status reads its first word (``estimator`` for an estimator's trouble).

ESTIMATOR = "estimator"  # the first word of an estimator's trouble
NON_FINITE_INPUT = "the controller returned a non-finite input"


def plant_rejected(u: float, why: str) -> str:
    """The plant refused the input ``u`` (plant units), for the reason ``why``."""
    return f"the plant rejected the input {u:.6g}: {why}"


def left_envelope(y: float, envelope: tuple[float, float]) -> str:
    """The output ``y`` (plant units) is outside the plant's envelope, or not finite."""
    return f"output {y:.6g} left the envelope [{envelope[0]:g}, {envelope[1]:g}]"


def controller_trouble(what: str) -> str:
    """The controller's numbers went wrong (an exception's message, or what is non-finite)."""
    return f"numerical trouble in the controller: {what}"


def estimator_trouble(what: str) -> str:
    """The estimator rejected an update (the run goes on; the status says ``estimator``)."""
    return f"{ESTIMATOR}: {what}"


NON_FINITE_COST = controller_trouble("non-finite predictions in the cost")
NON_FINITE_PREDICTIONS = controller_trouble("non-finite predictions")
