"""Hammerstein / bilinear difference-equation plants and the paper's models 1–4.

    A y(t) = Σ_j B_j u^j(t−d−1) + B_bl [u(t−d−1) y(t−1−ℓ)] + ξ(t)      (method §2.1)

ξ is white Gaussian equation noise of variance σ² drawn from the Generator
given to :meth:`HammersteinPlant.reset`.

Disturbances (issue 10, method §2.1), both off by default:

- ``load_step = (t0, size)``: an unmeasured step on the output, ``y_meas(t) = y(t) +
  size`` for ``t >= t0``; the process itself (the y in the regressors) is unchanged.
- ``drift = (t0, t1, factor)``: the nonlinear gain B_2 (the u² polynomial) drifts:
  its coefficients are nominal up to ``t0``, ramp linearly to ``factor ×`` nominal at
  ``t1`` and stay there. Output y(t) uses the gain of sample t (:func:`drift_gain`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nlgpc.plants.base import NoiseStream, check_generators
from nlgpc.structure import ModelStructure
from nlgpc.validation import check_bounds, check_choice, check_float, check_int

Array = NDArray[np.float64]

# Table 1 / eq. 58–61 of Katende & Jutan (1996). A3: A's last term is q^-2 as in eq. 58.
PAPER_A = (1.0, 0.0220, -0.7991)


class PaperModel(TypedDict):
    """The polynomials of one of the paper's models (ascending powers of q^-1)."""

    A: tuple[float, ...]
    B: list[tuple[float, ...]]  # one polynomial per input power u, u²
    B_bl: tuple[float, ...] | None  # bilinear polynomial on u(t−1)·y(t−1)


PAPER_MODELS: dict[str, PaperModel] = {
    "model1": {"A": PAPER_A, "B": [(0.0290, 0.0269)], "B_bl": None},
    "model2": {"A": PAPER_A, "B": [(0.0290, 0.0269), (0.0210, 0.0030)], "B_bl": None},
    "model3": {
        "A": PAPER_A,
        "B": [(0.0290, 0.0269, 0.0156), (0.0210, 0.0030, 0.0023)],
        "B_bl": None,
    },
    "model4": {
        "A": PAPER_A,
        "B": [(0.0290, 0.0269), (0.0230, 0.0012)],
        "B_bl": (0.0210, 0.0030),
    },
}


def drift_gain(t: int, drift: tuple[int, int, float] | None) -> float:
    """The factor on B_2 at sample ``t`` of the ``drift = (t0, t1, factor)`` schedule."""
    if drift is None:
        return 1.0
    t0, t1, factor = drift
    if t <= t0:
        return 1.0
    if t >= t1:
        return float(factor)
    return 1.0 + (float(factor) - 1.0) * (t - t0) / (t1 - t0)


def check_load_step(v: Sequence[float] | None) -> tuple[int, float] | None:
    """``[t0, size]`` with an integer sample ``t0 >= 0`` and a finite size, or None."""
    if v is None:
        return None
    vals = list(v)
    if len(vals) != 2 or not float(vals[0]).is_integer() or vals[0] < 0:
        raise ValueError(f"load_step: must be [t, size] with an integer sample t >= 0, got {v}")
    return int(vals[0]), check_float("load_step", vals[1])


def check_drift(
    v: Sequence[float] | None, structure: ModelStructure
) -> tuple[int, int, float] | None:
    """``[t0, t1, factor]`` with integer samples ``0 <= t0 < t1`` and a finite factor."""
    if v is None:
        return None
    vals = list(v)
    ok = len(vals) == 3 and all(float(x).is_integer() for x in vals[:2])
    if not ok or not 0 <= vals[0] < vals[1]:
        raise ValueError(
            f"drift: must be [t0, t1, factor] with integer samples 0 <= t0 < t1, got {v}"
        )
    if structure.n < 2:
        raise ValueError("drift: drifts the gain B_2 of u², but this plant has no u² term")
    return int(vals[0]), int(vals[1]), check_float("drift", vals[2])


def b2_slice(structure: ModelStructure) -> slice:
    """Where B_2's coefficients sit in θ."""
    start = structure.nA + structure.nB[0] + 1
    return slice(start, start + structure.nB[1] + 1)


class HammersteinPlant:
    """Difference-equation plant with input powers and an optional bilinear term.

    Parameters
    ----------
    A
        Monic denominator ``[1, a1, …, a_nA]``.
    B
        One polynomial per input power ``u, u², …`` (at least one).
    B_bl
        Bilinear polynomial, or None.
    lag
        Bilinear lag ℓ (ambiguity A5).
    d
        Dead time beyond the one-sample hold delay.
    noise_var
        Variance σ² of the equation noise ξ (ambiguity A1), ``>= 0``.
    envelope
        Output range outside which the loop is declared unstable (method §13).
    samples
        Capacity of the internal history (grows when exceeded).
    load_step
        ``(t0, size)``: unmeasured output step (module docstring), or None.
    drift
        ``(t0, t1, factor)``: drift of the nonlinear gain B_2 (module docstring), or None.
    """

    def __init__(
        self,
        A: ArrayLike,
        B: Sequence[ArrayLike],
        B_bl: ArrayLike | None = None,
        *,
        lag: int = 0,
        d: int = 0,
        noise_var: float = 1e-3,
        envelope: Sequence[float] = (-100.0, 100.0),
        samples: int = 1024,
        load_step: Sequence[float] | None = None,
        drift: Sequence[float] | None = None,
    ) -> None:
        if (
            isinstance(B, str | bytes)
            or not hasattr(B, "__len__")
            or any(np.ndim(Bj) != 1 for Bj in B)
        ):
            raise ValueError(
                "B: must be a list of polynomials, one per input power u, u², … "
                f"(e.g. [[0.5, 0.2]] for B_1 = 0.5 + 0.2 q^-1), got {B!r}"
            )
        self.structure, self.theta = ModelStructure.from_polynomials(A, B, B_bl, lag=lag, d=d)
        self.noise_var = check_float("noise_var", noise_var, low=0.0)
        self.envelope = check_bounds("envelope", envelope)
        self._capacity = check_int("samples", samples, minimum=1)
        self.load_step = check_load_step(load_step)
        self.drift = check_drift(drift, self.structure)
        self._b2 = b2_slice(self.structure) if self.drift is not None else None
        self._one: HammersteinMembers | None = None  # the state of reset() / step()

    @classmethod
    def paper(cls, name: str, **kwargs: object) -> HammersteinPlant:
        """One of the paper's models ``"model1"`` … ``"model4"`` (Table 1, eq. 58–61)."""
        check_choice("name", name, list(PAPER_MODELS))
        m = PAPER_MODELS[name]
        return cls(m["A"], m["B"], m["B_bl"], **kwargs)  # type: ignore[arg-type]  # kwargs

    y_rest = 0.0  # output before t = 0: the plant is at rest
    u_rest = 0.0  # input before t = 0

    def members(
        self, rngs: Sequence[np.random.Generator], samples: int, *, chunk: int | None = None
    ) -> HammersteinMembers:
        """S copies of this plant at rest, member i's noise from ``rngs[i]`` (the loop's form)."""
        return HammersteinMembers(self, rngs, samples, chunk=chunk)

    def reset(self, rng: np.random.Generator) -> float:
        """Plant at rest (y = u = 0 before t = 0); return y(0) = ξ(0)."""
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng: must be a numpy.random.Generator, got {rng!r}")
        # one noise draw per sample, as it is needed: the Generator stays where a caller expects
        self._one = self.members([rng], self._capacity, chunk=1)
        return float(self._one.y0[0])

    def step(self, u: float) -> float:
        """Apply u(t) over one sample and return y(t+1)."""
        if self._one is None:
            raise RuntimeError("call reset(rng) before step()")
        y, _ = self._one.step(np.array([float(u)]))
        return float(y[0])

    def theta_at(self, t: int) -> np.ndarray:
        """The plant's parameters at sample ``t`` (B_2 scaled by the drift schedule)."""
        if self._b2 is None:
            return self.theta
        th = self.theta.copy()
        th[self._b2] *= drift_gain(t, self.drift)
        return th

    def undisturbed(self) -> HammersteinPlant:
        """The same plant without load step and drift (for offline identification, A15)."""
        if self.load_step is None and self.drift is None:
            return self
        A, Bs, Bbl = self.structure.split(self.theta)
        return HammersteinPlant(
            A, Bs, Bbl, lag=self.structure.lag, d=self.structure.d, noise_var=self.noise_var,
            envelope=self.envelope, samples=self._capacity,
        )  # fmt: skip

    def steady_state_output(self, u: float) -> float:
        """Noise-free steady-state output for a constant input ``u``
        (:meth:`~nlgpc.structure.ModelStructure.steady_output` of the plant's θ)."""
        return float(self.structure.steady_output(self.theta, u))


class HammersteinMembers:
    """S copies of a :class:`HammersteinPlant` advanced at once (members on the last axis).

    Member i's equation noise comes from its own Generator, one normal per output
    sample in order, drawn ``chunk`` samples at a time (default: all ``samples`` at
    once), so a member's numbers do not depend on the other members or on ``chunk``.
    """

    def __init__(
        self,
        plant: HammersteinPlant,
        rngs: Sequence[np.random.Generator],
        samples: int,
        *,
        chunk: int | None = None,
    ) -> None:
        self.plant = plant
        self.structure = plant.structure
        self.sigma = float(np.sqrt(plant.noise_var))
        self.rngs = check_generators(rngs)
        S = len(self.rngs)
        self.pad = self.structure.max_lag
        self.y = np.zeros((self.pad + samples + 1, S))
        self.u = np.zeros_like(self.y)
        self.noise = NoiseStream(self.rngs, samples, chunk) if self.sigma else None
        self.phi = np.empty((self.structure.n_params, S))
        self.t = 0
        self.y0 = self._output()

    def step(
        self, u: Array, active: NDArray[np.bool_] | None = None
    ) -> tuple[Array, dict[int, str]]:
        """Apply u(t) (``(S,)``) over one sample; return y(t+1) and the rejected inputs (none)."""
        self.u[self.pad + self.t] = u
        self.t += 1
        return self._output(), {}

    def _output(self) -> Array:
        """y(t) of every member: ``φ(t)ᵀθ(t)`` summed in ascending order, plus noise and load."""
        k = self.pad + self.t
        if k >= self.y.shape[0]:  # a lone plant run past its capacity: double the buffers
            self.y = np.concatenate([self.y, np.zeros_like(self.y)])
            self.u = np.concatenate([self.u, np.zeros_like(self.u)])
        phi = self.structure.regressor(self.y, self.u, k, out=self.phi)
        theta = self.plant.theta_at(self.t)
        y = theta[0] * phi[0]
        for j in range(1, theta.size):
            y = y + theta[j] * phi[j]
        if self.noise is not None:
            y = y + self.sigma * self.noise.at(self.t)
        self.y[k] = y
        load = self.plant.load_step
        if load is not None and self.t >= load[0]:
            return y + load[1]
        return y
