"""A van de Vusse CSTR as a user's own plant (docs/online.md): A → B → C, 2A → D.

Isothermal, constant volume; the output is the concentration of B, the input the
dilution rate F/V (Engell & Klatt 1993; Doyle, Ogunnaike & Pearson 1995)::

    dc_A/dt = −k1 c_A − k3 c_A² + u (c_Af − c_A)
    dc_B/dt =  k1 c_A − k2 c_B − u c_B

with k1 = 50 1/h, k2 = 100 1/h, k3 = 10 L/(mol h), c_Af = 10 mol/L. The steady
state c_B(u) rises to its maximum 1.266 mol/L at u = 77.5 1/h and falls beyond:
the process gain changes sign there. Integrated by classical RK4 with ``n_sub``
sub-steps per sample, the input held (zero-order hold); an optional Gaussian
measurement noise is drawn from the Generator given to :meth:`reset`.
"""

from __future__ import annotations

import math

import numpy as np

from nlgpc import rk4

K1, K2, K3, CAF = 50.0, 100.0, 10.0, 10.0  # 1/h, 1/h, L/(mol h), mol/L


def steady_state(u: float) -> tuple[float, float]:
    """``(c_A, c_B)`` at rest with the dilution rate ``u`` (1/h), closed form."""
    c_a = (-(K1 + u) + math.sqrt((K1 + u) ** 2 + 4.0 * K3 * u * CAF)) / (2.0 * K3)
    return c_a, K1 * c_a / (K2 + u)


class VanDeVussePlant:
    """The reactor of the module docstring; y = c_B (mol/L), u = F/V (1/h).

    Parameters
    ----------
    u_rest
        The dilution rate the reactor rests at before t = 0 (its steady state).
    Ts
        Sampling interval, h.
    n_sub
        RK4 sub-steps per sample.
    noise_std
        Standard deviation of the measurement noise on c_B, mol/L.
    """

    envelope = (0.0, 10.0)  # c_B outside [0, c_Af]: not a reactor any more

    def __init__(
        self, u_rest: float = 34.3, Ts: float = 0.005, n_sub: int = 10, noise_std: float = 0.0
    ) -> None:
        for name, v in (("u_rest", u_rest), ("Ts", Ts), ("noise_std", noise_std)):
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: must be a finite number >= 0, got {v!r}")
        if Ts <= 0:
            raise ValueError(f"Ts: must be > 0 h, got {Ts!r}")
        if not isinstance(n_sub, int) or n_sub < 1:
            raise ValueError(f"n_sub: must be an integer >= 1, got {n_sub!r}")
        self._u_rest, self.Ts, self.n_sub = float(u_rest), float(Ts), n_sub
        self.noise_std = float(noise_std)
        self.x = np.array(steady_state(self._u_rest))
        self._rng: np.random.Generator | None = None

    @property
    def y_rest(self) -> float:
        """c_B at rest, mol/L."""
        return float(steady_state(self._u_rest)[1])

    @property
    def u_rest(self) -> float:
        """The dilution rate at rest, 1/h."""
        return self._u_rest

    def reset(self, rng: np.random.Generator) -> float:
        """Back to the steady state at ``u_rest``; ``rng`` draws the measurement noise."""
        self._rng = rng
        self.x = np.array(steady_state(self._u_rest))
        return self._measure()

    def step(self, u: float) -> float:
        """Hold the dilution rate ``u`` (1/h, >= 0) over one sample; the measured c_B."""
        if not (math.isfinite(u) and u >= 0.0):
            raise ValueError(f"u: the dilution rate must be >= 0 1/h, got {u!r}")
        self.x = rk4.substeps(lambda x: self._rhs(x, u), self.x, self.Ts / self.n_sub, self.n_sub)
        return self._measure()

    @staticmethod
    def _rhs(x: np.ndarray, u: float) -> np.ndarray:
        c_a, c_b = x
        return np.array(
            [-K1 * c_a - K3 * c_a * c_a + u * (CAF - c_a), K1 * c_a - K2 * c_b - u * c_b]
        )

    def _measure(self) -> float:
        y = float(self.x[1])
        if self.noise_std and self._rng is not None:
            y += self.noise_std * float(self._rng.standard_normal())
        return y
