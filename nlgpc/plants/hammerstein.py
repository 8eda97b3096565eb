"""Hammerstein / bilinear difference-equation plants and the paper's models 1–4.

    A y(t) = Σ_j B_j u^j(t−d−1) + B_bl [u(t−d−1) y(t−1−ℓ)] + ξ(t)      (method §2.1)

ξ is white Gaussian equation noise of variance σ² drawn from the Generator
given to :meth:`HammersteinPlant.reset`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypedDict

import numpy as np
from numpy.typing import ArrayLike

from nlgpc.structure import History, ModelStructure
from nlgpc.validation import check_bounds, check_choice, check_float, check_int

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
        self._sigma = float(np.sqrt(self.noise_var))
        self._phi = np.empty(self.structure.n_params)
        self._rng: np.random.Generator | None = None
        self._t = 0

    @classmethod
    def paper(cls, name: str, **kwargs: object) -> HammersteinPlant:
        """One of the paper's models ``"model1"`` … ``"model4"`` (Table 1, eq. 58–61)."""
        check_choice("name", name, list(PAPER_MODELS))
        m = PAPER_MODELS[name]
        return cls(m["A"], m["B"], m["B_bl"], **kwargs)  # type: ignore[arg-type]  # kwargs

    y_rest = 0.0  # output before t = 0: the plant is at rest
    u_rest = 0.0  # input before t = 0

    def reset(self, rng: np.random.Generator) -> float:
        """Plant at rest (y = u = 0 before t = 0); return y(0) = ξ(0)."""
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng: must be a numpy.random.Generator, got {rng!r}")
        self._rng = rng
        self._h = History(self._capacity, self.structure.max_lag)
        self._t = 0
        return self._output()

    def step(self, u: float) -> float:
        """Apply u(t) over one sample and return y(t+1)."""
        if self._rng is None:
            raise RuntimeError("call reset(rng) before step()")
        h = self._h
        h.u[h.index(self._t)] = u
        self._t += 1
        if h.index(self._t) >= h.y.size:
            self._grow()
        return self._output()

    def _grow(self) -> None:
        old = self._h
        self._h = History(2 * old.samples, old.pad)
        self._h.y[: old.y.size] = old.y
        self._h.u[: old.u.size] = old.u

    def _output(self) -> float:
        h, k = self._h, self._h.index(self._t)
        phi = self.structure.regressor(h.y, h.u, k, out=self._phi)
        y = float(phi @ self.theta)
        if self._sigma:
            y += self._sigma * float(self._rng.standard_normal())  # type: ignore[union-attr]
        h.y[k] = y
        return y

    def steady_state_output(self, u: float) -> float:
        """Noise-free steady-state output for a constant input ``u``."""
        A, Bs, Bbl = self.structure.split(self.theta)
        num = sum(Bj.sum() * u**j for j, Bj in enumerate(Bs, start=1))
        a1 = A.sum()
        if Bbl is None:
            return float(num / a1)
        # A(1) y = Σ B_j(1) u^j + B_bl(1) u y  →  y = num / (A(1) − B_bl(1) u)
        return float(num / (a1 - Bbl.sum() * u))
