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
from . import power
from .spec import SUMMARY_KIND, Claim, Row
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
    "detectable",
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
    noise
        The noise model of the row's test (:mod:`experiments.claims.power`), from which
        ``detectable`` is computed; None: the row's test has none (``detectable`` NaN).
    levels
        The row's metric per setpoint level, one value per run as ``values``
        (``results/claims_by_level.csv``); None: not broken down.
    """

    values: Sequence[float]
    stable: Sequence[bool]
    limit: float | Sequence[float] = math.nan
    threshold_value: float = math.nan
    facts: dict[str, Any] = field(default_factory=dict)
    passed: Sequence[bool] | None = None
    deterministic: bool = False
    noise: power.Noise | None = None
    levels: dict[float, Sequence[float]] | None = None


LEVEL_COLUMNS = ["claim", "level", "median", "q10", "q90", "n", "n_pass"]


def level_rows(spec: Row, ev: Evidence) -> list[dict[str, Any]]:
    """``claims_by_level.csv``'s rows of one row: its metric at each setpoint level, judged
    by the row's own criterion and limit (a run without a measured segment at a level has
    NaN there, which never passes)."""
    if spec.rule != FRACTION or not ev.levels:
        return []
    out = []
    for level, values in sorted(ev.levels.items()):
        vals = np.asarray(values, dtype=float)
        passed = crit.CRITERIA[spec.criterion](vals, ev.stable, ev.limit)
        n, n_pass = int(passed.size), int(passed.sum())
        out.append(
            {"claim": spec.id, "level": float(level), **_spread(vals), "n": n, "n_pass": n_pass}
        )
    return out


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


def _spread(vals: np.ndarray) -> dict[str, float]:
    """The ``median``, ``q10`` and ``q90`` columns of a row's values."""
    return {"median": quantile(vals, 0.5), "q10": quantile(vals, 0.1), "q90": quantile(vals, 0.9)}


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
    least = row_detectable(spec, ev, n, threshold_value, cuts)
    ci = (math.nan, math.nan) if ev.deterministic else wilson_interval(n_pass, n)
    edge = spec.rule == FRACTION and not ev.deterministic and borderline(n_pass, n, cuts)
    reason = spec.untestable if verdict == NOT_TESTABLE else spec.reason
    return {
        "claim": spec.id,
        "kind": spec.kind,
        "statement": spec.statement.format(**facts),
        "metric": spec.metric.format(**facts),
        **_spread(vals),
        "n": n,
        "n_pass": n_pass,
        "ci_low": ci[0],
        "ci_high": ci[1],
        "deterministic": bool(ev.deterministic),
        "borderline": bool(edge),
        "threshold": spec.threshold.format(**facts),
        "threshold_value": threshold_value,
        "detectable": least,
        "rule": spec.rule,
        "counted": spec.counted,
        "verdict": verdict,
        "robust": UNLABELLED,
        "reason": _borderline_note(edge, n_pass, n, ci, cuts)
        + reason.format(**facts)
        + _power_note(ev.noise, least, threshold_value, n),
    }


def row_detectable(spec: Row, ev: Evidence, n: int, cutoff: float, cuts: Cuts) -> float:
    """``detectable``: the smallest effect the row's test detects with 80 % power
    (:func:`experiments.claims.power.detectable`); NaN for a row without a noise model."""
    if spec.rule != FRACTION or ev.noise is None or n == 0:
        return math.nan
    return power.detectable(ev.noise, cutoff, n, cuts)


_EFFECT = {
    power.OFFSET_ABOVE: "an offset (in every window)",
    power.OFFSET_WITHIN: "an offset (in every window)",
    power.RATIO_ABOVE: "a ratio",
    power.RATIO_WITHIN: "a ratio",
}


def _power_note(noise: power.Noise | None, least: float, cutoff: float, n: int) -> str:
    """' Power: …' when the row's ``detectable`` lies beyond its cut-off, else ''."""
    if noise is None or not (math.isfinite(least) and least > cutoff * (1 + 1e-12)):
        return ""
    verdict = "reproduced" if power.detects_reproduced(noise.kind) else "not reproduced"
    return (
        f" Power: the test calls {_EFFECT[noise.kind]} {verdict} with 80 % power only from "
        f"{least:.3g} on (n = {n}), beyond its cut-off {cutoff:.3g}: smaller effects go unseen."
    )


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
    spec: Claim, subs: Sequence[dict[str, Any]], n_runs: int, cuts: Cuts = DEFAULT_CUTS
) -> dict[str, Any]:
    """A claim's summary row: :func:`~experiments.claims.verdict.combine` of its counted rows.

    Its reason lists the sub-claims proper (one letter after the claim's id; the rows
    beyond the paper are counted, not listed), says which counted rows are not testable,
    and which borderline rows the verdict rests on (then the row is ``borderline``).
    """
    claim = spec.id
    counted = [r for r in subs if r["counted"]]
    verdict = combine(r["verdict"] for r in counted)
    rests = summary_rests_on(counted, cuts)
    untestable = [r["claim"] for r in counted if r["verdict"] == NOT_TESTABLE]
    own = [r for r in subs if len(str(r["claim"])) == len(claim) + 1 or r["counted"]]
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
        "detectable": math.nan,
        "rule": SUMMARY,
        "counted": False,
        "verdict": verdict,
        "robust": UNLABELLED,
        "reason": ", ".join(f"{r['claim']} {r['verdict']}" for r in own)
        + (f" ({beyond} rows beyond the paper, not counted)" if beyond else "")
        + f"; counted: {', '.join(r['claim'] for r in counted)}; n = runs behind the claim."
        + notes,
    }
