"""The per-run pass/fail criteria of the claims table, as pure functions on arrays.

Each criterion takes the metric of every run (``values``), whether each run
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
from typing import Any

import numpy as np

Array = np.ndarray


def _arrays(values: object, stable: object) -> tuple[Array, Array]:
    v = np.asarray(values, dtype=float)
    s = np.asarray(stable, dtype=bool)
    if v.shape != s.shape:
        raise ValueError(f"values and stable: shapes differ, {v.shape} vs {s.shape}")
    return v, s


Criterion = Callable[[object, object, object], Array]


def _criterion(test: Callable[[Array, Array, Any], Array]) -> Criterion:
    """``test(values, stable, limit)`` on the arrays of :func:`_arrays`."""

    def judge(values: object, stable: object, limit: object) -> Array:
        return test(*_arrays(values, stable), limit)

    return judge


def _within_factor(v: Array, _s: Array, factor: Any) -> Array:
    f = float(factor)
    if not f >= 1.0:
        raise ValueError(f"factor: must be >= 1, got {f}")
    return (v >= 1.0 / f) & (v <= f)


CRITERIA: dict[str, Criterion] = {
    # stable and within ("controls well": an offset within the noise)
    "stable and <=": _criterion(lambda v, s, lim: s & (v <= lim)),
    # within whatever the stability (the caller passes stable runs only)
    "<=": _criterion(lambda v, s, lim: v <= lim),
    # stable and beyond ("a persistent offset" beyond the noise)
    "stable and >": _criterion(lambda v, s, lim: s & (v > lim)),
    # stable and below ("better than": a lower IAE, per run)
    "stable and <": _criterion(lambda v, s, lim: s & (v < lim)),
    # unstable, or beyond ("large outputs or instability")
    "unstable or >": _criterion(lambda v, s, lim: ~s | (v > lim)),
    # a ratio above ("more active", "worse than")
    ">": _criterion(lambda v, s, lim: v > lim),
    # a ratio within the factor either way, 1/factor <= v <= factor ("similar")
    "within a factor": _criterion(_within_factor),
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
