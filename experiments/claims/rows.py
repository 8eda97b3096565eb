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

from . import criteria as crit
from .table import CLAIMS_TABLE, SUMMARY_KIND, Row
from .verdict import (
    DEFAULT_CUTS,
    FRACTION,
    NOT_TESTABLE,
    REPRODUCED,
    SIGN_TEST,
    SUMMARY,
    Cuts,
    borderline,
    combine,
    row_verdict,
    sign_test_p,
    summary_rests_on,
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
    "deterministic",
    "borderline",
    "threshold",
    "threshold_value",
    "rule",
    "counted",
    "verdict",
    "robust",
    "reason",
]
UNLABELLED = ""  # ``robust`` before the multiverse has labelled the row (experiments.robustness)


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
    deterministic
        Every run behind the row is deterministic (one run per configuration, no
        seed to vary): no Wilson interval, never borderline.
    """

    values: Sequence[float]
    stable: Sequence[bool]
    limit: float | Sequence[float] = math.nan
    threshold_value: float = math.nan
    facts: dict[str, Any] = field(default_factory=dict)
    passed: Sequence[bool] | None = None
    deterministic: bool = False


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


def build_row(spec: Row, ev: Evidence, cuts: Cuts = DEFAULT_CUTS) -> dict[str, Any]:
    """One row of ``claims.csv``: ``spec``'s criterion and rule applied to ``ev``."""
    vals = np.asarray(ev.values, dtype=float)
    facts = dict(ev.facts)
    if spec.rule == SIGN_TEST:
        n = int(vals.size)
        n_pass = int(np.sum(vals < 0))
        facts.update(n_negative=n_pass, p=sign_test_p(n_pass, n))
        threshold_value = cuts.sign_p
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
    verdict = row_verdict(spec.rule, n_pass, n, threshold_value, cuts)
    ci = (math.nan, math.nan) if ev.deterministic else wilson_interval(n_pass, n)
    edge = spec.rule == FRACTION and not ev.deterministic and borderline(n_pass, n, cuts)
    reason = spec.untestable if verdict == NOT_TESTABLE else spec.reason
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
        "ci_low": ci[0],
        "ci_high": ci[1],
        "deterministic": bool(ev.deterministic),
        "borderline": bool(edge),
        "threshold": spec.threshold.format(**facts),
        "threshold_value": threshold_value,
        "rule": spec.rule,
        "counted": spec.counted,
        "verdict": verdict,
        "robust": UNLABELLED,
        "reason": _borderline_note(edge, n_pass, n, ci, cuts) + reason.format(**facts),
    }


def _borderline_note(edge: bool, n_pass: int, n: int, ci: tuple[float, float], cuts: Cuts) -> str:
    """'Borderline: …' for a row whose Wilson interval holds a cut-off, else ''."""
    if not edge:
        return ""
    held = [c for c in (cuts.reproduced, cuts.not_reproduced) if ci[0] <= c <= ci[1]]
    return (
        f"Borderline: {n_pass}/{n} = {n_pass / n:.3g}, interval {ci[0]:.3g}–{ci[1]:.3g} "
        f"holds the cut-off {held[0]:g}. "
    )


def summary_row(
    claim: str, subs: Sequence[dict[str, Any]], n_runs: int, cuts: Cuts = DEFAULT_CUTS
) -> dict[str, Any]:
    """A claim's summary row: :func:`~experiments.claims.verdict.combine` of its counted rows.

    Its reason lists the sub-claims proper (one letter after the claim's id; the rows
    beyond the paper are counted, not listed), says which counted rows are not testable,
    and which borderline rows the verdict rests on (then the row is ``borderline``).
    """
    spec = next(c for c in CLAIMS_TABLE if c.id == claim)
    counted = [r for r in subs if r["counted"]]
    verdict = combine(r["verdict"] for r in counted)
    rests = summary_rests_on(counted, cuts)
    untestable = [r["claim"] for r in counted if r["verdict"] == NOT_TESTABLE]
    own = [r for r in subs if len(str(r["claim"])) == len(claim) + 1]
    beyond = len(subs) - len(own)
    notes = ""
    if untestable:
        notes += (
            f" {len(untestable)} of {len(counted)} counted sub-claims not testable "
            f"({', '.join(untestable)}), left out of the verdict."
        )
    if rests:
        notes += f" The verdict rests on borderline {', '.join(rests)}."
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
        "deterministic": False,
        "borderline": bool(rests),
        "threshold": f"all of {', '.join(r['claim'] for r in counted)} reproduced",
        "threshold_value": math.nan,
        "rule": SUMMARY,
        "counted": False,
        "verdict": verdict,
        "robust": UNLABELLED,
        "reason": ", ".join(f"{r['claim']} {r['verdict']}" for r in own)
        + (f" ({beyond} rows beyond the paper, not counted)" if beyond else "")
        + f"; counted: {', '.join(r['claim'] for r in counted)}; n = runs behind the claim."
        + notes,
    }
