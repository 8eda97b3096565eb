"""The verdict rule: one function from the numbers in ``claims.csv`` to the verdict.

Every row of ``results/claims.csv`` carries the numbers its verdict is computed
from (``n``, ``n_pass``, ``threshold_value``, ``counted``, ``rule``), and
:func:`recompute` gives the verdict back from those columns alone (a test does
this for every committed row). The rule, also in the README:

``rule = fraction`` (a claim of the paper, one pass/fail per run)
    With ``f = n_pass / n``: **reproduced** if ``f >= 0.9``, **not reproduced**
    if ``f <= 0.1`` or ``n = 0`` (no run to judge), **partly** otherwise. "Reproduced"
    tolerates one failing seed in ten (a claim about typical behaviour, not
    about every noise realisation); "not reproduced" is its mirror image.
``rule = counted sub-claims`` (a claim's summary row)
    Reproduced if every sub-claim row with ``counted`` true is reproduced, not
    reproduced if every one is not reproduced (or none is counted), partly
    otherwise. ``n`` is the number of runs behind the claim, ``n_pass`` the
    number of counted sub-claims reproduced.
``rule = sign test`` (a finding of this replication, not a claim of the paper)
    ``n`` stable seeds of which ``n_pass`` have a negative mean signed offset;
    the two-sided binomial sign test's p-value against ``threshold_value``
    (0.05): **finding: systematic** if ``p < 0.05``, else **finding: not
    systematic**.
``rule = all runs`` (a finding: a property checked on every run of a sweep)
    **finding: holds** if ``n_pass = n > 0``, else **finding: does not hold**.

Beside each pass fraction ``claims.csv`` gives its 95 % Wilson score interval
``[ci_low, ci_high]`` (:func:`wilson_interval`); it describes how well ``n`` seeds
pin the fraction down and takes no part in the verdict.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

REPRODUCED = "reproduced"
PARTLY = "partly"
NOT_REPRODUCED = "not reproduced"
VERDICTS = (REPRODUCED, PARTLY, NOT_REPRODUCED)
SYSTEMATIC = "finding: systematic"
NOT_SYSTEMATIC = "finding: not systematic"
HOLDS = "finding: holds"
DOES_NOT_HOLD = "finding: does not hold"
FINDINGS = (SYSTEMATIC, NOT_SYSTEMATIC, HOLDS, DOES_NOT_HOLD)

FRACTION = "fraction"
SUMMARY = "counted sub-claims"
SIGN_TEST = "sign test"
ALL_RUNS = "all runs"
RULES = (FRACTION, SUMMARY, SIGN_TEST, ALL_RUNS)

PASS_REPRODUCED = 0.9
PASS_NOT_REPRODUCED = 0.1
SIGN_TEST_P = 0.05  # the sign test's significance level (two-sided)
WILSON_Z = 1.959963984540054  # the standard normal's 97.5 % quantile: a two-sided 95 % interval


def wilson_interval(k: int, n: int, z: float = WILSON_Z) -> tuple[float, float]:
    """The Wilson score interval of a binomial fraction ``k / n`` (95 % by default).

    With p̂ = k/n, the interval is

        (p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n),

    the set of p whose score test ``|p̂ − p| / √(p(1 − p)/n) <= z`` does not
    reject (Wilson 1927). Unlike p̂ ± z√(p̂(1 − p̂)/n) it stays inside [0, 1] and
    is not empty at k = 0 or k = n. ``n = 0`` gives ``(nan, nan)``.
    """
    if k < 0 or k > n:  # (n < 0 implies one of the two)
        raise ValueError(f"n_pass: must be in [0, n = {n}], got {k}")
    if n == 0:
        return math.nan, math.nan
    p = k / n
    z2 = z * z
    centre = p + z2 / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    denom = 1 + z2 / n
    lo = 0.0 if k == 0 else (centre - half) / denom
    hi = 1.0 if k == n else (centre + half) / denom
    return lo, hi


def fraction_verdict(n_pass: int, n: int) -> str:
    """``rule = fraction``: the verdict of a sub-claim passed by ``n_pass`` of ``n`` runs."""
    if n_pass < 0 or n_pass > n:
        raise ValueError(f"n_pass: must be in [0, n = {n}], got {n_pass}")
    if n == 0:
        return NOT_REPRODUCED
    f = n_pass / n
    if f >= PASS_REPRODUCED:
        return REPRODUCED
    if f <= PASS_NOT_REPRODUCED:
        return NOT_REPRODUCED
    return PARTLY


def combine(verdicts: Iterable[str]) -> str:
    """``rule = counted sub-claims``: a claim's verdict from its counted sub-claims."""
    vs = list(verdicts)
    if not vs:
        return NOT_REPRODUCED
    if all(v == REPRODUCED for v in vs):
        return REPRODUCED
    if all(v == NOT_REPRODUCED for v in vs):
        return NOT_REPRODUCED
    return PARTLY


def sign_test_p(n_negative: int, n: int) -> float:
    """Two-sided binomial sign test of ``n_negative`` of ``n`` against 1/2 (NaN if n = 0)."""
    if n == 0:
        return math.nan
    from scipy.stats import binomtest

    return float(binomtest(n_negative, n).pvalue)  # against p = 1/2, scipy's default


def sign_verdict(n_negative: int, n: int, p_cut: float = SIGN_TEST_P) -> str:
    """``rule = sign test``: systematic when the sign test rejects a symmetric sign."""
    # n = 0 gives p = NaN, and NaN < p_cut is false: no evidence, not systematic
    return SYSTEMATIC if sign_test_p(n_negative, n) < p_cut else NOT_SYSTEMATIC


def all_runs_verdict(n_pass: int, n: int) -> str:
    """``rule = all runs``: the finding holds when every run (at least one) passes."""
    return HOLDS if n > 0 and n_pass == n else DOES_NOT_HOLD


def row_verdict(rule: str, n_pass: int, n: int, threshold_value: float = math.nan) -> str:
    """The verdict of a row that is not a summary, from its ``rule``, ``n_pass``, ``n``."""
    if rule == FRACTION:
        return fraction_verdict(n_pass, n)
    if rule == SIGN_TEST:
        return sign_verdict(n_pass, n, threshold_value)
    if rule == ALL_RUNS:
        return all_runs_verdict(n_pass, n)
    raise ValueError(f"rule: must be one of {[r for r in RULES if r != SUMMARY]}, got {rule!r}")


def recompute(rows: Sequence[Mapping[str, object]]) -> list[str]:
    """Every verdict of a claims table, from ``rule``, ``n``, ``n_pass``, ``threshold_value``
    and, for a summary, the ``verdict`` and ``counted`` of its own sub-claim rows.

    A summary row's sub-claims are the rows whose ``claim`` starts with its id
    and is one character longer (``C2`` → ``C2a`` … ``C2f``, ``C5λ``).
    """
    out = []
    for r in rows:
        if r["rule"] == SUMMARY:
            cid = str(r["claim"])
            subs = [
                s
                for s in rows
                if str(s["claim"]).startswith(cid) and len(str(s["claim"])) == len(cid) + 1
            ]
            out.append(combine(str(s["verdict"]) for s in subs if _true(s["counted"])))
        else:
            out.append(
                row_verdict(
                    str(r["rule"]),
                    int(r["n_pass"]),  # type: ignore[call-overload]
                    int(r["n"]),  # type: ignore[call-overload]
                    float(r["threshold_value"]),  # type: ignore[arg-type]
                )
            )
    return out


def _true(v: object) -> bool:
    """``counted`` as read from a CSV (bool, 0/1 or the strings True/False)."""
    if isinstance(v, str):
        return v.strip().lower() in ("true", "1", "yes")
    return bool(v)
