"""NLGPC (or GPC, NMPC) on a process of one's own: one object, one call per sample.

:class:`OnlineController` is the closed loop of method §9 without the simulated
plant: the user measures y(t), calls :meth:`OnlineController.step` and applies the
returned u(t) until the next sample. Each call is the batch loop's own sample
(:class:`~nlgpc.loop.LoopCore`), so driving a plant with it gives the numbers of
:func:`~nlgpc.run_closed_loop` bit for bit.

    ctl = OnlineController(NLGPC(s, Tuning(), Inverter((0, 10))), bounds=(0, 10),
                           estimator=RLSEstimator(s.initial_theta()))
    for t in range(n):
        u = ctl.step(y_measured, w)     # apply u until the next sample
    saved = ctl.state()                 # JSON-able; OnlineController.from_state(saved, ...)

The estimator's state (θ̂, the UD factors of P, the counters) lives on the object.
:meth:`~OnlineController.state` saves it with the log of the samples taken;
:meth:`~OnlineController.from_state` rebuilds the controller by replaying that log
(exact for any controller, also one with a warm start such as NMPC) and checks the
replayed θ̂ against the saved one.
"""

from __future__ import annotations

import copy
import json
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nlgpc.estimation import Update
from nlgpc.loop import Controller, Law, LoopCore, Scaling, check_loop_inputs
from nlgpc.validation import check_int

Array = NDArray[np.float64]

__all__ = ["ControllerStopped", "OnlineController"]

STATE_FORMAT = "nlgpc.online/1"
_ONE = np.ones(1, dtype=bool)


class ControllerStopped(RuntimeError):
    """The controller's numbers went wrong (non-finite cost, input or predictions); the
    loop cannot go on until :meth:`OnlineController.reset`."""


class OnlineController:
    """A predictive controller with its estimator, advanced one sample per :meth:`step`.

    Parameters
    ----------
    controller
        :class:`~nlgpc.NLGPC`, :class:`~nlgpc.GPC`, :class:`~nlgpc.NMPC` or any
        :class:`~nlgpc.loop.Controller`, built for ``bounds`` in controller units.
        The object keeps its own copy.
    bounds
        Input bounds, plant units (the controller's, scaled).
    estimator
        Adaptive: the estimator's settings and start θ0
        (:class:`~nlgpc.RLSEstimator`); a copy is kept.
    theta
        Fixed model: these parameters. Exactly one of ``estimator`` and ``theta``.
    scaling
        Plant units → controller units (e.g. deviation variables); None: the identity.
    u_init, y_init
        The process at rest before t = 0, plant units; ``y_init=None`` takes the
        first measured y.
    envelope
        ``(low, high)``: the outputs and setpoints the controller accepts, plant units.
    capacity
        Samples the buffers hold before they are reallocated (doubled, by replaying
        the log); a performance setting only.

    Notes
    -----
    A bad input (non-finite or outside the envelope y or w, a preview of the wrong
    length) raises ``ValueError`` and leaves the state unchanged. When the
    controller's numbers go wrong, :meth:`step` raises :class:`ControllerStopped`
    (the batch loop stops that member there), and so does every later call until
    :meth:`reset`.
    """

    def __init__(
        self,
        controller: Law | Controller,
        *,
        bounds: tuple[float, float],
        estimator: Any = None,
        theta: ArrayLike | None = None,
        scaling: Scaling | None = None,
        u_init: float = 0.0,
        y_init: float | None = None,
        envelope: tuple[float, float] = (-math.inf, math.inf),
        capacity: int = 1024,
    ) -> None:
        scaling = Scaling() if scaling is None else scaling
        _, self.bounds, self._c_bounds = check_loop_inputs(controller, [0.0], bounds, scaling)
        lo, hi = (float(v) for v in envelope)
        if not lo < hi or math.isnan(lo) or math.isnan(hi):
            raise ValueError(f"envelope: must be (low, high) with low < high, got {envelope!r}")
        self.envelope = (lo, hi)
        self._u_init = self._finite("u_init", u_init)
        self._y_init = None if y_init is None else self._finite("y_init", y_init)
        self._capacity0 = check_int("capacity", capacity, minimum=1)
        self.scaling = scaling
        self._template = copy.deepcopy(controller)
        self._estimator = copy.deepcopy(estimator)
        self._theta = None if theta is None else np.asarray(theta, dtype=float).copy()
        tn = controller.tuning
        self.n_preview = tn.N2  # a preview is w(t+1) … w(t+N2)
        LoopCore(self._template, 1, estimator=self._estimator, theta=self._theta)  # check them
        self.reset()

    # ---------------------------------------------------------------- public
    def reset(self) -> None:
        """Back to t = 0: the estimator's start, empty buffers, no log."""
        self._core = LoopCore(
            copy.deepcopy(self._template), 1, estimator=self._estimator, theta=self._theta
        )
        self._capacity = self._capacity0
        self._w = np.empty(0)
        self._started = False
        self._log: list[tuple[float, float, list[float] | None]] = []
        self.stopped = ""
        self.u = math.nan
        self.last: dict[str, Any] = {}

    @property
    def t(self) -> int:
        """The number of samples taken: the next :meth:`step` is sample ``t``."""
        return len(self._log)

    def step(self, y: float, w: float, preview: ArrayLike | None = None) -> float:
        """Take the measured output y(t) and the setpoint w(t); return u(t) (plant units).

        ``preview``: the future setpoints w(t+1) … w(t+N2) when they are known
        (used when the tuning previews them, A17); ``None`` holds w(t).
        """
        if self.stopped:
            raise ControllerStopped(f"step: the controller stopped ({self.stopped}); call reset()")
        y = self._in_envelope("y", y)
        w = self._in_envelope("w", w)
        pv = self._preview(preview)
        u = self._advance(y, w, pv)
        self._log.append((y, w, pv))
        if self.stopped:
            raise ControllerStopped(f"step: sample {self.t - 1}: {self.stopped}")
        return u

    @property
    def theta(self) -> Array:
        """θ̂ used by the last decision (the start θ0 before the first step)."""
        if self._started:
            return self._core.theta[:, 0].copy()
        est = self._core.estimator
        return (est.theta if est is not None else self._core.theta)[:, 0].copy()

    @property
    def P(self) -> Array | None:
        """Deprecated alias of :attr:`covariance` (``P`` is also the controller's output
        filter); it warns and will go."""
        warnings.warn(
            "OnlineController.P is deprecated: use OnlineController.covariance",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.covariance

    @property
    def covariance(self) -> Array | None:
        """The estimator's parameter covariance ``P = U diag(D) Uᵀ`` (None if it has no UD
        factors)."""
        est = self._core.estimator
        if est is None or not hasattr(est, "D"):
            return None
        U, D = est.U[:, :, 0], est.D[:, 0]
        return (U * D) @ U.T

    @property
    def counters(self) -> dict[str, int]:
        """The estimator's counts: updates applied, dead-zone skips, rejected updates."""
        est = self._core.estimator
        if est is None:
            return {}
        return {
            "updates": int(est.n_updates[0]),
            "dead_zone_skips": int(est.n_dead_zone[0]),
            "rejected_updates": int(est.n_rejected[0]),
        }

    @property
    def trouble(self) -> str | None:
        """The estimator's first rejected update, if any."""
        est = self._core.estimator
        return None if est is None else est.trouble[0]

    def state(self) -> dict[str, Any]:
        """Everything needed to go on later, as plain JSON-able values.

        ``log`` holds the samples taken (y, w, preview); ``theta``, ``U``, ``D``,
        ``counters`` the estimator's state now, for inspection and to check a restore.
        """
        est = self._core.estimator
        out: dict[str, Any] = {
            "format": STATE_FORMAT,
            "t": self.t,
            "log": [[y, w, pv] for y, w, pv in self._log],
            "theta": self.theta.tolist(),
            "counters": self.counters,
            "stopped": self.stopped,
        }
        if est is not None and hasattr(est, "D"):
            out["U"] = est.U[:, :, 0].tolist()
            out["D"] = est.D[:, 0].tolist()
        return out

    @classmethod
    def from_state(
        cls, state: dict[str, Any], controller: Law | Controller, **kwargs: Any
    ) -> OnlineController:
        """The controller of :meth:`state`, rebuilt with the same arguments as the saved one
        (``controller`` and the keywords of the constructor) by replaying its log.

        Raises ``ValueError`` if the state is not one of :meth:`state` or the replayed θ̂
        differs from the saved one (other arguments than the saved controller's).
        """
        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
            raise ValueError(f"state: must be a dict of OnlineController.state() ({STATE_FORMAT})")
        ctl = cls(controller, **kwargs)
        for entry in state["log"]:
            y, w, pv = entry
            ctl._advance(float(y), float(w), None if pv is None else [float(v) for v in pv])
            ctl._log.append((float(y), float(w), None if pv is None else [float(v) for v in pv]))
        if ctl.theta.tolist() != list(state["theta"]) or ctl.stopped != state["stopped"]:
            raise ValueError(
                "state: replaying its log with these arguments gives another θ̂ than the saved "
                "one; build the controller with the arguments it was saved with"
            )
        return ctl

    def save(self, path: str | Path) -> None:
        """Write :meth:`state` as JSON (floats written exactly)."""
        Path(path).write_text(json.dumps(self.state()), encoding="utf-8")

    @classmethod
    def load(
        cls, path: str | Path, controller: Law | Controller, **kwargs: Any
    ) -> OnlineController:
        """:meth:`from_state` of a file written by :meth:`save`."""
        return cls.from_state(
            json.loads(Path(path).read_text(encoding="utf-8")), controller, **kwargs
        )

    # --------------------------------------------------------------- private
    def _advance(self, y: float, w: float, pv: list[float] | None) -> float:
        """One sample of the loop (validated inputs); sets :attr:`stopped` on trouble."""
        core, t = self._core, self.t
        if not self._started:
            y0 = y if self._y_init is None else self._y_init
            self._start(core, y0)
        elif t >= self._capacity:
            self._grow()
            core = self._core
        n = self.n_preview
        self._w[t] = (w - self.scaling.y_offset) / self.scaling.y_scale
        ahead = [w] * n if pv is None else pv
        self._w[t + 1 : t + n + 1] = self.scaling.y_to(ahead)
        with np.errstate(all="ignore"):
            u, dec, status = core.sample(t, np.array([y]), self._w, _ONE)
        self.u = float(u[0])
        self.last = {
            "x": float(dec.model_input[0]),
            "yhat": dec.yhat[:, 0].copy(),
            "clipped": bool(dec.clipped[0]),
            "fallback": int(dec.fallback[0]),
            "update": None if status is None else Update(int(status[0])),
        }
        if dec.stops:
            self.stopped = dec.stops[0]
        return self.u

    def _start(self, core: LoopCore, y0: float) -> None:
        core.start(self._capacity, self.scaling, y0, self._u_init, self._c_bounds)
        self._w = np.zeros(self._capacity + self.n_preview + 1)
        self._started = True

    def _grow(self) -> None:
        """Twice the capacity: a new loop that replays the log (the same numbers)."""
        log, capacity = self._log, 2 * self._capacity
        self.reset()
        self._capacity = capacity
        for y, w, pv in log:
            self._advance(y, w, pv)
            self._log.append((y, w, pv))

    @staticmethod
    def _finite(name: str, v: Any) -> float:
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: must be a finite number, got {v!r}") from None
        if not math.isfinite(f):
            raise ValueError(f"{name}: must be a finite number, got {v!r}")
        return f

    def _in_envelope(self, name: str, v: Any) -> float:
        f = self._finite(name, v)
        lo, hi = self.envelope
        if not lo <= f <= hi:
            raise ValueError(f"{name}: {f:g} is outside the envelope [{lo:g}, {hi:g}]")
        return f

    def _preview(self, preview: ArrayLike | None) -> list[float] | None:
        if preview is None:
            return None
        a = np.asarray(preview, dtype=float)
        if a.shape != (self.n_preview,):
            raise ValueError(
                f"preview: must be the {self.n_preview} setpoints w(t+1) … w(t+N2), "
                f"got shape {a.shape}"
            )
        return [self._in_envelope("preview", v) for v in a.tolist()]
