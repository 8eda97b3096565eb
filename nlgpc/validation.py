"""Argument checks shared by every constructor.

Each check raises :class:`ValueError` whose message starts with the argument's
name and says what is allowed, e.g. ``"A: must be monic (A[0] == 1), got 2.0"``.
The Hydra layer relies on that form to report a user's error in one line.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray


def as_poly(name: str, p: ArrayLike, *, monic: bool = False) -> NDArray[np.float64]:
    """Return ``p`` as a finite, non-empty 1-D float array (ascending powers of q^-1).

    Parameters
    ----------
    name
        Argument name used in the error message.
    p
        Coefficients ``[p0, p1, ...]``.
    monic
        Require ``p0 == 1``.
    """
    try:
        arr = np.array(p, dtype=float).reshape(-1) if np.ndim(p) <= 1 else None
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a list of numbers, got {p!r}") from None
    if arr is None:
        raise ValueError(f"{name}: must be a flat list of numbers, got {p!r}")
    if arr.size == 0:
        raise ValueError(f"{name}: must have at least one coefficient, got []")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: coefficients must be finite, got {arr.tolist()}")
    if monic and arr[0] != 1.0:
        raise ValueError(f"{name}: must be monic ({name}[0] == 1), got {name}[0] = {arr[0]:g}")
    return arr


def check_int(name: str, value: object, *, minimum: int | None = None) -> int:
    """Return ``value`` as an ``int`` not below ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name}: must be an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise ValueError(f"{name}: must be >= {minimum}, got {value}")
    return int(value)


def check_float(
    name: str,
    value: object,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a finite float inside the stated interval."""
    if isinstance(value, bool):
        raise ValueError(f"{name}: must be a number, got {value!r}")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a number, got {value!r}") from None
    if not np.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {v}")
    lo_bad = low is not None and (v <= low if low_open else v < low)
    hi_bad = high is not None and (v >= high if high_open else v > high)
    if lo_bad or hi_bad:
        lb = "(" if low_open or low is None else "["  # an open end: the value must be finite
        hb = ")" if high_open or high is None else "]"
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        raise ValueError(f"{name}: must be in {lb}{lo}, {hi}{hb}, got {v:g}")
    return v


def check_lam(value: object, name: str = "lam") -> float:
    """Return the control weight λ as a finite float ≥ 0; λ = ∞ is refused everywhere
    (the config, the Python API, a batch's per-member weights) with what to use instead."""
    try:
        return check_float(name, value, low=0.0)
    except ValueError as exc:
        raise ValueError(
            f"{exc}; λ is a finite weight >= 0: 0 for none, a large finite value "
            "(e.g. 1e6) to penalise heavily"
        ) from None


def check_bounds(name: str, bounds: Sequence[float]) -> tuple[float, float]:
    """Return ``(low, high)`` with ``low < high``, both finite."""
    if len(bounds) != 2:
        raise ValueError(f"{name}: must be [low, high], got {list(bounds)!r}")
    lo = check_float(f"{name}[0]", bounds[0])
    hi = check_float(f"{name}[1]", bounds[1])
    if not lo < hi:
        raise ValueError(f"{name}: must satisfy low < high, got [{lo:g}, {hi:g}]")
    return lo, hi


def check_choice(name: str, value: object, allowed: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``allowed``."""
    if value not in allowed:
        raise ValueError(f"{name}: must be one of {', '.join(map(repr, allowed))}, got {value!r}")
    return str(value)
