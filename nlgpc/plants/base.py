"""The interface every simulated plant offers to the closed loop, and the members' noise.

A plant of the package also offers ``members(rngs, samples)``: S copies of itself
advanced at once (the closed loop's vectorised form, method §9). Any other
:class:`Plant` runs in the loop one copy per member.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray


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


def check_generators(rngs: Sequence[np.random.Generator]) -> list[np.random.Generator]:
    """The members' noise sources: one or more ``numpy.random.Generator``."""
    out = list(rngs)
    if not out:
        raise ValueError("rngs: needs at least one Generator, got []")
    for i, rng in enumerate(out):
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rngs[{i}]: must be a numpy.random.Generator, got {rng!r}")
    return out


class NoiseStream:
    """Standard normals for S members, member i's from its own Generator, in order.

    :meth:`at` returns sample t's ``(S,)`` normals. They are drawn ``chunk``
    samples at a time (default: ``samples``, all a run needs, at once); the numbers
    are the same for any chunk, as n draws of one normal equal one draw of n.
    """

    def __init__(self, rngs: Sequence[np.random.Generator], samples: int, chunk: int | None = None):
        self.rngs = list(rngs)
        self.chunk = max(int(samples if chunk is None else chunk), 1)
        self.values = np.empty((max(int(samples), 1), len(self.rngs)))
        self.drawn = 0

    def at(self, t: int) -> NDArray[np.float64]:
        """The members' normals of sample ``t`` (drawing up to it when needed)."""
        while t >= self.drawn:
            m = self.chunk
            if self.drawn + m > self.values.shape[0]:
                grown = np.empty((2 * self.values.shape[0] + m, self.values.shape[1]))
                grown[: self.drawn] = self.values[: self.drawn]
                self.values = grown
            for i, rng in enumerate(self.rngs):
                self.values[self.drawn : self.drawn + m, i] = rng.standard_normal(m)
            self.drawn += m
        return self.values[t]
