"""Per-member hooks: a plant, controller or estimator that works on one loop at a time,
run in the closed loop (method §9) as one copy per member.

The package's own plants, estimator and controllers advance every member of a batch
at once. Anything else that follows the one-loop protocols (:class:`~nlgpc.plants.Plant`,
:class:`~nlgpc.loop.Controller`, :class:`~nlgpc.loop.Estimator`) — NMPC, a user's
own plant or controller — is wrapped here: member 0 drives the object given, the
others drive copies of it, and each copy sees its own member's signals.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nlgpc.controllers.base import Decision
from nlgpc.estimation import APPLIED, DEAD_ZONE, INACTIVE, REJECTED, Update
from nlgpc.result import NON_FINITE_INPUT, controller_trouble
from nlgpc.structure import History, ModelStructure

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]


def copies(template: Any, S: int) -> list[Any]:
    """``[template, copy, …]``: S objects, the first the one given."""
    return [template] + [copy.deepcopy(template) for _ in range(S - 1)]


class EachPlant:
    """S copies of a one-loop :class:`~nlgpc.plants.Plant`, member i reset with ``rngs[i]``."""

    def __init__(self, plant: Any, rngs: Sequence[np.random.Generator]) -> None:
        self.plants = copies(plant, len(rngs))
        self.y0 = np.array([float(p.reset(rng)) for p, rng in zip(self.plants, rngs, strict=True)])

    def step(self, u: Array, active: Mask) -> tuple[Array, dict[int, str]]:
        """Hold each active member's input for one sample: its next output, and the inputs
        a plant refused (its ``ValueError``'s message)."""
        y = np.full(u.shape, np.nan)
        rejected: dict[int, str] = {}
        for i in np.flatnonzero(active):
            try:
                y[i] = self.plants[i].step(float(u[i]))
            except ValueError as exc:
                rejected[int(i)] = str(exc)
        return y, rejected


class EachController:
    """S copies of a one-loop controller (``reset(history)``, ``step(t, θ, w) -> StepRecord``)."""

    def __init__(self, controller: Any) -> None:
        self.template = controller
        self.structure: ModelStructure = controller.structure
        self.tuning = controller.tuning
        self.pad_needed: int = controller.pad_needed
        self.fallbacks: list[str] = []  # the kinds seen, in order of first occurrence

    @property
    def bounds(self) -> tuple[float, float]:
        """Input bounds (controller units): the controller's."""
        return self.template.bounds

    def start(self, y: Array, u: Array, lam: Array | None = None) -> None:
        """One copy per member, each attached to its member's columns of the buffers."""
        if lam is not None:
            raise ValueError(
                f"lam: per-member weights need NLGPC or GPC, got {type(self.template).__name__}"
            )
        self.controllers = copies(self.template, y.shape[1])
        for i, c in enumerate(self.controllers):
            c.reset(History.view(y[:, i], u[:, i], self.pad_needed))

    def step(self, t: int, theta: Array, w: Array, active: Mask) -> Decision:
        """Each active member's copy decides u(t); numerical trouble stops that member."""
        tn = self.tuning
        S = theta.shape[1]
        u, x = np.full(S, np.nan), np.full(S, np.nan)
        yhat = np.full((tn.N2 - tn.N1 + 1, S), np.nan)
        clipped = np.zeros(S, dtype=bool)
        fallback = np.zeros(S, dtype=np.int8)
        halt: dict[int, str] = {}
        for i in np.flatnonzero(active):
            try:
                with np.errstate(over="raise", invalid="raise", divide="raise"):
                    rec = self.controllers[i].step(t, theta[:, i].copy(), w)
            except (FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError) as exc:
                halt[int(i)] = controller_trouble(str(exc))
                continue
            u[i], x[i], yhat[:, i], clipped[i] = rec.u, rec.x, rec.yhat, rec.clipped
            if not np.isfinite(rec.u):
                halt[int(i)] = NON_FINITE_INPUT
            if rec.fallback:
                if rec.fallback not in self.fallbacks:
                    self.fallbacks.append(rec.fallback)
                fallback[i] = self.fallbacks.index(rec.fallback) + 1
        return Decision(u, x, yhat, clipped, fallback, halt)


class EachEstimator:
    """S copies of a one-loop estimator (``start(structure)``, ``observe(y, u, k) -> Update``,
    ``theta``, ``trouble``), with the counters of :class:`~nlgpc.estimation.RLSMembers`."""

    def __init__(self, estimator: Any, structure: ModelStructure, S: int) -> None:
        self.estimators = copies(estimator, S)
        for e in self.estimators:
            e.start(structure)
        self.theta = np.array([e.theta for e in self.estimators], dtype=float).T.copy()
        self.n_updates = np.zeros(S, dtype=np.int64)
        self.n_dead_zone = np.zeros(S, dtype=np.int64)
        self.n_rejected = np.zeros(S, dtype=np.int64)

    @property
    def trouble(self) -> list[str | None]:
        """Each member's first rejected update, if any."""
        return [e.trouble for e in self.estimators]

    def observe(self, y: Array, u: Array, k: int, active: Mask) -> NDArray:
        """Each active member's copy takes sample t; returns the :class:`Update` codes."""
        status = np.full(self.theta.shape[1], INACTIVE, dtype=np.int8)
        for i in np.flatnonzero(active):
            done = Update(self.estimators[i].observe(y[:, i], u[:, i], k))
            status[i] = done
            self.n_updates[i] += done == APPLIED
            self.n_dead_zone[i] += done == DEAD_ZONE
            self.n_rejected[i] += done == REJECTED
            self.theta[:, i] = self.estimators[i].theta
        return status
