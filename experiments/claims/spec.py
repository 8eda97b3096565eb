"""The claims table's building blocks: the row and claim records, the two kinds of row,
where each threshold's number comes from, and the templates several claim families share."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from nlgpc.noise import NOISE_K

from ..app.io import RESULTS
from .keys import RunKey
from .thresholds import (
    CSTR_SETTLE_FRACTION,
    EXCURSION_RANGES,
    MORE_ACTIVE_RATIO,
    SIMILAR_FACTOR,
)
from .verdict import FRACTION, SIGN_TEST, SIGN_TEST_P

if TYPE_CHECKING:  # the evidence's types only: evidence.py builds on this module's rows
    from .evidence import Evaluated, Frames, Judge

SENSITIVITY = "Sensitivity:"
BEYOND = "Beyond the paper:"  # statements of uncounted rows that go past what the paper tested
CLAIM, FINDING, SUMMARY_KIND = "claim", "finding", "summary"

# Where the thresholds come from: a formula with its inputs, or a constant with its reason.
NOISE_SOURCE = (
    f"formula: {NOISE_K:g} standard errors of a 10-sample mean of the plant's open-loop output "
    "noise ξ/A, k·σ·sqrt(Σ h_k²) with h = (impulse response of 1/A) * box(10)/10; inputs: "
    "the plant's A and noise variance (offset_noise_threshold)"
)
SIMILAR_SOURCE = (
    f"constant {SIMILAR_FACTOR:g}: 'similar' = a ratio within a factor {SIMILAR_FACTOR:g} "
    "either way (symmetric on a log scale), a difference of less than a quarter"
)
ACTIVE_SOURCE = f"constant {MORE_ACTIVE_RATIO:g}: strictly more input movement than GPC"
EXCURSION_SOURCE = (
    f"constant {EXCURSION_RANGES:g}: leaving the setpoint range by more than the range itself "
    "(a 100 % overshoot), or the |y| > 100 envelope"
)
PER_SEED_SOURCE = "per seed: the same seed's IAE_post of GPC at Table 1's λ"
CSTR_SOURCE = (
    "formula: the 5 % band of the setpoint step (method §13 settling band) × |473 − 463| K; "
    f"constant {CSTR_SETTLE_FRACTION:g}: settled within that fraction of a setpoint segment"
)
SIGN_SOURCE = f"constant {SIGN_TEST_P:g}: the usual two-sided significance level"
CONCENTRATION_SOURCE = "constant 1: NLGPC's excess over GPC larger near the changes than between"


@dataclass(frozen=True)
class Row:
    """One row of the claims table (a sub-claim or a finding).

    Attributes
    ----------
    id, claim
        ``C2a`` and the claim it belongs to, ``C2``.
    statement
        What is tested, in one sentence.
    quote
        The paper's words behind it ('' for a finding the paper does not state).
    runs
        The runs it needs (experiment presets and settings, over which seeds).
    metric
        The metric, as the ``metric`` column shows it.
    criterion
        The per-run comparison, a key of :data:`~experiments.claims.criteria.CRITERIA`
        (``"cstr"`` for C6's compound criterion, ``""`` for a sign test).
    threshold
        The ``threshold`` column, a template over the evidence (``{threshold_value:.3g}``).
    source
        Where the threshold's number comes from.
    reason
        The reason template, over computed fields only.
    counted
        Whether it counts toward its claim's summary verdict.
    kind
        ``claim`` (a statement of the paper) or ``finding`` (this replication's own).
    rule
        The verdict rule (:mod:`experiments.claims.verdict`).
    untestable
        The reason template when no run meets the row's premise (``n = 0``, verdict
        "not testable"): which premise and why none meets it.
    """

    id: str
    claim: str
    statement: str
    quote: str
    runs: str
    metric: str
    criterion: str
    threshold: str
    source: str
    reason: str
    counted: bool = True
    kind: str = CLAIM
    rule: str = FRACTION
    untestable: str = "Not testable: no run to judge."


@dataclass(frozen=True)
class Scope:
    """What a claim's runs and evidence depend on besides the seeds.

    Attributes
    ----------
    disturbances
        With C5, also the disturbance rows (:mod:`experiments.claims.disturbance`).
    results_dir
        Where the tuning map's CSV is (C2, C3's ``-map`` runs).
    """

    disturbances: bool = True
    results_dir: Path = RESULTS


@dataclass(frozen=True, kw_only=True)
class Claim:
    """A claim of the paper, whole: what it says, its rows, its runs and its evidence.

    Each claim's module exports one (C2 and C3 share a module, so it exports two);
    :mod:`experiments.claims.table` lists them in claim order.

    Attributes
    ----------
    id, statement, quote, short
        ``C4``, what is claimed, the paper's words behind it and a short form for tables.
    rows
        Its rows of the claims table, in table order.
    keys
        The runs it needs before any best GPC λ is known (stage 1 of
        :mod:`experiments.claims.plan`), for a :class:`Scope`.
    evaluate
        Its rows' evidence (by row id) and the sweeps behind them, from every run's records.
    runs
        Whether a run counts toward its summary row's ``n`` (the runs behind the claim).
    later
        The runs of each later stage, from the records of the stages before (C2, C3: the
        "much tuning" variants at the best λ, then the persistence runs).
    row_runs
        The runs row ``id`` is judged on where they are not :attr:`runs` (the disturbance
        rows', a ``-map`` row's …), else ``None``.
    """

    id: str
    statement: str
    quote: str
    short: str = ""
    rows: tuple[Row, ...] = ()
    keys: Callable[[Scope], Sequence[RunKey]]
    evaluate: Callable[[Frames, Judge, Scope], Evaluated]
    runs: Callable[[RunKey], bool]
    later: tuple[Callable[[Frames], Sequence[RunKey]], ...] = ()
    row_runs: Callable[[str], Callable[[RunKey], bool] | None] = lambda rid: None


SIGN_REASON = (
    "{n_negative} of {n} stable seeds have y above w on average (sign test p = {p:.2g}); "
    "{n_x_clipped} of them had x clipped at least once (median {median_x_clips:.3g} x clips)."
)
_GPCSIGN_REASON = (
    "{n_negative} of {n} stable seeds have y above w on average, {n_positive} below (sign test "
    "p = {p:.2g}); GPC at {tuning}."
)
OFFSET_REASON = (
    "{n_pass}/{n} seeds stable and within {threshold_value:.3g} ({unstable_note}; median "
    "IAE_post {median_iae_post:.3g})."
)


def offset_row(
    rid: str, claim: str, statement: str, quote: str, runs: str, reason: str = OFFSET_REASON
) -> Row:
    """A "controls well" claim: the fraction of seeds that stay stable with the post-start-up
    max |offset| within the noise threshold (C2a, C3a, C4a, C7a–e)."""
    return Row(
        rid,
        claim,
        statement,
        quote,
        runs,
        "post-start-up max |offset| (inf if unstable)",
        "stable and <=",
        "stable and <= {threshold_value:.3g}",
        NOISE_SOURCE,
        reason,
    )


def sign_row(rid: str, claim: str, label: str, runs: str, controller: str = "NLGPC") -> Row:
    """A sign-test finding: the post-start-up offset of ``controller`` has a systematic sign.

    The same test for both controllers (method §11.1): NLGPC at Table 1, GPC at the
    tuning its claim's offset row judges.
    """
    gpc = controller == "GPC"
    return Row(
        id=rid,
        claim=claim,
        kind=FINDING,
        statement=f"{label}: {controller}'s post-start-up offset has a systematic sign across "
        "seeds" + (" ({tuning})" if gpc else ""),
        quote="",
        runs=runs,
        metric="mean signed post-start-up offset w − y per stable seed",
        criterion="",
        threshold="sign test p < {threshold_value:g}",
        source=SIGN_SOURCE,
        rule=SIGN_TEST,
        counted=False,
        reason=_GPCSIGN_REASON if gpc else SIGN_REASON,
        untestable="Not testable: no stable seed whose offset has a sign ({n_unstable} of "
        "{n_runs} runs unstable).",
    )
