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

from nlgpc.loop import Result
from nlgpc.metrics import at_bound, window_metrics
from nlgpc.noise import OFFSET_FLOOR

from ..app.batch import member_row, run_experiment_batch
from ..app.build import build
from ..app.compose import compose_config
from ..app.settings import settings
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
    limit that says the effect is gone, and whether the counterfactual got there."""

    seeds: int
    with_cause: float
    without_cause: float
    events_with: float
    events_without: float
    limit: float
    removed: bool


def _tau(*overrides: str) -> float:
    from ..app.build import run_offset_threshold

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
        return Outcome(len(base.rows), w, wo, skips(base), skips(cf), 0.0, wo == 0 < w)

    return compute


def _sign_counts(means: Sequence[float], positive: bool) -> tuple[int, int]:
    v = np.asarray([m for m in means if not math.isnan(m)])
    return int(np.sum(v > 0 if positive else v < 0)), int(v.size)


def _not_systematic(k: int, n: int) -> bool:
    from ..claims.verdict import SIGN_TEST_P, sign_test_p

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
        (w, _, _, ew), (wo, k, n, ewo) = out
        return Outcome(len(run(f"experiment={preset}").results), w, wo, ew, ewo,
                       math.nan, _not_systematic(k, n))  # fmt: skip

    return compute


ZERO_FREE_B1 = "plant.B=[[0.0559]]"  # B₁(1) = 0.0290 + 0.0269: model 1's static gain, no zero


def b1_zero(metric: str) -> Callable[[Runner], Outcome]:
    """NLGPC/GPC on model 1 (``metric``: input activity or IAE), and with B₁ without its
    zero (:data:`ZERO_FREE_B1`)."""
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
            vals.append(med(ratios))
            evs.append(med([reversals(r, 50) for r in nl.results]))
        removed = vals[1] <= SIMILAR_FACTOR < vals[0]
        n = len(run("experiment=fig1").results)
        return Outcome(n, vals[0], vals[1], evs[0], evs[1], SIMILAR_FACTOR, removed)

    return compute


def cstr_ti(run: Runner) -> Outcome:
    """The CSTR's offset after the feed-temperature step, and with the nearest root rule."""
    base = ("experiment=fig8", "samples=250", "plant.Ti_step=[125,458.0]")
    out = []
    for runs in (run(*base), run(*base, "controller.root_rule=nearest")):
        r = runs.results[0]
        low = float(min(runs.exp.w))
        out.append((offsets_after(r, 150, low), at_vertex(r, runs.exp, 150)))
    tau = _tau(*base)
    (w, ew), (wo, ewo) = out
    return Outcome(len(run(*base).results), w, wo, ew, ewo, tau, wo <= tau < w)


def load_step(preset: str, extra: str) -> Callable[[Runner], Outcome]:
    """``preset``'s offset beyond the floor after the output step, and with ``extra``."""

    def compute(run: Runner) -> Outcome:
        from ..claims.disturbance import floor_of, reachable

        base = (f"experiment={preset}", "samples=250", "plant.load_step=[125,0.2]")
        out = []
        for runs in (run(*base), run(*base, extra)):
            stable = [r for r in runs.results if not r.unstable]
            floor = floor_of(reachable(runs.exp, runs.exp.w.size - 1))(0.0)
            excess = [offsets_after(r, 150, 0.0) - floor for r in stable]
            out.append((med(excess), med([at_vertex(r, runs.exp, 150) for r in stable])))
        tau = _tau(*base)
        (w, ew), (wo, ewo) = out
        return Outcome(len(run(*base).results), w, wo, ew, ewo, tau, wo <= tau < w)

    return compute


def gpc_slow(
    lam: float, forgetting: float, period: int, metric: str
) -> Callable[[Runner], Outcome]:
    """GPC's offset on model 2 (``metric``: its sign or its size) at ``lam`` and
    ``forgetting``, and with setpoint segments ``period`` samples long."""

    def compute(run: Runner) -> Outcome:
        base = ("experiment=fig4", f"controller.lam={lam}", f"estimator.forgetting={forgetting}")
        longer = (*base, f"period={period}", f"samples={4 * period}")
        out = []
        for runs in (run(*base), run(*longer)):
            stable = [r for r in runs.results if not r.unstable]
            m = [window_metrics(r) for r in stable]
            k, n = _sign_counts([x["mean_offset_post"] for x in m], True)
            v = k / n if metric == "sign" else med([x["offset_post"] for x in m])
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


def weight_bias(run: Runner) -> Outcome:
    """NLGPC's steady-state error with a perfect model at λ = 1, and at λ = 0 (eq. 33)."""
    from nlgpc.noise import lambda_bias

    base = ("experiment=fig1", "estimator=fixed", "plant.noise_var=0")
    with_, without = run(*base, "controller.lam=1.0"), run(*base, "controller.lam=0.0")
    s = settings(compose_config(list(base)))
    assert s.A is not None
    pred = lambda_bias(list(s.A), 1.0, s.N1, s.N2, 0, 1.0)
    w, wo = (window_metrics(r.results[0])["offset_post"] for r in (with_, without))
    limit = OFFSET_FLOOR  # offsets below 1 % of the setpoint span are "no offset" (method §13)
    return Outcome(1, w, wo, pred, lambda_bias(list(s.A), 0.0, 2, 3, 0, 1.0), limit,
                   wo <= limit < w)  # fmt: skip


def cstr_bound(run: Runner) -> Outcome:
    """The CSTR's dead-zone skips with Fi on its bound, and with a lower bound."""
    out = []
    for runs in (run("experiment=fig8"), run("experiment=fig8", "plant.u_bounds=[5000,50000]")):
        r = runs.results[0]
        out.append(
            (window_metrics(r)["skips_at_bound"], float(at_bound(r.u, runs.exp.bounds).sum()))
        )
    (w, ew), (wo, ewo) = out
    return Outcome(1, w, wo, ew, ewo, 0.0, wo == 0 < w)
