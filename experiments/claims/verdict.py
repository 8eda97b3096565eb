"""The verdict rule: one function from the numbers in ``claims.csv`` to the verdict.

Every row of ``results/claims.csv`` carries the numbers its verdict is computed
from (``n``, ``n_pass``, ``threshold_value``, ``counted``, ``rule``), and
:func:`recompute` gives the verdict back from those columns alone (a test does
this for every committed row). The rule, also in the README:

``rule = fraction`` (a claim of the paper, one pass/fail per run)
    With ``f = n_pass / n``: **reproduced** if ``f >= 0.9``, **not reproduced**
    if ``f <= 0.1``, **partly** otherwise; **not testable** if ``n = 0``: no run
    meets the claim's premise (e.g. a claim about stable loops whose every run is
    unstable), so the claim is neither confirmed nor refuted. "Reproduced"
    tolerates one failing seed in ten (a claim about typical behaviour, not
    about every noise realisation); "not reproduced" is its mirror image. The
    cut-offs are :class:`Cuts` (X3 of method §11.1: the multiverse also judges
    with 0.8/0.2 and 0.95/0.05).
``rule = counted sub-claims`` (a claim's summary row)
    Over the counted sub-claims that are testable: reproduced if every one is
    reproduced, not reproduced if every one is not reproduced, partly
    otherwise; **not testable** if none is (or none is counted). ``n`` is the
    number of runs behind the claim, ``n_pass`` the number of counted sub-claims
    reproduced.
``rule = sign test`` (a finding of this replication, not a claim of the paper)
    ``n`` stable seeds of which ``n_pass`` have a negative mean signed offset;
    the two-sided binomial sign test's p-value against ``threshold_value``
    (0.05): **finding: systematic** if ``p < 0.05``, else **finding: not
    systematic**; **not testable** without a stable seed.
``rule = all runs`` (a finding: a property checked on every run of a sweep)
    **finding: holds** if ``n_pass = n > 0``, else **finding: does not hold**
    (**not testable** if ``n = 0``).

Beside each pass fraction ``claims.csv`` gives its 95 % Wilson score interval
``[ci_low, ci_high]`` (:func:`wilson_interval`); it describes how well ``n`` seeds
pin the fraction down. A row whose interval contains the cut-off next to its
fraction is **borderline** (:func:`borderline`): the seeds do not settle on which
side of the cut-off it lies, whatever the verdict says. A deterministic row (its
runs do not depend on the seed) has no interval and is never borderline. A
summary rests on a borderline row when moving that row across its cut-off would
change the summary's verdict (:func:`summary_rests_on`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import pandas as pd

REPRODUCED = "reproduced"
PARTLY = "partly"
NOT_REPRODUCED = "not reproduced"
NOT_TESTABLE = "not testable"  # no run meets the claim's premise (n = 0)
VERDICTS = (REPRODUCED, PARTLY, NOT_REPRODUCED, NOT_TESTABLE)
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
WILSON_CONFIDENCE = 0.95  # a two-sided 95 % interval


@dataclass(frozen=True)
class Cuts:
    """The fraction rule's cut-offs (X3, method §11.1) and the sign test's level."""

    reproduced: float = PASS_REPRODUCED
    not_reproduced: float = PASS_NOT_REPRODUCED
    sign_p: float = SIGN_TEST_P

    def __post_init__(self) -> None:
        if not 0.0 <= self.not_reproduced < self.reproduced <= 1.0:
            raise ValueError(
                "cuts: must satisfy 0 <= not_reproduced < reproduced <= 1, got "
                f"{self.not_reproduced:g}, {self.reproduced:g}"
            )

    @property
    def label(self) -> str:
        """``0.9/0.1``."""
        return f"{self.reproduced:g}/{self.not_reproduced:g}"


DEFAULT_CUTS = Cuts()


def wilson_interval(k: int, n: int, confidence: float = WILSON_CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval of a binomial fraction ``k / n`` (95 % by default).

    With p̂ = k/n and z the standard normal's ``(1 + confidence)/2`` quantile, the
    interval is

        (p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n),

    the set of p whose score test ``|p̂ − p| / √(p(1 − p)/n) <= z`` does not
    reject (Wilson 1927), computed by :func:`scipy.stats.binomtest`'s
    ``proportion_ci(method="wilson")``. Unlike p̂ ± z√(p̂(1 − p̂)/n) it stays inside
    [0, 1] and is not empty at k = 0 or k = n. ``n = 0`` gives ``(nan, nan)``.
    """
    if k < 0 or k > n:  # (n < 0 implies one of the two)
        raise ValueError(f"n_pass: must be in [0, n = {n}], got {k}")
    if n == 0:
        return math.nan, math.nan
    from scipy.stats import binomtest  # ~0.3 s to import: only where an interval is wanted

    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def fraction_verdict(n_pass: int, n: int, cuts: Cuts = DEFAULT_CUTS) -> str:
    """``rule = fraction``: the verdict of a sub-claim passed by ``n_pass`` of ``n`` runs."""
    if n_pass < 0 or n_pass > n:
        raise ValueError(f"n_pass: must be in [0, n = {n}], got {n_pass}")
    if n == 0:
        return NOT_TESTABLE
    f = n_pass / n
    if f >= cuts.reproduced:
        return REPRODUCED
    if f <= cuts.not_reproduced:
        return NOT_REPRODUCED
    return PARTLY


def borderline(n_pass: int, n: int, cuts: Cuts = DEFAULT_CUTS) -> bool:
    """Whether the Wilson interval of ``n_pass / n`` contains a cut-off of the fraction rule.

    Only the cut-offs that bound the fraction's own verdict count (a fraction of
    0.9 is borderline when its interval reaches below 0.9; its interval reaching
    0.1 cannot happen). ``n = 0`` is never borderline (not testable).
    """
    if n == 0:
        return False
    lo, hi = wilson_interval(n_pass, n)
    return any(lo <= c <= hi for c in (cuts.reproduced, cuts.not_reproduced))


def neighbour(n_pass: int, n: int, cuts: Cuts = DEFAULT_CUTS) -> str | None:
    """The verdict on the other side of the cut-off that a borderline row's interval holds."""
    if not borderline(n_pass, n, cuts):
        return None
    lo, hi = wilson_interval(n_pass, n)
    f = n_pass / n
    for c in (cuts.reproduced, cuts.not_reproduced):
        if lo <= c <= hi:
            if c == cuts.reproduced:
                return PARTLY if f >= c else REPRODUCED
            return PARTLY if f <= c else NOT_REPRODUCED
    raise AssertionError("borderline() found a cut-off")  # pragma: no cover  # pragma: no mutate


def combine(verdicts: Iterable[str]) -> str:
    """``rule = counted sub-claims``: a claim's verdict from its counted sub-claims.

    Not-testable sub-claims are left out; none testable (or none at all) is not testable.
    """
    vs = [v for v in verdicts if v != NOT_TESTABLE]
    if not vs:
        return NOT_TESTABLE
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
    if n == 0:
        return NOT_TESTABLE  # no stable seed whose sign could be tested
    return SYSTEMATIC if sign_test_p(n_negative, n) < p_cut else NOT_SYSTEMATIC


def all_runs_verdict(n_pass: int, n: int) -> str:
    """``rule = all runs``: the finding holds when every run (at least one) passes."""
    if n == 0:
        return NOT_TESTABLE
    return HOLDS if n_pass == n else DOES_NOT_HOLD


def row_verdict(
    rule: str, n_pass: int, n: int, threshold_value: float = math.nan, cuts: Cuts = DEFAULT_CUTS
) -> str:
    """The verdict of a row that is not a summary, from its ``rule``, ``n_pass``, ``n``."""
    if rule == FRACTION:
        return fraction_verdict(n_pass, n, cuts)
    if rule == SIGN_TEST:
        return sign_verdict(n_pass, n, threshold_value)
    if rule == ALL_RUNS:
        return all_runs_verdict(n_pass, n)
    raise ValueError(f"rule: must be one of {[r for r in RULES if r != SUMMARY]}, got {rule!r}")


def summary_rests_on(subs: Sequence[Mapping[str, object]], cuts: Cuts = DEFAULT_CUTS) -> list[str]:
    """The counted, borderline sub-claims whose move across their cut-off would change the
    summary's verdict (``subs``: rows with ``claim``, ``verdict``, ``counted``, ``rule``,
    ``n``, ``n_pass`` and ``borderline``)."""
    counted = [s for s in subs if is_true(s["counted"])]
    here = combine(str(s["verdict"]) for s in counted)
    out = []
    for i, s in enumerate(counted):
        if str(s["rule"]) != FRACTION or not is_true(s["borderline"]):
            continue
        other = neighbour(int(s["n_pass"]), int(s["n"]), cuts)  # type: ignore[call-overload]
        moved = [other if j == i else str(t["verdict"]) for j, t in enumerate(counted)]
        if other is not None and combine(moved) != here:
            out.append(str(s["claim"]))
    return out


def recompute(rows: Sequence[Mapping[str, object]], cuts: Cuts = DEFAULT_CUTS) -> list[str]:
    """Every verdict of a claims table, from ``rule``, ``n``, ``n_pass``, ``threshold_value``
    and, for a summary, the ``verdict`` and ``counted`` of its own sub-claim rows (``cuts``:
    the fraction rule's cut-offs the table was judged with).

    A summary row's sub-claims are the other rows whose ``claim`` starts with its id
    (``C2`` → ``C2a`` … ``C2g``, ``C2e-persists``, ``C5λ``, ``C5-load-model2``); its
    verdict combines the counted ones.
    """
    out = []
    for r in rows:
        if r["rule"] == SUMMARY:
            cid = str(r["claim"])
            subs = [s for s in rows if str(s["claim"]).startswith(cid) and s["rule"] != SUMMARY]
            out.append(combine(str(s["verdict"]) for s in subs if is_true(s["counted"])))
        else:
            out.append(
                row_verdict(
                    str(r["rule"]),
                    int(r["n_pass"]),  # type: ignore[call-overload]
                    int(r["n"]),  # type: ignore[call-overload]
                    float(r["threshold_value"]),  # type: ignore[arg-type]
                    cuts,
                )
            )
    return out


TRUE_TEXT = ("true", "1", "1.0", "yes")
"""How a true flag reads in a CSV cell, stripped and lower-cased (``True``, ``1``, ``1.0``)."""


def is_true(v: object) -> bool:
    """A flag cell as a CSV gives it back: True for ``True``, ``1``, ``1.0``, ``"True"``,
    ``"yes"`` (any case); False for ``False``, ``0``, ``"False"``, NaN and an empty cell.

    Not ``bool(v)`` nor ``Series.astype(bool)``: they read the string ``"False"`` and
    NaN as true.
    """
    return str(v).strip().lower() in TRUE_TEXT


def true_cells(col: pd.Series) -> pd.Series:
    """:func:`is_true` of every cell of a flag column (a boolean Series)."""
    return col.astype(str).str.strip().str.lower().isin(TRUE_TEXT)
