"""The interface every simulated plant offers to the closed loop."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Plant(Protocol):
    """A sampled single-input single-output process.

    The closed loop (method §9) calls :meth:`reset` once, then :meth:`step` once
    per sample. Signals are in the plant's own units.

    Attributes
    ----------
    envelope
        ``(low, high)``: an output outside it (or non-finite) means the loop is
        unstable or the plant ran away (method §13); the loop stops there.
    y_rest, u_rest
        The plant at rest before t = 0: the loop's pre-history unless it is given one.
    """

    envelope: tuple[float, float]

    @property
    def y_rest(self) -> float:
        """Output before t = 0 (the plant at rest), plant units."""
        ...

    @property
    def u_rest(self) -> float:
        """Input before t = 0 (the plant at rest), plant units."""
        ...

    def reset(self, rng: np.random.Generator) -> float:
        """Restore the initial state, take the noise source, return y(0)."""
        ...

    def step(self, u: float) -> float:
        """Hold ``u`` over one sample (zero-order hold) and return the next output."""
        ...
