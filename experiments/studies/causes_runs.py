"""The causes' runs and counterfactuals (:mod:`experiments.studies.causes`): each
configuration run once over the seeds (:class:`Runner`), and per kind of cause the
computation that runs it with and without the cause and measures the effect and the
events (:class:`Outcome`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from nlgpc.loop import Result
from nlgpc.metrics import at_bound, window_metrics
from nlgpc.noise import OFFSET_FLOOR, lambda_bias

from ..app.batch import member_row, run_experiment_batch
from ..app.build import build, run_offset_threshold
from ..app.compose import compose_config
from ..app.settings import settings
from ..app.steady import reachable
from ..claims.disturbance import floor_of
from ..claims.thresholds import SIMILAR_FACTOR
from ..claims.verdict import SIGN_TEST_P, sign_test_p
from .causes_events import at_vertex, decaying_windows, med, offsets_after, reversals


@dataclass
class Members:
    """One configuration's batch: the built experiment and every member's Result."""

    exp: Any
    results: list[Result]
    rows: list[dict[str, Any]]


class Runner:
    """Runs configurations over the seeds once each (a cause's runs may be another's)."""

    def __init__(self, seeds: Sequence[int]) -> None:
        self.seeds = [int(s) for s in seeds]
        self._cache: dict[tuple[str, ...], Members] = {}

    def __call__(self, *overrides: str) -> Members:
        key = tuple(overrides)
        if key not in self._cache:
            cfg = compose_config(list(key))
            exp = build(cfg)
            deterministic = settings(cfg).deterministic
            seeds = self.seeds[:1] if deterministic else self.seeds  # deterministic: once
            res = run_experiment_batch(exp, seeds)
            results = [res.member(i) for i in range(res.size)]
            self._cache[key] = Members(exp, results, [member_row(exp, r) for r in results])
        return self._cache[key]


@dataclass(frozen=True)
class Outcome:
    """What a cause's runs give: the effect and the events with and without the cause, the
    limit that says the effect is gone, whether the counterfactual got there, the p-value of
    the cause's test (:data:`test`: which test), and other counterfactuals' measured effects.

    Attributes
    ----------
    others
        ``(override, value, removed)`` of every further setting run in place of the
        counterfactual (e.g. the settings under which the effect is gone too).
    """

    seeds: int
    with_cause: float
    without_cause: float
    events_with: float
    events_without: float
    limit: float
    removed: bool
    p_value: float = math.nan
    test: str = ""
    others: tuple[tuple[str, float, bool], ...] = ()


# --- The tests: each p-value against the rate without the cause, a paired test or chance --
FISHER = "Fisher's exact test (two-sided) of the effect's count with the cause against without"
WILCOXON = "Wilcoxon signed-rank test (two-sided) of the effect per seed, paired by seed"
DETERMINISTIC = "none: noise-free, one run each (the difference is exact)"


def fisher_p(k_with: int, n_with: int, k_without: int, n_without: int) -> float:
    """Fisher's exact test of ``k_with / n_with`` against ``k_without / n_without``."""
    if min(n_with, n_without) == 0:
        return math.nan
    table = [[k_with, n_with - k_with], [k_without, n_without - k_without]]
    return float(stats.fisher_exact(table).pvalue)


def wilcoxon_p(with_cause: Sequence[float], without_cause: Sequence[float]) -> float:
    """The Wilcoxon signed-rank test of the paired differences (pairs with a non-finite value
    left out; 1 when every difference is 0, NaN with no pair)."""
    a, b = np.asarray(with_cause, dtype=float), np.asarray(without_cause, dtype=float)
    keep = np.isfinite(a) & np.isfinite(b)
    d = a[keep] - b[keep]
    if d.size == 0:
        return math.nan
    if not np.any(d != 0):
        return 1.0
    return float(stats.wilcoxon(a[keep], b[keep]).pvalue)


def chance_p(k: int, n: int, p: float = 0.5) -> float:
    """The exact binomial test of ``k`` events in ``n`` against the rate chance gives ``p``."""
    return float(stats.binomtest(k, n, p).pvalue) if n else math.nan


def _tau(*overrides: str) -> float:
    return run_offset_threshold(compose_config(list(overrides)))


def lockups(extra: str) -> Callable[[Runner], Outcome]:
    """Model-1 NLGPC's lock-ups on an input bound (fig1), and with ``extra``."""

    def compute(run: Runner) -> Outcome:
        base, cf = run("experiment=fig1"), run("experiment=fig1", extra)
        locked = [i for i, row in enumerate(base.rows) if row["status"] == "saturated"]
        n_cf = sum(row["status"] == "saturated" for row in cf.rows)

        def skips(runs: Members) -> float:
            return med([window_metrics(runs.results[i])["skips_at_bound"] for i in locked])

        w, wo = float(len(locked)), float(n_cf)
        n = len(base.rows)
        return Outcome(n, w, wo, skips(base), skips(cf), 0.0, wo == 0 < w,
                       fisher_p(len(locked), n, n_cf, len(cf.rows)), FISHER)  # fmt: skip

    return compute


def _sign_counts(means: Sequence[float], positive: bool) -> tuple[int, int]:
    v = np.asarray([m for m in means if not math.isnan(m)])
    return int(np.sum(v > 0 if positive else v < 0)), int(v.size)


def _not_systematic(k: int, n: int) -> bool:
    return n > 0 and sign_test_p(k, n) >= SIGN_TEST_P


def vertex_clip(preset: str) -> Callable[[Runner], Outcome]:
    """The sign of ``preset``'s offset and u at the estimated vertex, and with the lower
    setpoint moved away from the vertex."""

    def compute(run: Runner) -> Outcome:
        out = []
        for runs in (run(f"experiment={preset}"), run(f"experiment={preset}", "setpoints=[1,0.5]")):
            stable = [r for r in runs.results if not r.unstable]
            k, n = _sign_counts([window_metrics(r)["mean_offset_post"] for r in stable], False)
            out.append(
                (k / n if n else math.nan, k, n, med([at_vertex(r, runs.exp, 50) for r in stable]))
            )
        (w, kw, nw, ew), (wo, k, n, ewo) = out
        return Outcome(len(run(f"experiment={preset}").results), w, wo, ew, ewo,
                       math.nan, _not_systematic(k, n), fisher_p(kw, nw, k, n),
                       FISHER)  # fmt: skip

    return compute


ZERO_FREE_B1 = "plant.B=[[0.0559]]"  # B₁(1) = 0.0290 + 0.0269: model 1's static gain, no zero


def b1_zero(metric: str) -> Callable[[Runner], Outcome]:
    """NLGPC/GPC on model 1 (``metric``: input activity or IAE), and with B₁ without its
    zero (:data:`ZERO_FREE_B1`)."""

    def compute(run: Runner) -> Outcome:
        vals, evs, per_seed = [], [], []
        for extra in ((), (ZERO_FREE_B1,)):
            nl, gp = run("experiment=fig1", *extra), run("experiment=fig2", *extra)
            ratios = []
            for a, b in zip(nl.results, gp.results, strict=True):
                ma, mb = window_metrics(a), window_metrics(b)
                key = "act_between" if metric == "activity" else "iae_post"
                ratios.append(ma[key] / mb[key])
            vals.append(med(ratios))
            per_seed.append(ratios)
            evs.append(med([reversals(r, 50) for r in nl.results]))
        removed = vals[1] <= SIMILAR_FACTOR < vals[0]
        n = len(run("experiment=fig1").results)
        return Outcome(n, vals[0], vals[1], evs[0], evs[1], SIMILAR_FACTOR, removed,
                       wilcoxon_p(*per_seed), WILCOXON)  # fmt: skip

    return compute


# Settings other than the root rule under which C5-Ti-cstr passes too (each alone, with the
# default gain-sign rule): the rule makes the offset bind only together with these defaults.
# (period=100 runs 450 samples, so that a whole 463 K segment starts after sample 150.)
CSTR_TI_OTHERS: tuple[tuple[str, ...], ...] = (
    ("period=25",),
    ("period=100", "samples=450"),
    ("estimator.regressors=incremental",),
    ("estimator.dead_zone=0.01",),
    ("plant.To0=483",),
)


def cstr_ti(run: Runner) -> Outcome:
    """The CSTR's offset after the feed-temperature step, with the nearest root rule, and
    with each of :data:`CSTR_TI_OTHERS` in place of the rule."""
    base = ("experiment=fig8", "samples=250", "plant.Ti_step=[125,458.0]")
    tau = _tau(*base)

    def measure(*extra: str) -> tuple[float, float]:
        runs = run(*base, *extra)
        r = runs.results[0]
        return offsets_after(r, 150, float(min(runs.exp.w))), float(at_vertex(r, runs.exp, 150))

    (w, ew), (wo, ewo) = measure(), measure("controller.root_rule=nearest")
    others = tuple(
        (" ".join(o), v, bool(v <= tau)) for o in CSTR_TI_OTHERS for v in (measure(*o)[0],)
    )
    return Outcome(len(run(*base).results), w, wo, ew, ewo, tau, wo <= tau < w,
                   math.nan, DETERMINISTIC, others)  # fmt: skip


def load_step(preset: str, extra: str) -> Callable[[Runner], Outcome]:
    """``preset``'s offset beyond the floor after the output step, and with ``extra``."""

    def compute(run: Runner) -> Outcome:
        base = (f"experiment={preset}", "samples=250", "plant.load_step=[125,0.2]")
        out, per_seed = [], []
        for runs in (run(*base), run(*base, extra)):
            stable = [r for r in runs.results if not r.unstable]
            floor = floor_of(reachable(runs.exp, runs.exp.w.size - 1))(0.0)
            excess = [offsets_after(r, 150, 0.0) - floor for r in stable]
            out.append((med(excess), med([at_vertex(r, runs.exp, 150) for r in stable])))
            per_seed.append([offsets_after(r, 150, 0.0) - floor if not r.unstable else math.nan
                             for r in runs.results])  # fmt: skip
        tau = _tau(*base)
        (w, ew), (wo, ewo) = out
        return Outcome(len(run(*base).results), w, wo, ew, ewo, tau, wo <= tau < w,
                       wilcoxon_p(*per_seed), WILCOXON)  # fmt: skip

    return compute


CHANCE = (
    "sign test (exact binomial, two-sided) across seeds of the mechanism's event with the "
    "cause against chance: seeds with more than half of their offset windows still decaying "
    "against seeds with fewer, against 1/2 (noise alone tilts a window's trend either way; "
    "the seed is the unit, its windows share one loop)"
)


def gpc_slow(
    lam: float, forgetting: float, period: int, metric: str
) -> Callable[[Runner], Outcome]:
    """GPC's offset on model 2 (``metric``: its sign or its size) at ``lam`` and
    ``forgetting``, and with setpoint segments ``period`` samples long.

    ``sign``: the p-value tests the mechanism's event, the decaying windows with the cause,
    against chance; ``size``: the per-seed largest offset with and without, paired by seed.
    """

    def compute(run: Runner) -> Outcome:
        base = ("experiment=fig4", f"controller.lam={lam}", f"estimator.forgetting={forgetting}")
        longer = (*base, f"period={period}", f"samples={4 * period}")
        out, per_seed = [], []
        for runs in (run(*base), run(*longer)):
            stable = [r for r in runs.results if not r.unstable]
            m = [window_metrics(r) for r in stable]
            k, n = _sign_counts([x["mean_offset_post"] for x in m], True)
            v = k / n if metric == "sign" else med([x["offset_post"] for x in m])
            dec = [decaying_windows(r, int(x["t_post"])) for r, x in zip(stable, m, strict=True)]
            n_win = sum(b for _, b in dec)
            more, fewer = sum(2 * a > b for a, b in dec), sum(2 * a < b for a, b in dec)
            out.append((v, sum(a for a, _ in dec) / max(1, n_win), k, n, more, more + fewer))
            per_seed.append([window_metrics(r)["offset_post"] for r in runs.results])
        (w, ew, _, _, more_w, decided_w), (wo, ewo, k, n, _, _) = out
        if metric == "sign":
            limit, removed = math.nan, _not_systematic(k, n)
            p, test = chance_p(more_w, decided_w), CHANCE
        else:
            limit = _tau(*base)
            removed = wo <= limit < w
            p, test = wilcoxon_p(*per_seed), WILCOXON
        return Outcome(len(run(*base).results), w, wo, ew, ewo, limit, removed, p, test)

    return compute


# GPC at Table 1's λ on model 2 (fig 4) leaves the envelope in the start-up: the start from
# b = 1 and 1e-3 (A10) with P0 = 1e4 is the conjectured cause. Counterfactual: the identified
# start (A19); other: a smaller initial covariance.
STARTUP_OTHERS = ("estimator.P0=100",)


def gpc_startup(run: Runner) -> Outcome:
    """Fig 4's GPC: the seeds that leave the envelope and the median sample they leave it at,
    from the paper's start, from the identified start, and with :data:`STARTUP_OTHERS`."""

    def measure(*extra: str) -> tuple[float, float, list[float]]:
        runs = run("experiment=fig4", *extra)
        at = [float(r.unstable_at) if r.unstable else math.nan for r in runs.results]
        n_out = float(sum(r.unstable for r in runs.results))
        return n_out, med(at), at

    (w, ew, at_w), (wo, ewo, at_wo) = measure(), measure("estimator.start=identified")
    others = tuple((o, v[1], bool(v[0] == 0)) for o in STARTUP_OTHERS for v in (measure(o),))
    n = len(run("experiment=fig4").results)
    return Outcome(n, w, wo, ew, ewo, 0.0, wo == 0 < w,
                   wilcoxon_p(at_w, at_wo), WILCOXON + " (the sample each seed leaves the "
                   "envelope at)", others)  # fmt: skip


def weight_bias(run: Runner) -> Outcome:
    """NLGPC's steady-state error with a perfect model at λ = 1, and at λ = 0 (eq. 33)."""
    base = ("experiment=fig1", "estimator=fixed", "plant.noise_var=0")
    with_, without = run(*base, "controller.lam=1.0"), run(*base, "controller.lam=0.0")
    s = settings(compose_config(list(base)))
    assert s.A is not None
    pred = lambda_bias(list(s.A), 1.0, s.N1, s.N2, 0, 1.0)
    w, wo = (window_metrics(r.results[0])["offset_post"] for r in (with_, without))
    limit = OFFSET_FLOOR  # offsets below 1 % of the setpoint span are "no offset" (method §13)
    return Outcome(1, w, wo, pred, lambda_bias(list(s.A), 0.0, 2, 3, 0, 1.0), limit,
                   wo <= limit < w, math.nan, DETERMINISTIC)  # fmt: skip


def cstr_bound(run: Runner) -> Outcome:
    """The CSTR's dead-zone skips with Fi on its bound, and with a lower bound."""
    out = []
    for runs in (run("experiment=fig8"), run("experiment=fig8", "plant.u_bounds=[5000,50000]")):
        r = runs.results[0]
        out.append(
            (window_metrics(r)["skips_at_bound"], float(at_bound(r.u, runs.exp.bounds).sum()))
        )
    (w, ew), (wo, ewo) = out
    return Outcome(1, w, wo, ew, ewo, 0.0, wo == 0 < w, math.nan, DETERMINISTIC)
