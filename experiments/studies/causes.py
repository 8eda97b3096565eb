"""Causes as counterfactuals: every cause the report or the discussion names, computed.

For each cause (:data:`CAUSES`) this study runs, on the claims' seeds, the configuration
with the mechanism and the same configuration with the one setting that removes it (the
counterfactual), and measures the **effect** the cause is said to explain and the
**events** of the mechanism, with and without the cause; the row's statistical test
(``p_value``), the other settings run in its place (``others``), its ``verdict`` (the
effect gone without the cause) and :func:`status` follow. ``results/causes.csv`` has one
row per cause (its columns: docs/data.md, section (r)); ``citation`` is the fragment that
REPORT.md and docs/discussion.md cite (a test checks the discussion cites this row's
numbers). A cause that no run here can show is called a conjecture where it is stated.

    python -m experiments.studies.causes          # results/causes.csv (make studies)

The study by job: this module (the table of causes, its rows and the command),
:mod:`~experiments.studies.causes_runs` (the runs and each kind of counterfactual) and
:mod:`~experiments.studies.causes_events` (the mechanisms' events in a run).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from ..app.entry import command
from ..app.io import RESULTS, write_csv
from ..app.progress import progress
from ..claims.assemble import read_claims_seeds
from ..claims.evaluate import DEFAULT_SEEDS
from .causes_events import fmt
from .causes_runs import (
    ZERO_FREE_B1,
    Outcome,
    Runner,
    b1_zero,
    cstr_bound,
    cstr_ti,
    gpc_slow,
    gpc_startup,
    load_step,
    lockups,
    vertex_clip,
    weight_bias,
)

SHOWN, NOT_SHOWN = "shown", "not shown"
SUPPORTED, PARTLY, REFUTED, OPEN = "supported", "partly", "refuted", "open"
STATUSES = (SUPPORTED, PARTLY, REFUTED, OPEN)
P_LEVEL = 0.05  # the tests' two-sided significance level
COLUMNS = ["cause", "explains", "statement", "counterfactual", "seeds", "measure"]
COLUMNS += ["with_cause", "without_cause", "effect", "threshold", "event", "events_with"]
COLUMNS += ["events_without", "test", "p_value", "others", "verdict", "status", "citation"]


def status(o: Outcome) -> str:
    """A cause's status from its outcome (docs/data.md, ``results/causes.csv``).

    - **supported**: the counterfactual removes the effect, the test rejects "no
      difference" (``p < 0.05``; a noise-free run needs no test), and no other setting run
      in its place removes it too;
    - **partly**: the counterfactual removes the effect but the test does not reject (too
      few events, or the mechanism's event at the rate chance gives), or other settings
      remove it as well (the cause makes the effect bind, it is not the whole cause), or
      the counterfactual moves the effect significantly without removing it;
    - **refuted**: it neither removes the effect nor moves it significantly (a noise-free
      run: does not remove it);
    - **open**: nothing was measured (no run gives the effect).
    """
    if math.isnan(o.with_cause) or math.isnan(o.without_cause):
        return OPEN
    significant = math.isnan(o.p_value) or o.p_value < P_LEVEL
    if o.removed:
        return SUPPORTED if significant and not any(r for _, _, r in o.others) else PARTLY
    if not math.isnan(o.p_value) and o.p_value < P_LEVEL:
        return PARTLY
    return REFUTED


@dataclass(frozen=True)
class Cause:
    """One cause: what it explains, the counterfactual, what it measures (``measure``), and
    ``compute(runner)``."""

    id: str
    explains: str
    statement: str
    counterfactual: str
    measure: str
    threshold: str  # a template over ``limit``
    event: str
    compute: Callable[[Runner], Outcome]


CAUSES: tuple[Cause, ...] = (
    Cause(
        "lockup_dead_zone",
        "model-1 NLGPC seeds with status saturated (fig1, C1a)",
        "The input reaches +100 in the start-up; while it sits on the bound Δu = 0, the dead "
        "zone skips every update and the estimator keeps the wrong model of its first few "
        "updates, which keeps asking for +100.",
        "estimator.dead_zone=0",
        "seeds locked on an input bound (status saturated)",
        "0 seeds",
        "dead-zone skips with u on a bound (median over the locked seeds)",
        lockups("estimator.dead_zone=0"),
    ),
    Cause(
        "lockup_bound",
        "model-1 NLGPC seeds with status saturated (fig1, C1a)",
        "The same lock-ups need the bound: with bounds wide enough the input does not stay "
        "on one and the estimator keeps learning.",
        "plant.u_bounds=[-1000,1000]",
        "seeds locked on an input bound (status saturated)",
        "0 seeds",
        "dead-zone skips with u on a bound (median over the locked seeds)",
        lockups("plant.u_bounds=[-1000,1000]"),
    ),
    *(
        Cause(
            f"vertex_lower_setpoint_{m}",
            f"{cid} (NLGPC's offset has a systematic sign)",
            "At the lower setpoint w = 0 the optimal x often lies below the vertex of the "
            "estimated quadratic on the gain-sign branch, so x is clipped and u sits at the "
            "vertex: y stays above w.",
            "setpoints=[1,0.5] (the lower setpoint away from the vertex)",
            "fraction of stable seeds with y above w on average",
            "not systematic (sign test p >= 0.05)",
            "samples after the start-up with u at the estimated vertex (median per seed)",
            vertex_clip(preset),
        )
        for m, preset, cid in (
            ("model2", "fig3", "C2f"),
            ("model3", "fig5", "C3f"),
            ("model4", "fig7", "C4b"),
        )
    ),
    Cause(
        "b1_zero_activity",
        "C1b, C1d (NLGPC more active everywhere, not only at the changes)",
        "u = (x − b̂₁₁ u(t−1)) / b̂₁₀ inverts B₁, whose zero at −0.928 becomes a lightly "
        "damped pole of the input: NLGPC's input rings between the changes.",
        f"{ZERO_FREE_B1} (B₁ without its zero, the same static gain)",
        "NLGPC/GPC input activity between changes (median ratio)",
        "<= {limit:g} (the 'similar' band)",
        "fraction of NLGPC's post-start-up input moves that reverse (median)",
        b1_zero("activity"),
    ),
    Cause(
        "b1_zero_iae",
        "C1a (NLGPC's IAE above GPC's on model 1)",
        "The same ringing costs NLGPC tracking error on the linear model 1.",
        f"{ZERO_FREE_B1} (B₁ without its zero, the same static gain)",
        "NLGPC/GPC post-start-up IAE (median ratio)",
        "<= {limit:g} (the 'similar' band)",
        "fraction of NLGPC's post-start-up input moves that reverse (median)",
        b1_zero("iae"),
    ),
    Cause(
        "cstr_ti_root_rule",
        "C5-Ti-cstr (NLGPC's offset after the feed-temperature step)",
        "After Ti steps to 458 K the gain-sign rule holds Fi at the vertex of the estimated "
        "quadratic in the 463 K segments (x clipped), while the feed the setpoint needs lies "
        "beyond it, on the other branch. The rule makes the offset bind; it is not the whole "
        "cause: with the rule kept, other segment lengths, incremental regressors, a larger "
        "dead zone or another start temperature leave estimates whose vertex does not bind "
        "(``others``).",
        "controller.root_rule=nearest",
        "|offset| at 463 K after the step, K",
        "<= {limit:g} K (the CSTR's τ)",
        "samples after the step with Fi at the estimated vertex",
        cstr_ti,
    ),
    *(
        Cause(
            f"load_{what}_{m}",
            f"C5-load-{m} (NLGPC's offset at w = 0 after the output step)",
            "After the +0.2 output step NLGPC's output at w = 0 stays above the floor no input "
            "can go below; a candidate cause of the excess: "
            + (
                "the gain-sign rule holding u at the estimated vertex."
                if what == "root_rule"
                else "the estimates that the unmeasured step biases."
            ),
            extra,
            "median |offset| at w = 0 after the step, beyond the floor",
            "<= {limit:.3g} (τ)",
            "samples after the step with u at the estimated vertex (median per seed)",
            load_step(preset, extra),
        )
        for m, preset in (("model2", "fig3"), ("model3", "fig5"), ("model4", "fig7"))
        for what, extra in (
            ("root_rule", "controller.root_rule=nearest"),
            ("estimates", "estimator=fixed"),
        )
    ),
    Cause(
        "gpc_sign_slow_transient",
        "C2e, C2g (GPC's offset at its best tuning)",
        "GPC's systematic offset at its best tuning (λ = 1, forgetting 0.98) is a slow "
        "transient of the 50-sample segments, not a steady-state error: with segments twice "
        "as long the sign is gone. Its signature in the noisy runs, offset windows still "
        "decaying, is only just above the rate chance gives (the sign test across seeds of "
        "`test`); the noise-free run shows the transient directly (claims row "
        "C2e-persists-nf: the segment-end error at 50 samples is gone at 400).",
        "period=100 (segments twice as long)",
        "fraction of stable seeds with y below w on average",
        "not systematic (sign test p >= 0.05)",
        "fraction of offset windows whose error still decays toward zero",
        gpc_slow(1.0, 0.98, 100, "sign"),
    ),
    Cause(
        "gpc_heavy_slow_transient",
        "C2e's larger-λ offsets (GPC at λ = 10)",
        "Penalised harder (λ = 10) GPC is too slow to reach the setpoint within a segment: "
        "the offset is a slow transient.",
        "period=800 (segments 16 times as long)",
        "median largest post-start-up |offset|",
        "<= {limit:.3g} (τ)",
        "fraction of offset windows whose error still decays toward zero",
        gpc_slow(10.0, 1.0, 800, "size"),
    ),
    Cause(
        "gpc_loose_startup",
        "C2b (loosely tuned GPC on model 2 leaves the envelope in the start-up, fig 4)",
        "The conjecture: GPC at Table 1's λ blows up because its estimator starts from b = 1 "
        "and 1e-3 (A10) with P0 = 1e4. Measured: from the identified start (A19) and with "
        "P0 = 100 every seed still leaves the envelope, only later; the start decides when "
        "the loop blows up, not whether (at λ = 1 the same start is stable in every seed, "
        "C2c).",
        "estimator.start=identified (the §8 identification's fit, A19)",
        "seeds that leave the |y| <= 100 envelope",
        "{limit:g} seeds",
        "the sample a seed leaves the envelope at (median)",
        gpc_startup,
    ),
    Cause(
        "lambda_bias",
        "C5λ (NLGPC's steady-state error with a perfect model)",
        "NLGPC weights x itself, not Δx (eq. 33): with λ > 0 a perfect model keeps the "
        "steady-state error w·κ/(1 + κ).",
        "controller.lam=0 (model 1, true parameters, noise-free; with the cause λ = 1)",
        "post-start-up |offset|",
        "<= {limit:g} (1 % of the setpoint span: no offset, method §13)",
        "predicted w·κ/(1 + κ) (closed form, nlgpc.noise.lambda_bias)",
        weight_bias,
    ),
    Cause(
        "cstr_fi_bound",
        "C6a, C6e (the dead zone's skips on the CSTR)",
        "At 473 K Fi rests on its lower bound (1e4 kg/h) for part of the segment; while it "
        "does Δu = 0 and the dead zone skips the estimator's updates.",
        "plant.u_bounds=[5000,50000] (a lower Fi bound)",
        "dead-zone skips with Fi on a bound",
        "{limit:g}",
        "samples with Fi on a bound",
        cstr_bound,
    ),
)


def cause_row(c: Cause, run: Runner) -> dict[str, Any]:
    """One row of ``causes.csv``."""
    o = c.compute(run)
    w, wo, ew, ewo = o.with_cause, o.without_cause, o.events_with, o.events_without
    verdict = SHOWN if o.removed else NOT_SHOWN
    st = status(o)
    others = "; ".join(f"{k}: {fmt(v)} ({SHOWN if r else NOT_SHOWN})" for k, v, r in o.others)
    p = "" if math.isnan(o.p_value) else f", p = {o.p_value:.2g}"
    citation = (
        f"{c.measure}: {fmt(w)} with the cause, {fmt(wo)} with {c.counterfactual.split(' (')[0]} "
        f"({verdict}{p}; {st}); {c.event}: {fmt(ew)} → {fmt(ewo)}"
        + (f"; in place of it {others}" if others else "")
    )
    return {
        "cause": c.id,
        "explains": c.explains,
        "statement": c.statement,
        "counterfactual": c.counterfactual,
        "seeds": o.seeds,
        "measure": c.measure,
        "with_cause": w,
        "without_cause": wo,
        "effect": wo - w,
        "threshold": c.threshold.format(limit=o.limit),
        "event": c.event,
        "events_with": ew,
        "events_without": ewo,
        "test": f"{c.counterfactual.split(' (')[0]} against the default; {o.test}",
        "p_value": o.p_value,
        "others": others,
        "verdict": verdict,
        "status": st,
        "citation": citation,
    }


def causes(seeds: Sequence[int], which: Sequence[Cause] = CAUSES) -> pd.DataFrame:
    """Every cause of ``which`` over ``seeds`` (the claims'), one row each."""
    run = Runner(seeds)
    rows = [cause_row(c, run) for c in progress(which, desc="causes")]
    return pd.DataFrame(rows, columns=COLUMNS)


def main(results: Path = RESULTS, seeds: Sequence[int] | None = None) -> pd.DataFrame:
    """Write ``results/causes.csv`` over the claims' seeds; return it."""
    t0 = time.perf_counter()
    if seeds is None:
        seeds = read_claims_seeds(results) or range(DEFAULT_SEEDS)
    df = causes(seeds)
    write_csv(df, Path(results) / "causes.csv")
    with pd.option_context("display.width", 200, "display.max_colwidth", 80):
        print(df[["cause", "with_cause", "without_cause", "events_with", "events_without",
                  "p_value", "verdict", "status"]].to_string(index=False))  # fmt: skip
    print(f"causes: {len(df)} rows in {time.perf_counter() - t0:.1f} s wall")
    return df


if __name__ == "__main__":
    command(main)
