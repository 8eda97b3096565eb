"""Causes as counterfactuals: every cause the report or the discussion names, computed.

A sentence that says *why* a result looks the way it does names a mechanism. For
each (:data:`CAUSES`) this study runs, on the claims' seeds, the configuration with
the mechanism and the same configuration with the one setting that removes it
(the counterfactual), and measures

- the **effect** (the result the cause is said to explain) with and without the
  cause, and whether the counterfactual removes it (``verdict``: ``shown`` when the
  effect is gone without the cause, i.e. on the far side of the row's ``threshold``,
  ``not shown`` otherwise, whatever the direction it moved);
- the **events** of the mechanism in the window where it is said to act (u at the
  vertex of the estimated polynomial, input moves that reverse, dead-zone skips with
  the input on a bound …), with and without the cause.

``results/causes.csv`` has one row per cause; ``citation`` is the sentence fragment
that REPORT.md and docs/discussion.md cite (a test checks that each cause the
discussion names is cited with this row's numbers). A cause that no run here can
show is called a conjecture where it is stated.

    python -m experiments.studies.causes          # results/causes.csv (make studies)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from nlgpc.loop import Result
from nlgpc.metrics import OffsetWindow, at_bound, segment_offsets, window_metrics
from nlgpc.noise import OFFSET_FLOOR

from ..app.batch import member_row, run_experiment_batch
from ..app.build import build
from ..app.compose import compose_config
from ..app.io import RESULTS, write_csv

SHOWN, NOT_SHOWN = "shown", "not shown"
COLUMNS = [
    "cause",
    "explains",
    "statement",
    "counterfactual",
    "seeds",
    "effect",
    "with_cause",
    "without_cause",
    "threshold",
    "event",
    "events_with",
    "events_without",
    "verdict",
    "citation",
]


@dataclass
class Runs:
    """One configuration's batch: the built experiment and every member's Result."""

    exp: Any
    results: list[Result]
    rows: list[dict[str, Any]]


class Runner:
    """Runs configurations over the seeds once each (a cause's runs may be another's)."""

    def __init__(self, seeds: Sequence[int]) -> None:
        self.seeds = [int(s) for s in seeds]
        self._cache: dict[tuple[str, ...], Runs] = {}

    def __call__(self, *overrides: str) -> Runs:
        key = tuple(overrides)
        if key not in self._cache:
            cfg = compose_config(list(key))
            exp = build(cfg)
            noisy = float(cfg.plant.get("noise_var", 0.0) or 0.0) or float(
                cfg.plant.get("noise_std", 0.0) or 0.0
            )
            seeds = self.seeds if noisy else self.seeds[:1]  # deterministic: once
            res = run_experiment_batch(exp, seeds)
            results = [res.member(i) for i in range(res.size)]
            self._cache[key] = Runs(exp, results, [member_row(exp, r) for r in results])
        return self._cache[key]


# --- Mechanism events --------------------------------------------------------------------------


def at_vertex(r: Result, exp: Any, first: int) -> int:
    """Samples from ``first`` on with u at the vertex of the estimated quadratic x(u)
    (c1 + 2 c2 u = 0, c1 = b̂1_0 + b̂l_0 y(t − ℓ), c2 = b̂2_0): the gain-sign rule's x clip
    at the bottom of the admissible branch (method §7)."""
    names = r.param_names
    if "b2_0" not in names:
        return 0
    th = r.theta
    c1 = th[:, names.index("b1_0")].copy()
    if "bl_0" in names:
        lag = exp.controller.structure.lag
        yc = exp.scaling.y_to(r.y)
        past = np.concatenate([np.full(lag, yc[0]), yc])[: yc.size] if lag else yc
        c1 = c1 + th[:, names.index("bl_0")] * past
    c2 = th[:, names.index("b2_0")]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = -c1 / (2.0 * c2)
    uc = exp.scaling.u_to(r.u)
    hit = np.abs(uc - uv) <= 1e-7 * (1.0 + np.abs(uv))
    return int(np.sum(hit[first:]))


def reversals(r: Result, first: int) -> float:
    """Fraction of the input's moves from ``first`` on that reverse the previous one."""
    du = np.diff(r.u[first:])
    du = du[du != 0]
    if du.size < 2:
        return math.nan
    return float(np.mean(np.sign(du[1:]) != np.sign(du[:-1])))


def decaying_windows(r: Result, first: int) -> tuple[int, int]:
    """``(decaying, measured)``: offset windows from ``first`` on in which the error's
    least-squares trend points toward zero (a transient still decaying; noise alone: half)."""
    win = OffsetWindow.of(r)
    e = r.w - r.y
    n_dec = n = 0
    from nlgpc.metrics import segments

    for start, end in segments(r.w):
        if start < first:
            continue
        span = win.span(start, end, r.samples)
        if span is None:
            continue
        seg = e[span[0] : span[1]]
        slope = np.polyfit(np.arange(seg.size), seg, 1)[0]
        n += 1
        n_dec += bool(slope * seg.mean() < 0)
    return n_dec, n


def offsets_after(r: Result, first: int, level: float | None = None) -> float:
    """Largest |offset| of the segments from ``first`` on (only those at ``level`` if
    given); inf if unstable, NaN if none is measured."""
    if r.unstable:
        return math.inf
    so = segment_offsets(r.w - r.y, r.w, r.samples, OffsetWindow.of(r), first=first)
    offs = [abs(o) for s, o in so if level is None or r.w[s] == level]
    return max(offs) if offs else math.nan


def _med(x: Sequence[float]) -> float:
    v = np.asarray([a for a in x if not math.isnan(a)], dtype=float)
    return float(np.median(v)) if v.size else math.nan


def _g(v: float) -> str:
    if isinstance(v, int | np.integer):
        return str(int(v))
    if math.isnan(v):
        return "n/a"
    if float(v).is_integer() and abs(v) < 1e6:
        return str(int(v))
    return f"{v:.3g}"


# --- The causes --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Outcome:
    """What a cause's runs give: the effect and the events with and without the cause, the
    limit that says the effect is gone, and whether the counterfactual got there."""

    seeds: int
    with_cause: float
    without_cause: float
    events_with: float
    events_without: float
    limit: float
    removed: bool


@dataclass(frozen=True)
class Cause:
    """One cause: what it explains, the counterfactual, and ``compute(runner)``."""

    id: str
    explains: str
    statement: str
    counterfactual: str
    effect: str
    threshold: str  # a template over ``limit``
    event: str
    compute: Callable[[Runner], Outcome]


def _tau(*overrides: str) -> float:
    from ..app.build import run_offset_threshold

    return run_offset_threshold(compose_config(list(overrides)))


def _lockups(extra: str) -> Callable[[Runner], Outcome]:
    def compute(run: Runner) -> Outcome:
        base, cf = run("experiment=fig1"), run("experiment=fig1", extra)
        locked = [i for i, row in enumerate(base.rows) if row["status"] == "saturated"]
        n_cf = sum(row["status"] == "saturated" for row in cf.rows)

        def skips(runs: Runs) -> float:
            return _med([window_metrics(runs.results[i])["skips_at_bound"] for i in locked])

        w, wo = float(len(locked)), float(n_cf)
        return Outcome(len(base.rows), w, wo, skips(base), skips(cf), 0.0, wo == 0 < w)

    return compute


def _sign_counts(means: Sequence[float], positive: bool) -> tuple[int, int]:
    v = np.asarray([m for m in means if not math.isnan(m)])
    return int(np.sum(v > 0 if positive else v < 0)), int(v.size)


def _not_systematic(k: int, n: int) -> bool:
    from ..claims.verdict import SIGN_TEST_P, sign_test_p

    return n > 0 and sign_test_p(k, n) >= SIGN_TEST_P


def _vertex(preset: str) -> Callable[[Runner], Outcome]:
    def compute(run: Runner) -> Outcome:
        out = []
        for runs in (run(f"experiment={preset}"), run(f"experiment={preset}", "setpoints=[1,0.5]")):
            stable = [r for r in runs.results if not r.unstable]
            k, n = _sign_counts([window_metrics(r)["mean_offset_post"] for r in stable], False)
            out.append(
                (k / n if n else math.nan, k, n, _med([at_vertex(r, runs.exp, 50) for r in stable]))
            )
        (w, _, _, ew), (wo, k, n, ewo) = out
        return Outcome(len(run(f"experiment={preset}").results), w, wo, ew, ewo,
                       math.nan, _not_systematic(k, n))  # fmt: skip

    return compute


ZERO_FREE_B1 = "plant.B=[[0.0559]]"  # B₁(1) = 0.0290 + 0.0269: model 1's static gain, no zero


def _b1_zero(metric: str) -> Callable[[Runner], Outcome]:
    from ..claims.thresholds import SIMILAR_FACTOR

    def compute(run: Runner) -> Outcome:
        vals, evs = [], []
        for extra in ((), (ZERO_FREE_B1,)):
            nl, gp = run("experiment=fig1", *extra), run("experiment=fig2", *extra)
            ratios = []
            for a, b in zip(nl.results, gp.results, strict=True):
                ma, mb = window_metrics(a), window_metrics(b)
                key = "act_between" if metric == "activity" else "iae_post"
                ratios.append(ma[key] / mb[key])
            vals.append(_med(ratios))
            evs.append(_med([reversals(r, 50) for r in nl.results]))
        removed = vals[1] <= SIMILAR_FACTOR < vals[0]
        n = len(run("experiment=fig1").results)
        return Outcome(n, vals[0], vals[1], evs[0], evs[1], SIMILAR_FACTOR, removed)

    return compute


def _cstr_ti(run: Runner) -> Outcome:
    base = ("experiment=fig8", "samples=250", "plant.Ti_step=[125,458.0]")
    out = []
    for runs in (run(*base), run(*base, "controller.root_rule=nearest")):
        r = runs.results[0]
        low = float(min(runs.exp.w))
        out.append((offsets_after(r, 150, low), at_vertex(r, runs.exp, 150)))
    tau = _tau(*base)
    (w, ew), (wo, ewo) = out
    return Outcome(len(run(*base).results), w, wo, ew, ewo, tau, wo <= tau < w)


def _load(preset: str, extra: str) -> Callable[[Runner], Outcome]:
    def compute(run: Runner) -> Outcome:
        from ..claims.disturbance import floor_of, reachable

        base = (f"experiment={preset}", "samples=250", "plant.load_step=[125,0.2]")
        out = []
        for runs in (run(*base), run(*base, extra)):
            stable = [r for r in runs.results if not r.unstable]
            floor = floor_of(reachable(runs.exp, runs.exp.w.size - 1))(0.0)
            excess = [offsets_after(r, 150, 0.0) - floor for r in stable]
            out.append((_med(excess), _med([at_vertex(r, runs.exp, 150) for r in stable])))
        tau = _tau(*base)
        (w, ew), (wo, ewo) = out
        return Outcome(len(run(*base).results), w, wo, ew, ewo, tau, wo <= tau < w)

    return compute


def _gpc_slow(
    lam: float, forgetting: float, period: int, metric: str
) -> Callable[[Runner], Outcome]:
    def compute(run: Runner) -> Outcome:
        base = ("experiment=fig4", f"controller.lam={lam}", f"estimator.forgetting={forgetting}")
        longer = (*base, f"period={period}", f"samples={4 * period}")
        out = []
        for runs in (run(*base), run(*longer)):
            stable = [r for r in runs.results if not r.unstable]
            m = [window_metrics(r) for r in stable]
            k, n = _sign_counts([x["mean_offset_post"] for x in m], True)
            v = k / n if metric == "sign" else _med([x["offset_post"] for x in m])
            dec = [decaying_windows(r, int(x["t_post"])) for r, x in zip(stable, m, strict=True)]
            frac = sum(a for a, _ in dec) / max(1, sum(b for _, b in dec))
            out.append((v, frac, k, n))
        (w, ew, _, _), (wo, ewo, k, n) = out
        if metric == "sign":
            limit, removed = math.nan, _not_systematic(k, n)
        else:
            limit = _tau(*base)
            removed = wo <= limit < w
        return Outcome(len(run(*base).results), w, wo, ew, ewo, limit, removed)

    return compute


def _lambda_bias(run: Runner) -> Outcome:
    from nlgpc.noise import lambda_bias

    base = ("experiment=fig1", "estimator=fixed", "plant.noise_var=0")
    with_, without = run(*base, "controller.lam=1.0"), run(*base, "controller.lam=0.0")
    cfg = compose_config(list(base))
    pred = lambda_bias(list(cfg.plant.A), 1.0, cfg.controller.N1, cfg.controller.N2, 0, 1.0)
    w, wo = (window_metrics(r.results[0])["offset_post"] for r in (with_, without))
    limit = OFFSET_FLOOR  # offsets below 1 % of the setpoint span are "no offset" (method §13)
    return Outcome(1, w, wo, pred, lambda_bias(list(cfg.plant.A), 0.0, 2, 3, 0, 1.0), limit,
                   wo <= limit < w)  # fmt: skip


def _cstr_bound(run: Runner) -> Outcome:
    out = []
    for runs in (run("experiment=fig8"), run("experiment=fig8", "plant.u_bounds=[5000,50000]")):
        r = runs.results[0]
        out.append(
            (window_metrics(r)["skips_at_bound"], float(at_bound(r.u, runs.exp.bounds).sum()))
        )
    (w, ew), (wo, ewo) = out
    return Outcome(1, w, wo, ew, ewo, 0.0, wo == 0 < w)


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
        _lockups("estimator.dead_zone=0"),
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
        _lockups("plant.u_bounds=[-1000,1000]"),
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
            _vertex(preset),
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
        _b1_zero("activity"),
    ),
    Cause(
        "b1_zero_iae",
        "C1a (NLGPC's IAE above GPC's on model 1)",
        "The same ringing costs NLGPC tracking error on the linear model 1.",
        f"{ZERO_FREE_B1} (B₁ without its zero, the same static gain)",
        "NLGPC/GPC post-start-up IAE (median ratio)",
        "<= {limit:g} (the 'similar' band)",
        "fraction of NLGPC's post-start-up input moves that reverse (median)",
        _b1_zero("iae"),
    ),
    Cause(
        "cstr_ti_root_rule",
        "C5-Ti-cstr (NLGPC's offset after the feed-temperature step)",
        "After Ti steps to 458 K the gain-sign rule holds Fi at the vertex of the estimated "
        "quadratic in the 463 K segments (x clipped), while the feed the setpoint needs lies "
        "beyond it, on the other branch.",
        "controller.root_rule=nearest",
        "|offset| at 463 K after the step, K",
        "<= {limit:g} K (the CSTR's τ)",
        "samples after the step with Fi at the estimated vertex",
        _cstr_ti,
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
            _load(preset, extra),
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
        "transient of the 50-sample segments, not a steady-state error: its integral action "
        "removes it given time.",
        "period=100 (segments twice as long)",
        "fraction of stable seeds with y below w on average",
        "not systematic (sign test p >= 0.05)",
        "fraction of offset windows whose error still decays toward zero",
        _gpc_slow(1.0, 0.98, 100, "sign"),
    ),
    Cause(
        "gpc_heavy_slow_transient",
        "C2e's larger-λ offsets (GPC at λ = 10)",
        "Penalised harder (λ = 10) GPC is too slow to reach the setpoint within a segment: "
        "the offset is a slow transient.",
        "period=200 (segments four times as long)",
        "median largest post-start-up |offset|",
        "<= {limit:.3g} (τ)",
        "fraction of offset windows whose error still decays toward zero",
        _gpc_slow(10.0, 1.0, 200, "size"),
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
        _lambda_bias,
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
        _cstr_bound,
    ),
)


def cause_row(c: Cause, run: Runner) -> dict[str, Any]:
    """One row of ``causes.csv``."""
    o = c.compute(run)
    w, wo, ew, ewo = o.with_cause, o.without_cause, o.events_with, o.events_without
    verdict = SHOWN if o.removed else NOT_SHOWN
    citation = (
        f"{c.effect}: {_g(w)} with the cause, {_g(wo)} with {c.counterfactual.split(' (')[0]} "
        f"({verdict}); {c.event}: {_g(ew)} → {_g(ewo)}"
    )
    return {
        "cause": c.id,
        "explains": c.explains,
        "statement": c.statement,
        "counterfactual": c.counterfactual,
        "seeds": o.seeds,
        "effect": c.effect,
        "with_cause": w,
        "without_cause": wo,
        "threshold": c.threshold.format(limit=o.limit),
        "event": c.event,
        "events_with": ew,
        "events_without": ewo,
        "verdict": verdict,
        "citation": citation,
    }


def causes(seeds: Sequence[int], which: Sequence[Cause] = CAUSES) -> pd.DataFrame:
    """Every cause of ``which`` over ``seeds`` (the claims'), one row each."""
    run = Runner(seeds)
    return pd.DataFrame([cause_row(c, run) for c in which], columns=COLUMNS)


def main(results: Path = RESULTS, seeds: Sequence[int] | None = None) -> pd.DataFrame:
    """Write ``results/causes.csv`` over the claims' seeds; return it."""
    from ..paper.reproduce import DEFAULT_SEEDS, read_claims_seeds

    t0 = time.perf_counter()
    if seeds is None:
        seeds = read_claims_seeds(results) or range(DEFAULT_SEEDS)
    df = causes(seeds)
    write_csv(df, Path(results) / "causes.csv")
    with pd.option_context("display.width", 200, "display.max_colwidth", 80):
        print(df[["cause", "with_cause", "without_cause", "events_with", "events_without",
                  "verdict"]].to_string(index=False))  # fmt: skip
    print(f"causes: {len(df)} rows in {time.perf_counter() - t0:.1f} s wall")
    return df


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
