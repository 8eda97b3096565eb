"""Rows of ``claims.csv`` from evidence: the table's criterion and rule applied.

:func:`build_row` is the one place where a row of the claims table
(:data:`~experiments.claims.table.ROWS`) meets the numbers of its runs
(:class:`Evidence`): it applies the row's criterion
(:mod:`~experiments.claims.criteria`) and rule (:mod:`~experiments.claims.verdict`)
and formats the row's templates with the computed fields.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from experiments.claims import criteria as crit
from experiments.claims.table import CLAIMS_TABLE, SUMMARY_KIND, Row
from experiments.claims.verdict import (
    REPRODUCED,
    SIGN_TEST,
    SIGN_TEST_P,
    SUMMARY,
    combine,
    row_verdict,
    sign_test_p,
    wilson_interval,
)

COLUMNS = [
    "claim",
    "kind",
    "statement",
    "metric",
    "median",
    "q10",
    "q90",
    "n",
    "n_pass",
    "ci_low",
    "ci_high",
    "threshold",
    "threshold_value",
    "rule",
    "counted",
    "verdict",
    "reason",
]


@dataclass
class Evidence:
    """What one row is judged on.

    Attributes
    ----------
    values
        The row's metric, one value per run (for a sign test: per stable seed).
    stable
        Whether each run stayed in the plant's envelope.
    limit
        The threshold the criterion compares with (a scalar, or one per run).
    threshold_value
        The number written to ``threshold_value`` (NaN when ``limit`` is per run).
    facts
        The computed fields of the row's templates.
    passed
        Precomputed pass/fail per run, for a compound criterion (``"cstr"``).
    """

    values: Sequence[float]
    stable: Sequence[bool]
    limit: float | Sequence[float] = math.nan
    threshold_value: float = math.nan
    facts: dict[str, Any] = field(default_factory=dict)
    passed: Sequence[bool] | None = None


def quantile(values: Iterable[float], q: float) -> float:
    """Linear-interpolation quantile that keeps ±inf (an unstable run) instead of NaN.

    NaN values are left out; between a finite value and an infinite one the
    quantile is the infinite one (numpy would give NaN).
    """
    x = np.sort(np.asarray([v for v in values if not np.isnan(v)]))
    if x.size == 0:
        return math.nan
    pos = q * (x.size - 1)
    lo, hi = math.floor(pos), math.ceil(pos)
    a, b = float(x[lo]), float(x[hi])
    if pos == lo:
        return a
    if math.isinf(b) or math.isinf(a):
        return b if math.isinf(b) else a
    return a + (b - a) * (pos - lo)


def build_row(spec: Row, ev: Evidence) -> dict[str, Any]:
    """One row of ``claims.csv``: ``spec``'s criterion and rule applied to ``ev``."""
    vals = np.asarray(ev.values, dtype=float)
    facts = dict(ev.facts)
    if spec.rule == SIGN_TEST:
        n = int(vals.size)
        n_pass = int(np.sum(vals < 0))
        facts.update(n_negative=n_pass, p=sign_test_p(n_pass, n))
        threshold_value = SIGN_TEST_P
    else:
        passed = (
            np.array([bool(p) for p in ev.passed])
            if ev.passed is not None
            else crit.CRITERIA[spec.criterion](vals, ev.stable, ev.limit)
        )
        n, n_pass = int(passed.size), int(passed.sum())
        threshold_value = ev.threshold_value
    facts.update(
        n=n,
        n_pass=n_pass,
        threshold_value=threshold_value,
        median=quantile(vals, 0.5),
    )
    ci_low, ci_high = wilson_interval(n_pass, n)
    return {
        "claim": spec.id,
        "kind": spec.kind,
        "statement": spec.statement.format(**facts),
        "metric": spec.metric.format(**facts),
        "median": quantile(vals, 0.5),
        "q10": quantile(vals, 0.1),
        "q90": quantile(vals, 0.9),
        "n": n,
        "n_pass": n_pass,
        "ci_low": ci_low,
        "ci_high": ci_high,
        "threshold": spec.threshold.format(**facts),
        "threshold_value": threshold_value,
        "rule": spec.rule,
        "counted": spec.counted,
        "verdict": row_verdict(spec.rule, n_pass, n, threshold_value),
        "reason": spec.reason.format(**facts),
    }


def summary_row(claim: str, subs: Sequence[dict[str, Any]], n_runs: int) -> dict[str, Any]:
    """A claim's summary row: :func:`~experiments.claims.verdict.combine` of its counted rows."""
    spec = next(c for c in CLAIMS_TABLE if c.id == claim)
    counted = [r for r in subs if r["counted"]]
    verdict = combine(r["verdict"] for r in counted)
    return {
        "claim": claim,
        "kind": SUMMARY_KIND,
        "statement": spec.statement,
        "metric": "verdicts of the counted sub-claims",
        "median": math.nan,
        "q10": math.nan,
        "q90": math.nan,
        "n": n_runs,
        "n_pass": sum(r["verdict"] == REPRODUCED for r in counted),
        "ci_low": math.nan,  # a count of sub-claims, not a pass fraction of runs
        "ci_high": math.nan,
        "threshold": f"all of {', '.join(r['claim'] for r in counted)} reproduced",
        "threshold_value": math.nan,
        "rule": SUMMARY,
        "counted": False,
        "verdict": verdict,
        "reason": ", ".join(f"{r['claim']} {r['verdict']}" for r in subs)
        + f"; counted: {', '.join(r['claim'] for r in counted)}; n = runs behind the claim.",
    }
