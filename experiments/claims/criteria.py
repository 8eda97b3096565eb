"""The per-run pass/fail criteria of the claims table, as pure functions on arrays.

Each function takes the metric of every run (``values``), whether each run
stayed stable (``stable``) and the threshold, and returns one bool per run.
:data:`CRITERIA` names them; the claims table (:mod:`experiments.claims.table`)
refers to them by name, and ``tests/experiments/test_claims_criteria.py`` checks each at,
just below and just above its threshold, with stable and unstable runs.

NaN (or a missing value, None) never passes a comparison (an undefined metric
is not evidence for a claim), and +inf (an unstable run's error metric)
compares as the largest value. ``stable`` may come as bools or 0/1 numbers.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

Array = np.ndarray


def _arrays(values: object, stable: object) -> tuple[Array, Array]:
    v = np.asarray(values, dtype=float)
    s = np.asarray(stable, dtype=bool)
    if v.shape != s.shape:
        raise ValueError(f"values and stable: shapes differ, {v.shape} vs {s.shape}")
    return v, s


def stable_at_most(values: object, stable: object, limit: object) -> Array:
    """Stable and ``values <= limit`` ("controls well": an offset within the noise)."""
    v, s = _arrays(values, stable)
    return s & (v <= limit)


def at_most(values: object, stable: object, limit: object) -> Array:
    """``values <= limit`` whatever the stability (the caller passes stable runs only)."""
    v, _ = _arrays(values, stable)
    return v <= limit


def stable_above(values: object, stable: object, limit: object) -> Array:
    """Stable and ``values > limit`` ("a persistent offset" beyond the noise)."""
    v, s = _arrays(values, stable)
    return s & (v > limit)


def stable_below(values: object, stable: object, limit: object) -> Array:
    """Stable and ``values < limit`` ("better than": a lower IAE, per run)."""
    v, s = _arrays(values, stable)
    return s & (v < limit)


def unstable_or_above(values: object, stable: object, limit: object) -> Array:
    """Unstable, or ``values > limit`` ("large outputs or instability")."""
    v, s = _arrays(values, stable)
    return ~s | (v > limit)


def above(values: object, stable: object, limit: object) -> Array:
    """``values > limit`` (a ratio: "more active", "worse than")."""
    v, _ = _arrays(values, stable)
    return v > limit


def within_factor(values: object, stable: object, factor: object) -> Array:
    """``1/factor <= values <= factor`` ("similar": a ratio within a factor either way)."""
    v, _ = _arrays(values, stable)
    f = float(factor)  # type: ignore[arg-type]
    if not f >= 1.0:
        raise ValueError(f"factor: must be >= 1, got {f}")
    return (v >= 1.0 / f) & (v <= f)


CRITERIA: dict[str, Callable[[object, object, object], Array]] = {
    "stable and <=": stable_at_most,
    "<=": at_most,
    "stable and >": stable_above,
    "stable and <": stable_below,
    "unstable or >": unstable_or_above,
    ">": above,
    "within a factor": within_factor,
}


def _cstr_parts(
    stable: object,
    in_bounds: object,
    offset: object,
    tau: object,
    settling: object,
    settle_max: float,
) -> tuple[Array, Array, Array, Array]:
    """C6's four parts per run: stable, Fi in bounds, offset <= tau, settled in time."""
    s = np.asarray(stable, dtype=bool)
    b = np.asarray(in_bounds, dtype=bool)
    small = np.asarray(offset, dtype=float) <= np.asarray(tau, dtype=float)
    quick = np.asarray(settling, dtype=float) <= settle_max
    return s, b, small, quick


def cstr_ok(
    stable: object,
    in_bounds: object,
    offset: object,
    tau: object,
    settling: object,
    settle_max: float,
) -> Array:
    """C6: stable, Fi within its bounds, offset <= tau and settled within ``settle_max``."""
    s, b, small, quick = _cstr_parts(stable, in_bounds, offset, tau, settling, settle_max)
    return s & b & small & quick


def cstr_failures(
    labels: list[str],
    stable: object,
    in_bounds: object,
    offset: object,
    tau: object,
    settling: object,
    settle_max: float,
) -> list[str]:
    """For each failing run of :func:`cstr_ok`: ``'<label>: <criteria it misses>'``."""
    s, b, small, quick = _cstr_parts(stable, in_bounds, offset, tau, settling, settle_max)
    off = np.asarray(offset, dtype=float)
    st = np.asarray(settling, dtype=float)
    out = []
    for i, label in enumerate(labels):
        why = []
        if not s[i]:
            why.append("runaway")
        if not b[i]:
            why.append("Fi outside its bounds")
        if not small[i]:
            why.append(f"offset {off[i]:.3g} K")
        if not quick[i]:
            why.append(f"settling {st[i]:.3g}")
        if why:
            out.append(f"{label}: {', '.join(why)}")
    return out
