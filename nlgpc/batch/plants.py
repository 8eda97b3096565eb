"""Batched plants: the Hammerstein / bilinear difference equation and the CSTR with RK4.

Each is built from the single plant it mirrors (:class:`~nlgpc.plants.HammersteinPlant`,
:class:`~nlgpc.plants.CSTRPlant`) and advances S copies at once. The noise of member i
is drawn from its own Generator, in the order the single plant draws it (one normal
per returned sample), so member i equals the single run with that Generator.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from nlgpc.plants.cstr import MIN_PER_HOUR, CSTRPlant
from nlgpc.plants.hammerstein import HammersteinPlant
from nlgpc.structure import ModelStructure

Array = NDArray[np.float64]


def draw_normals(rngs: Sequence[np.random.Generator], n: int) -> Array:
    """``(n, S)``: n standard normals from each Generator (the same numbers as n scalar draws)."""
    out = np.empty((n, len(rngs)))
    for i, rng in enumerate(rngs):
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rngs[{i}]: must be a numpy.random.Generator, got {rng!r}")
        out[:, i] = rng.standard_normal(n)
    return out


def regressor_batch(s: ModelStructure, y: Array, u: Array, k: int, out: Array) -> Array:
    """φ(t) of every member at buffer index ``k``: ``out`` is ``(n_params, S)``.

    ``y`` and ``u`` are ``(buffer, S)``; the layout of φ is that of
    :meth:`~nlgpc.structure.ModelStructure.regressor`.
    """
    nA = s.nA
    if nA:
        out[:nA] = -y[k - nA : k][::-1]
    pos = nA
    k0 = k - s.d - 1
    for j, deg in enumerate(s.nB, start=1):
        seg = u[k0 - deg : k0 + 1][::-1]
        out[pos : pos + deg + 1] = seg if j == 1 else seg**j
        pos += deg + 1
    if s.nBbl is not None:
        m = s.nBbl
        ku, ky = k - 1, k - 1 - s.lag
        out[pos:] = u[ku - m : ku + 1][::-1] * y[ky - m : ky + 1][::-1]
    return out


class BatchHammerstein:
    """S copies of a :class:`~nlgpc.plants.HammersteinPlant`, each with its own noise."""

    def __init__(self, plant: HammersteinPlant, samples: int) -> None:
        self.structure = plant.structure
        self.theta = plant.theta.copy()
        self.sigma = float(np.sqrt(plant.noise_var))
        self.envelope = plant.envelope
        self.samples = samples
        self.pad = self.structure.max_lag
        self.load_step = plant.load_step
        self.drift = plant.drift
        self._single = plant  # theta_at(t): the drift schedule, in one place

    def reset(self, rngs: Sequence[np.random.Generator]) -> Array:
        """Plants at rest; draw every member's noise; return y(0) of each, ``(S,)``."""
        S = len(rngs)
        n = self.samples
        L = self.pad + n + 1
        self.y = np.zeros((L, S))
        self.u = np.zeros((L, S))
        self.noise = draw_normals(rngs, n) if self.sigma else None
        self._phi = np.empty((self.structure.n_params, S))
        self.t = 0
        return self._output()

    def step(self, u: Array) -> Array:
        """Apply u(t) (``(S,)``) over one sample; return y(t+1)."""
        self.u[self.pad + self.t] = u
        self.t += 1
        return self._output()

    def _output(self) -> Array:
        k = self.pad + self.t
        phi = regressor_batch(self.structure, self.y, self.u, k, self._phi)
        theta = self.theta if self.drift is None else self._single.theta_at(self.t)
        y = _dot_rows(theta, phi)
        if self.noise is not None:
            y = y + self.sigma * self.noise[self.t]
        self.y[k] = y
        if self.load_step is not None and self.t >= self.load_step[0]:
            return y + self.load_step[1]
        return y


def _dot_rows(theta: Array, phi: Array) -> Array:
    """``Σ_j θ_j φ_j`` per member, summed in ascending j (θ ``(n,)``, φ ``(n, S)``)."""
    acc = theta[0] * phi[0]
    for j in range(1, theta.size):
        acc = acc + theta[j] * phi[j]
    return acc


class BatchCSTR:
    """S copies of a :class:`~nlgpc.plants.CSTRPlant` (eq. 75, RK4 sub-steps, runaway check)."""

    def __init__(self, plant: CSTRPlant, samples: int) -> None:
        p = plant.params
        self.envelope = plant.envelope
        self.samples = samples
        self.To0 = plant.To0
        self.n_sub = plant.n_sub
        self.noise_std = plant.noise_std
        self.h = plant.Ts_min / MIN_PER_HOUR / plant.n_sub
        # the constants of rhs(), grouped as that function's left-to-right products are
        self._q = p.k0 * p.V * p.minus_dH
        self._cp = p.Cp
        self._ti = self._ti0 = p.Ti
        self.Ti_step = plant.Ti_step
        self._mcp = p.M * p.Cp
        self._de = -p.dE
        self._r = p.R

    def reset(self, rngs: Sequence[np.random.Generator]) -> Array:
        """Reactors at To0; draw every member's noise; return the measured To(0)."""
        S = len(rngs)
        self._ti = self._ti0
        self.To = np.full(S, float(self.To0))
        self.runaway = np.zeros(S, dtype=bool)
        self.noise = draw_normals(rngs, self.samples) if self.noise_std > 0 else None
        self.t = 0
        return self._measure()

    def _rhs(self, To: Array, Fi: Array) -> Array:
        q_rx = self._q * np.exp(self._de / (self._r * To))
        return (Fi * self._cp * (self._ti - To) + q_rx) / self._mcp

    def step(self, Fi: Array) -> Array:
        """Hold the feeds ``Fi`` (``(S,)``, kg/h) for one sample; return the measured To."""
        if self.Ti_step is not None and self.t == self.Ti_step[0]:
            self._ti = self.Ti_step[1]  # the feed temperature of this sample on
        self.t += 1
        lo, hi = self.envelope
        h = self.h
        T = self.To.copy()
        out = np.zeros(T.shape, dtype=bool)  # left the envelope during this sample
        live = ~self.runaway
        for _ in range(self.n_sub):
            k1 = self._rhs(T, Fi)
            k2 = self._rhs(T + 0.5 * h * k1, Fi)
            k3 = self._rhs(T + 0.5 * h * k2, Fi)
            k4 = self._rhs(T + h * k3, Fi)
            Tn = T + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            Tn[~np.isfinite(Tn)] = np.inf
            gone = live & ~out & ~((Tn >= lo) & (Tn <= hi))
            # a member that left stays at the temperature where it left
            T = np.where(out | ~live, T, Tn)
            T[gone] = Tn[gone]
            out |= gone
        self.To = np.where(live, T, self.To)
        self.runaway |= out
        y = self._measure()
        return np.where(self.runaway, self.To, y)

    def _measure(self) -> Array:
        if self.noise is not None:
            return self.To + self.noise_std * self.noise[self.t]
        return self.To.copy()


def batch_plant(plant: object, samples: int) -> BatchHammerstein | BatchCSTR:
    """The batched form of a single plant (a Hammerstein plant or the CSTR)."""
    if isinstance(plant, HammersteinPlant):
        return BatchHammerstein(plant, samples)
    if isinstance(plant, CSTRPlant):
        return BatchCSTR(plant, samples)
    raise ValueError(f"plant: the batch engine knows HammersteinPlant and CSTRPlant, got {plant!r}")
