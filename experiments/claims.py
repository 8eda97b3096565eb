"""The paper's claims C1–C7 (SPEC §11), each tested by code over noise seeds.

    from experiments.claims import evaluate_claims
    out = evaluate_claims(seeds=range(20), workers=2)
    out.table    # one summary row per claim and one row per sub-claim (C2a, C2b, ...)
    out.sweeps   # the per-seed rows behind every row, and every tuning sweep

Every run is composed exactly as ``python -m experiments.run <overrides>`` would
compose it (:func:`~experiments.compose.compose_config`, then
:func:`~experiments.build.run_config`). One task is one override list and a
list of seeds; the worker composes the overrides once and sets ``seed`` on the
composed config for each seed (a test checks this equals composing
``seed=<s>``). Every run is seeded, so the numbers do not depend on ``workers``
(a test compares ``workers=1`` with ``workers=2``).

About 790 runs with 20 seeds: each stochastic configuration over every seed,
and the deterministic ones (noise-free CSTR default, its Ts × dead-zone grid,
the fixed-model λ sweep, the noise-free mismatch and model-1 runs) once, with
the first seed. The λ sweeps pick a best λ and then run the "much tuning"
variants there (a second stage).

Verdict rule, written once and applied to every row
----------------------------------------------------
A sub-claim has one pass/fail criterion per run (per seed). With ``f`` the
fraction of its runs that pass: **reproduced** if ``f >= 0.9``, **not
reproduced** if ``f <= 0.1`` (or there is no run to judge), **partly**
otherwise. A claim's summary row combines the sub-claims that test the paper's
statement in the paper's setting (Table 1 tuning, the project's defaults):
reproduced if all of them are, not reproduced if all of them are not
reproduced, partly otherwise. C5's rows count only stable seeds: the paper's
argument (§3.1.2) assumes a stable closed loop, so an unstable seed is outside
the claim (their number is in the reason); every other claim counts an unstable
seed as a failure. Rows whose statement starts with "Sensitivity:" test the
claim under a switch of the ambiguity ledger (or a property the paper's argument
leaves out, such as the sign test of :func:`bias_row`); they carry their own
verdict and are not counted in the summary. A row added after the first results
says so in its reason (C1c, C1d, C6c and the sign-test rows).

Windows
-------
The loops start from θ̂0 = (b = 1, the rest 1e-3), so the first setpoint
segment is dominated by identification (the paper's figures include it).
"Control quality" metrics use the *post-start-up* window: every sample from
the first setpoint change on (t >= 50 with the default schedule). Whole-run
numbers (SPEC §13, :func:`nlgpc.metrics.compute_metrics`) are kept in the
sweeps beside them. Steady-state offsets are the SPEC §13 segment offsets
(mean of w − y over the 10 samples that end N2 − d − 1 samples before the next
change) of the post-start-up segments; the metric is their largest |value|.
"""

from __future__ import annotations

import math
import signal
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from experiments.build import run_config, setpoint_levels
from experiments.compose import compose_config
from experiments.progress import progress
from experiments.schemas import (
    Config,
    CSTRConfig,
    GPCConfig,
    HammersteinConfig,
    RLSConfig,
)
from nlgpc.loop import Result
from nlgpc.metrics import (
    SETTLE_BAND,
    OffsetWindow,
    at_bound,
    segment_offsets,
    segments,
)
from nlgpc.noise import NOISE_K, lambda_bias, offset_noise_threshold

CLAIMS = ("C1", "C2", "C3", "C4", "C5", "C6", "C7")
COLUMNS = [
    "claim",
    "statement",
    "metric",
    "median",
    "q10",
    "q90",
    "n",
    "threshold",
    "verdict",
    "reason",
]
VERDICTS = ("reproduced", "partly", "not reproduced")
SENSITIVITY = "Sensitivity:"

# --- Verdict rule --------------------------------------------------------------------------
# "Reproduced" tolerates one failing seed in ten (a claim about typical behaviour, not about
# every noise realisation); "not reproduced" is the mirror image: it holds in at most one in ten.
PASS_REPRODUCED = 0.9
PASS_NOT_REPRODUCED = 0.1

# --- Thresholds, each with its reason -------------------------------------------------------
# "Similar" performance: a ratio within a factor 1.25 either way (symmetric on a log scale),
# i.e. a difference of less than a quarter. The same band decides "worse" (C2d, C3d): a ratio
# above it is a difference the similarity test (C1a) would call dissimilar.
SIMILAR_FACTOR = 1.25
# "More active": strictly more input movement than GPC in the same windows (ratio > 1).
MORE_ACTIVE_RATIO = 1.0
# Offsets are "noise-limited" when below NOISE_K standard errors of a 10-sample mean of the
# plant's open-loop output noise ξ/A (the noise a constant input would leave in the offset
# window; integral action only lowers it at low frequency). With 3 standard errors a seed
# without any bias exceeds it with probability ~0.3 % per segment (Gaussian). NOISE_K and the
# closed forms live in nlgpc.noise, which the run status shares.
# "Unacceptably large output": after the start-up the output leaves the setpoint range by
# more than the range itself (y > 2 or y < -1 for the 0 ↔ 1 schedule, a 100 % overshoot).
EXCURSION_RANGES = 1.0
# CSTR: an offset within the 5 % band of the 10 K step (0.5 K, the settling band of SPEC §13),
# and settled within half a setpoint segment (25 of the 50 samples).
CSTR_SETTLE_FRACTION = 0.5
# CSTR with measurement noise (A18 switch): σ = 0.1 K, 1 % of the 10 K step, a thermocouple's
# typical resolution; its 10-sample mean has a standard error of 0.03 K, far below 0.5 K.
CSTR_NOISE_STD = 0.1

# --- Sweeps ------------------------------------------------------------------------------------
# GPC's λ weights Δu²; model 2's static gain dy/du is ≈ 0.7 at y = 1 (u ≈ 2.1), so λ = 100
# weighs a unit input move like an output error of ~7 units: the grid runs from Table 1's
# loose tuning to very heavy penalisation, in decades.
GPC_LAMBDAS = (1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0)
# "After much tuning": at the best λ also the lowest forgetting factor of A9 and the other
# choice of GPC's model orders (A15: the §8 selection or the plant's linear part, whichever is
# not the default), alone and together.
OTHER_ORDERS = "plant" if GPCConfig.orders == "selected" else "selected"
GPC_VARIANTS: dict[str, tuple[str, ...]] = {
    "forgetting=0.98": ("estimator.forgetting=0.98",),
    f"orders={OTHER_ORDERS}": (f"controller.orders={OTHER_ORDERS}",),
    f"forgetting=0.98,orders={OTHER_ORDERS}": (
        "estimator.forgetting=0.98",
        f"controller.orders={OTHER_ORDERS}",
    ),
}
NLGPC_LAMBDAS = (1e-4, 1e-3, 1e-2, 0.1, 1.0)  # C5λ, NLGPC's weight on x itself (eq. 33)
CSTR_TS = (0.25, 0.5, 1.0, 2.0, 4.0)  # A11 sweep, min ("0.25–4 min")
CSTR_DEAD_ZONES = (0.0, 1e-3, 1e-2)  # A8 sweep: off, the default, ten times the default

# claim → (plant, NLGPC experiment, GPC experiment)
HAMMERSTEIN_PAIRS = {"C2": ("model2", "fig3", "fig4"), "C3": ("model3", "fig5", "fig6")}

# C5: NLGPC with deliberately wrong model structures (adaptive, the paper's noise).
MISMATCH_CASES: dict[str, tuple[str, tuple[str, ...]]] = {
    "model3_with_model2_structure": (
        "model 3 plant, nB = [1, 1] (model 2's structure: B_j one degree short)",
        ("experiment=fig5", "controller.model.nB=[1,1]"),
    ),
    "model2_linear_controller": (
        "model 2 plant, linear controller nB = [1] (no u² term)",
        ("experiment=fig3", "controller.model.nB=[1]"),
    ),
    "model4_no_bilinear": (
        "model 4 plant, controller without the bilinear term",
        ("experiment=fig7", "controller.model.bilinear=false"),
    ),
    "model2_first_order_A": (
        "model 2 plant, nA = 1 (A one order short)",
        ("experiment=fig3", "controller.model.nA=1"),
    ),
    "model4_linear_controller": (
        "model 4 plant, linear controller nB = [1], no bilinear term",
        ("experiment=fig7", "controller.model.nB=[1]", "controller.model.bilinear=false"),
    ),
}

# C7: plants that are not in the paper. With dead time d the horizons of Table 1 are shifted
# by d (N1 = d + 2, N2 = d + 3), so the cost looks at the same part of the response as
# Table 1 does for d = 0 (the text's rule N1 = d + 1, A16, shifted like Table 1's N1 = 2).
# Setpoints stay 0 ↔ 1: each plant reaches y = 1 at a moderate input (|u| < 2), well inside
# the bounds ±100; every static input map is monotone increasing on u >= -1.
NEW_PLANTS: dict[str, tuple[str, tuple[str, ...]]] = {
    "third_order_A": (
        "third-order A (roots 0.9, 0.5, -0.3), quadratic input",
        (
            "plant=custom",
            "plant.A=[1.0,-1.1,0.03,0.135]",
            "plant.B=[[0.02,0.01],[0.01,0.005]]",
        ),
    ),
    "cubic_input": (
        "cubic input nonlinearity (n = 3, monotone: b02² < 3 b01 b03)",
        (
            "plant=custom",
            "plant.A=[1.0,-1.2,0.35]",
            "plant.B=[[0.05,0.02],[0.02,0.01],[0.01,0.004]]",
        ),
    ),
    "model2_d1": (
        "model 2 with dead time d = 1 (N1 = 3, N2 = 4)",
        ("plant=model2", "plant.d=1", "controller.N1=3", "controller.N2=4"),
    ),
    "model3_d2": (
        "model 3 with dead time d = 2 (N1 = 4, N2 = 5)",
        ("plant=model3", "plant.d=2", "controller.N1=4", "controller.N2=5"),
    ),
    "high_nB": (
        "nB = 3 on both input powers",
        (
            "plant=custom",
            "plant.A=[1.0,-1.2,0.35]",
            "plant.B=[[0.03,0.02,0.01,0.005],[0.01,0.005,0.003,0.002]]",
        ),
    ),
}

Task = tuple[str, tuple[str, ...], tuple[int, ...]]  # (key, overrides, seeds)


@dataclass
class ClaimsOutput:
    """What :func:`evaluate_claims` returns.

    Attributes
    ----------
    table
        One row per claim (summary) and per sub-claim, columns :data:`COLUMNS`.
    sweeps
        Per-seed rows behind the claims and every tuning sweep, by file stem.
    n_runs
        Number of closed-loop runs made.
    """

    table: pd.DataFrame
    sweeps: dict[str, pd.DataFrame] = field(default_factory=dict)
    n_runs: int = 0


# ---------------------------------------------------------------------------------------------
# Verdicts


def verdict(pass_fraction: float) -> str:
    """The verdict of one sub-claim from the fraction of its runs that pass (module rule)."""
    if not np.isfinite(pass_fraction):
        return "not reproduced"
    if pass_fraction >= PASS_REPRODUCED:
        return "reproduced"
    if pass_fraction <= PASS_NOT_REPRODUCED:
        return "not reproduced"
    return "partly"


def combine(verdicts: Iterable[str]) -> str:
    """A claim's verdict from its counted sub-claims: all, none or some reproduced."""
    vs = list(verdicts)
    if not vs:
        return "not reproduced"
    if all(v == "reproduced" for v in vs):
        return "reproduced"
    if all(v == "not reproduced" for v in vs):
        return "not reproduced"
    return "partly"


def quantile(values: Sequence[float], q: float) -> float:
    """Linear-interpolation quantile that keeps +inf (an unstable run) instead of NaN."""
    x = np.sort(np.asarray([v for v in values if not np.isnan(v)], dtype=float))
    if x.size == 0:
        return math.nan
    pos = q * (x.size - 1)
    lo, hi = math.floor(pos), math.ceil(pos)
    a, b = float(x[lo]), float(x[hi])
    if a == b or pos == lo:
        return a
    if math.isinf(b) or math.isinf(a):
        return b if math.isinf(b) else a
    return a + (b - a) * (pos - lo)


# ---------------------------------------------------------------------------------------------
# One run → one record (the worker side)


def window_metrics(cfg: DictConfig, result: Result) -> dict[str, float]:
    """Post-start-up metrics of one run (module docstring: Windows)."""
    w_sched = result.schedule  # the whole schedule, also for a run stopped early
    segs = segments(w_sched)
    t_post = segs[1][0] if len(segs) > 1 else 0
    y, u, n_run = result.y, result.u, result.y.size
    e = result.w - y
    d = result.d
    N2 = result.horizon[1]
    window = OffsetWindow.of(result)
    levels = np.asarray(sorted(set(w_sched.tolist())), dtype=float)
    span = float(levels[-1] - levels[0]) if levels.size > 1 else 1.0
    out: dict[str, float] = {"t_post": float(t_post)}

    offsets = [o for _, o in segment_offsets(e, result.w, result.samples, window, first=t_post)]
    if result.unstable or not offsets:
        out.update(iae_post=math.inf, offset_post=math.inf, excursion_post=math.inf)
        out["mean_offset_post"] = math.nan
    else:
        post = slice(t_post, n_run)
        out["iae_post"] = float(np.abs(e[post]).sum())
        out["offset_post"] = float(np.max(np.abs(offsets)))
        out["mean_offset_post"] = float(np.mean(offsets))
        above = y[post] - levels[-1]
        below = levels[0] - y[post]
        out["excursion_post"] = float(max(0.0, above.max(), below.max()) / span)
    out["max_abs_y"] = float(np.max(np.abs(y))) if n_run else math.nan

    # Input activity (C1): Σ|Δu| per sample in the 2·N2 samples around each post-start-up
    # change c, [c − N2, c + N2) (from when the preview first shows the change until the
    # horizon has passed it), and per sample everywhere else after the start-up.
    du = np.abs(np.diff(u, prepend=u[0] if n_run else 0.0))
    near = np.zeros(n_run, dtype=bool)
    for start, _ in segs:
        if start >= t_post and start > 0:
            near[max(t_post, start - N2) : min(n_run, start + N2)] = True
    far = np.zeros(n_run, dtype=bool)
    far[t_post:] = True
    far &= ~near
    out["act_change"] = float(du[near].mean()) if near.any() else math.nan
    out["act_between"] = float(du[far].mean()) if far.any() else math.nan

    # Dead zone (A8): the updates the estimator skipped (the loop records which), and how
    # many of them came while the input behind them, u(t−d−1), sat on a bound.
    lo, hi = result.bounds
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    skipped = np.zeros(n_run, dtype=bool) if result.dead_zone is None else result.dead_zone
    behind = np.zeros(n_run, dtype=bool)  # u(t−d−1) on a bound (at rest before t = 0)
    behind[d + 1 :] = at_bound(u, result.bounds)[: max(n_run - d - 1, 0)]
    out["skips_counted"] = float(skipped.sum())
    out["skips_at_bound"] = float((skipped & behind).sum())
    out["in_bounds"] = float(bool(n_run == 0 or (u.min() >= lo - tol and u.max() <= hi + tol)))
    return out


def _thresholds(cfg: DictConfig) -> dict[str, float]:
    """The offset thresholds that belong to this run's plant (and the λ-bias prediction)."""
    pc, cc = cfg.plant, cfg.controller
    out = {"tau_offset": math.nan, "tau_paper_noise": math.nan, "lambda_bias_pred": math.nan}
    out["b1_zero"] = math.nan
    if pc.kind == "cstr":
        levels = sorted(setpoint_levels(cfg))
        out["tau_offset"] = SETTLE_BAND * (levels[-1] - levels[0])
        return out
    A = [float(a) for a in pc.A]
    zeros = np.roots(np.asarray(pc.B[0], dtype=float))  # zeros of B1 (largest modulus kept)
    if zeros.size:
        out["b1_zero"] = float(np.real(zeros[np.argmax(np.abs(zeros))]))
    out["tau_offset"] = offset_noise_threshold(A, float(pc.noise_var))
    out["tau_paper_noise"] = offset_noise_threshold(A, HammersteinConfig.noise_var)
    if cc.kind == "nlgpc" and cc.Nu == 1 and pc.B_bl is None:
        w = max(abs(v) for v in setpoint_levels(cfg))
        out["lambda_bias_pred"] = lambda_bias(A, float(cc.lam), cc.N1, cc.N2, int(pc.d), w)
    return out


def run_record(cfg: DictConfig, result: Result, row: dict[str, Any]) -> dict[str, Any]:
    """The SPEC §13 metrics row of one run, plus its windowed metrics and thresholds."""
    rec = dict(row)
    rec["lam"] = float(cfg.controller.lam)
    rec["forgetting"] = float(cfg.estimator.get("forgetting", math.nan))  # nan: fixed model
    rec["orders"] = str(cfg.controller.orders) if cfg.controller.kind == "gpc" else ""
    rec.update(window_metrics(cfg, result))
    rec.update(_thresholds(cfg))
    return rec


def _run_task(task: Task) -> list[dict[str, Any]]:
    """Worker: compose ``overrides`` once, run it for each seed (in order)."""
    key, overrides, seeds = task
    cfg = compose_config(list(overrides))
    out = []
    for s in seeds:
        cfg.seed = int(s)  # run_config never mutates cfg; a copy per seed would cost ~20 ms
        result, row = run_config(cfg)
        rec = {"key": key, "overrides": " ".join(overrides)}
        rec.update(run_record(cfg, result, row))
        out.append(rec)
    return out


def ignore_sigint() -> None:
    """Worker initializer: Ctrl-C is the parent's to handle (one line, no worker tracebacks)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _execute(tasks: Sequence[Task], workers: int) -> dict[str, pd.DataFrame]:
    """Run every task; the records of each key in seed order, whatever ``workers`` is."""
    if workers < 1:
        raise ValueError(f"workers: must be >= 1, got {workers}")
    if not tasks:
        return {}
    # Longest tasks (most seeds) first, so that the workers finish together; the records
    # go back to the tasks' own order, so nothing downstream sees the schedule.
    order = sorted(range(len(tasks)), key=lambda i: -len(tasks[i][2]))
    if workers == 1:
        done = [_run_task(tasks[i]) for i in order]
    else:
        with ProcessPoolExecutor(max_workers=workers, initializer=ignore_sigint) as pool:
            done = list(
                progress(
                    pool.map(_run_task, [tasks[i] for i in order]),
                    total=len(order),
                    desc="claims: configs run",
                )
            )
    results: list[list[dict[str, Any]]] = [[] for _ in tasks]
    for i, recs in zip(order, done, strict=True):
        results[i] = recs
    return {t[0]: pd.DataFrame(recs) for t, recs in zip(tasks, results, strict=True)}


# ---------------------------------------------------------------------------------------------
# Rows of the table


def sub_claim_row(
    claim: str,
    statement: str,
    metric: str,
    values: Sequence[float],
    passed: Sequence[bool],
    threshold: str,
    reason: Callable[[int, int], str],
) -> dict[str, Any]:
    """One sub-claim row; ``reason(k, n)`` gets the pass count ``k`` of ``n`` runs."""
    vals = [float(v) for v in values]
    n = len(passed)
    k = int(np.sum(passed))
    frac = k / n if n else math.nan
    return {
        "claim": claim,
        "statement": statement,
        "metric": metric,
        "median": quantile(vals, 0.5),
        "q10": quantile(vals, 0.1),
        "q90": quantile(vals, 0.9),
        "n": n,
        "threshold": threshold,
        "verdict": verdict(frac),
        "reason": reason(k, n),
    }


def bias_row(claim: str, label: str, nl: pd.DataFrame) -> dict[str, Any]:
    """Sensitivity row: is NLGPC's steady-state offset systematic (one-signed across seeds)?

    The offset rows test its size against the noise; this one tests its sign. Without a
    systematic error the mean signed offset of a stable seed is as often positive as
    negative, so the count of negative ones is Binomial(n, 1/2); a two-sided sign test
    with p < 0.05 says the offset is systematic. Added after review (it is not counted in
    the claim's summary).
    """
    from scipy.stats import binomtest

    signed = nl.loc[_stable(nl), "mean_offset_post"].to_numpy(dtype=float)
    n = int(signed.size)
    k_neg = int(np.sum(signed < 0))
    p = float(binomtest(k_neg, n, 0.5).pvalue) if n else math.nan
    ok = n > 0 and p >= 0.05
    return {
        "claim": claim,
        "statement": f"{SENSITIVITY} {label}: NLGPC's offset has no systematic sign across seeds",
        "metric": "mean signed post-start-up offset w − y per stable seed",
        "median": quantile(list(signed), 0.5),
        "q10": quantile(list(signed), 0.1),
        "q90": quantile(list(signed), 0.9),
        "n": n,
        "threshold": "sign test p >= 0.05",
        "verdict": "reproduced" if ok else "not reproduced",
        "reason": (
            f"{k_neg} of {n} stable seeds have y above w on average (sign test p = {p:.2g}): "
            + (
                "no evidence of a systematic offset."
                if ok
                else "the offset is systematic, though within the noise threshold of the "
                "size test. It sits in the w = 0 segments, where x is clipped at the vertex "
                "of the estimated quadratic (x_clips), so the input cannot go lower."
            )
        ),
    }


def _summary(claim: str, statement: str, subs: list[dict[str, Any]], n_runs: int) -> dict:
    counted = [r for r in subs if not r["statement"].startswith(SENSITIVITY)]
    parts = ", ".join(f"{r['claim']} {r['verdict']}" for r in subs)
    return {
        "claim": claim,
        "statement": statement,
        "metric": "verdicts of the counted sub-claims",
        "median": math.nan,
        "q10": math.nan,
        "q90": math.nan,
        "n": n_runs,
        "threshold": f"all of {', '.join(r['claim'] for r in counted)} reproduced",
        "verdict": combine(r["verdict"] for r in counted),
        "reason": f"{parts} (Sensitivity rows not counted); n = runs behind the claim.",
    }


def _unstable_note(df: pd.DataFrame) -> str:
    """'k unstable (leaving the envelope at samples …)' for a per-seed frame."""
    at = df.loc[~_stable(df), "unstable_at"].astype(int).tolist()
    return f"{len(at)} unstable" + (f", at samples {at}" if at else "")


def _med(x: Iterable[float]) -> float:
    return quantile(list(x), 0.5)


def _g(v: float) -> str:
    return f"{v:.3g}"


def _frac(k: int, n: int) -> str:
    return f"{k}/{n}"


# ---------------------------------------------------------------------------------------------
# The claims. Each has a plan (the runs it needs) and an evaluation (rows + sweeps).


def _seeds_task(key: str, overrides: Sequence[str], seeds: Sequence[int]) -> Task:
    return (key, tuple(overrides), tuple(int(s) for s in seeds))


def _gpc_key(exp: str, lam: float, variant: str = "") -> str:
    return f"{exp}/lam={lam:g}" + (f"/{variant}" if variant else "")


def _gpc_overrides(exp: str, lam: float, variant: str = "") -> tuple[str, ...]:
    extra = GPC_VARIANTS[variant] if variant else ()
    return (f"experiment={exp}", f"controller.lam={lam!r}", *extra)


def _plan_stage1(claims: Sequence[str], seeds: Sequence[int]) -> list[Task]:
    tasks: dict[str, Task] = {}

    def add(key: str, overrides: Sequence[str], run_seeds: Sequence[int] = seeds) -> None:
        tasks.setdefault(key, _seeds_task(key, overrides, run_seeds))

    if "C1" in claims:
        add("fig1", ["experiment=fig1"])
        add("fig2", ["experiment=fig2"])
        add("fig1/noise_free", ["experiment=fig1", "plant.noise_var=0"], seeds[:1])
        add("fig2/noise_free", ["experiment=fig2", "plant.noise_var=0"], seeds[:1])
    for c in ("C2", "C3"):
        if c in claims:
            _, nl, gp = HAMMERSTEIN_PAIRS[c]
            add(nl, [f"experiment={nl}"])
            for lam in GPC_LAMBDAS:
                add(_gpc_key(gp, lam), _gpc_overrides(gp, lam))
    if "C4" in claims:
        add("fig7", ["experiment=fig7"])
        add("model4_gpc", ["experiment=model4_gpc"])
    if "C5" in claims:
        for case, (_, ov) in MISMATCH_CASES.items():
            add(f"c5/{case}", ov)
            add(f"c5_noise_free/{case}", [*ov, "plant.noise_var=0"], seeds[:1])
        for lam in NLGPC_LAMBDAS:
            ov = [
                "experiment=fig1",
                "estimator=fixed",
                "plant.noise_var=0",
                f"controller.lam={lam!r}",
            ]
            add(f"c5_lambda/lam={lam:g}", ov, seeds[:1])
    if "C6" in claims:
        add("fig8", ["experiment=fig8"], seeds[:1])  # noise-free (A18): every seed is the same
        noise = ["experiment=fig8", f"plant.noise_std={CSTR_NOISE_STD!r}"]
        add("fig8/noise", noise)
        add("fig8/noise/dead_zone=0", [*noise, "estimator.dead_zone=0.0"])
        h = CSTRConfig.Ts_min / CSTRConfig.n_sub  # the default RK4 sub-step, min
        for ts in CSTR_TS:
            n_sub = max(CSTRConfig.n_sub, math.ceil(ts / h - 1e-9))
            for dz in CSTR_DEAD_ZONES:
                ov = [
                    "experiment=fig8",
                    f"plant.Ts_min={ts!r}",
                    f"plant.n_sub={n_sub}",
                    f"estimator.dead_zone={dz!r}",
                ]
                add(f"fig8/Ts={ts:g}/dead_zone={dz:g}", ov, seeds[:1])
    if "C7" in claims:
        for case, (_, ov) in NEW_PLANTS.items():
            add(f"c7/{case}", [*ov, f"name=c7_{case}"])
    return list(tasks.values())


def _best(frames: dict[str, pd.DataFrame], keys: Sequence[str]) -> str:
    """The key with the lowest median post-start-up IAE (unstable = inf); ties: the first."""
    meds = [_med(frames[k]["iae_post"]) for k in keys]
    return keys[int(np.argmin(meds))]


def _best_lambda(frames: dict[str, pd.DataFrame], gp: str) -> float:
    """Best λ among the heavily penalised ones (above Table 1's), by median post-start-up IAE."""
    heavy = [lam for lam in GPC_LAMBDAS if lam > GPC_LAMBDAS[0]]
    key = _best(frames, [_gpc_key(gp, lam) for lam in heavy])
    return heavy[[_gpc_key(gp, lam) for lam in heavy].index(key)]


def _plan_stage2(
    claims: Sequence[str], seeds: Sequence[int], frames: dict[str, pd.DataFrame]
) -> list[Task]:
    tasks = []
    for c in ("C2", "C3"):
        if c in claims:
            _, _, gp = HAMMERSTEIN_PAIRS[c]
            lam = _best_lambda(frames, gp)
            for variant in GPC_VARIANTS:
                key = _gpc_key(gp, lam, variant)
                tasks.append(_seeds_task(key, _gpc_overrides(gp, lam, variant), seeds))
    return tasks


PER_SEED = [
    "seed",
    "unstable",
    "unstable_at",
    "iae",
    "iae_post",
    "max_abs_offset",
    "offset_post",
    "mean_offset_post",
    "excursion_post",
    "max_abs_y",
    "max_settling",
    "tv_u",
    "max_abs_u",
    "act_change",
    "act_between",
    "sat_frac",
    "x_clips",
    "updates",
    "dead_zone_skips",
    "skips_counted",
    "skips_at_bound",
    "in_bounds",
    "tau_offset",
]


def _cols(df: pd.DataFrame, extra: Sequence[str] = ()) -> pd.DataFrame:
    return df[[c for c in [*PER_SEED, *extra] if c in df.columns]].reset_index(drop=True)


def _stable(df: pd.DataFrame) -> np.ndarray:
    return ~df["unstable"].astype(bool).to_numpy()


def _c1(f: dict[str, pd.DataFrame]) -> tuple[list[dict], dict[str, pd.DataFrame]]:
    nl, gp = f["fig1"], f["fig2"]
    assert (nl["seed"].to_numpy() == gp["seed"].to_numpy()).all()
    # Same seed → same noise sequence ξ: the comparison is paired seed by seed.
    ratio = nl["iae_post"].to_numpy() / gp["iae_post"].to_numpy()
    act = nl["act_change"].to_numpy() / gp["act_change"].to_numpy()
    act_far = nl["act_between"].to_numpy() / gp["act_between"].to_numpy()
    tv = nl["tv_u"].to_numpy() / gp["tv_u"].to_numpy()
    band = (1.0 / SIMILAR_FACTOR, SIMILAR_FACTOR)
    nf_ratio = (
        f["fig1/noise_free"]["iae_post"].to_numpy() / f["fig2/noise_free"]["iae_post"].to_numpy()
    )
    with np.errstate(invalid="ignore"):
        similar = (ratio >= band[0]) & (ratio <= band[1])
        active = act > MORE_ACTIVE_RATIO
        concentration = act / act_far
        concentrated = concentration > 1.0
    rows = [
        sub_claim_row(
            "C1a",
            "Model 1: NLGPC (fig 1) and GPC (fig 2) give similar responses",
            "post-start-up IAE ratio NLGPC/GPC (paired by seed)",
            ratio,
            similar,
            f"in [{band[0]:.2f}, {band[1]:.2f}]",
            lambda k, n: (
                f"'Similar' = within a factor {SIMILAR_FACTOR} either way; {_frac(k, n)} seeds "
                f"are (median IAE_post NLGPC {_g(_med(nl['iae_post']))}, GPC "
                f"{_g(_med(gp['iae_post']))}; whole-run IAE ratio "
                f"{_g(_med(nl['iae'] / gp['iae']))}, start-up included)."
            ),
        ),
        sub_claim_row(
            "C1b",
            "Model 1: NLGPC is more active at setpoint changes",
            "mean |Δu| per sample in [c−N2, c+N2) around changes, ratio NLGPC/GPC",
            act,
            active,
            f"> {MORE_ACTIVE_RATIO:g}",
            lambda k, n: (
                f"'More active' = more input movement than GPC in the same windows; "
                f"{_frac(k, n)} seeds are. Away from the changes the ratio is "
                f"{_g(_med(act_far))} (whole-run Σ|Δu| ratio {_g(_med(tv))}): NLGPC's u "
                f"rings between changes (u = x/B1, and 1/B1 has a pole at the zero of B1, "
                f"{_g(_med(nl['b1_zero']))}), so the extra activity is not specific to the "
                f"setpoint changes."
            ),
        ),
        sub_claim_row(
            "C1d",
            "Model 1: NLGPC's extra activity is concentrated at the setpoint changes",
            "(NLGPC/GPC activity ratio near changes) / (the same ratio between changes)",
            concentration,
            concentrated,
            "> 1",
            lambda k, n: (
                f"The paper says 'more active at the instant of setpoint change': NLGPC's "
                f"excess over GPC must be larger near the changes than between them. C1b's "
                f"'> 1' also holds when NLGPC is more active everywhere, so this row was added "
                f"after review; {_frac(k, n)} seeds (median ratio near changes "
                f"{_g(_med(act))}, between {_g(_med(act_far))})."
            ),
        ),
        sub_claim_row(
            "C1c",
            f"{SENSITIVITY} C1a without noise (plant.noise_var=0)",
            "post-start-up IAE ratio NLGPC/GPC, noise-free",
            nf_ratio,
            (nf_ratio >= band[0]) & (nf_ratio <= band[1]),
            f"in [{band[0]:.2f}, {band[1]:.2f}]",
            lambda k, n: (
                f"Same band as C1a; noise-free the setpoint responses alone give a ratio of "
                f"{_g(float(nf_ratio[0]))} ({_frac(k, n)} within the band), against C1a's "
                f"median {_g(quantile(list(ratio), 0.5))} with the paper's noise."
            ),
        ),
    ]
    rows.sort(key=lambda r: r["claim"])
    sweep = pd.DataFrame(
        {
            "seed": nl["seed"],
            "iae_post_nlgpc": nl["iae_post"],
            "iae_post_gpc": gp["iae_post"],
            "iae_post_ratio": ratio,
            "iae_nlgpc": nl["iae"],
            "iae_gpc": gp["iae"],
            "act_change_nlgpc": nl["act_change"],
            "act_change_gpc": gp["act_change"],
            "act_change_ratio": act,
            "act_between_ratio": act_far,
            "tv_u_ratio": tv,
            "offset_post_nlgpc": nl["offset_post"],
            "offset_post_gpc": gp["offset_post"],
        }
    )
    return rows, {"c1_model1": sweep}


def _c23(claim: str, f: dict[str, pd.DataFrame]) -> tuple[list[dict], dict[str, pd.DataFrame]]:
    plant, nl_exp, gp = HAMMERSTEIN_PAIRS[claim]
    nl = f[nl_exp]
    loose = f[_gpc_key(gp, GPC_LAMBDAS[0])]
    lam = _best_lambda(f, gp)
    heavy = f[_gpc_key(gp, lam)]
    grid = [_gpc_key(gp, x) for x in GPC_LAMBDAS] + [_gpc_key(gp, lam, v) for v in GPC_VARIANTS]
    best_key = _best(f, grid)
    tuned = f[best_key]
    tau = float(nl["tau_offset"].iloc[0])
    m = plant.replace("model", "model ")

    nl_ok = _stable(nl) & (nl["offset_post"].to_numpy() <= tau)
    excursion = loose["excursion_post"].to_numpy()
    large = ~_stable(loose) | (excursion > EXCURSION_RANGES)
    better = _stable(heavy) & (heavy["iae_post"].to_numpy() < loose["iae_post"].to_numpy())
    ratio = heavy["iae_post"].to_numpy() / nl["iae_post"].to_numpy()
    worse = ratio > SIMILAR_FACTOR
    tuned_off = tuned["offset_post"].to_numpy()
    persistent = _stable(tuned) & (tuned_off > tau)
    n_unst = int((~_stable(loose)).sum())
    t_unst = loose.loc[~_stable(loose), "unstable_at"]
    slow = ", ".join(
        f"λ = {x:g}: {_g(_med(f[_gpc_key(gp, x)]['offset_post']))}" for x in GPC_LAMBDAS if x > lam
    )
    rows = [
        sub_claim_row(
            f"{claim}a",
            f"{m.capitalize()}: NLGPC controls well",
            "post-start-up max |offset| (stable runs; inf if unstable)",
            nl["offset_post"],
            nl_ok,
            f"stable and <= {_g(tau)}",
            lambda k, n: (
                f"Threshold = {NOISE_K:g} standard errors of a 10-sample mean of the output "
                f"noise ξ/A (noise-limited); {_frac(k, n)} seeds stable and within it "
                f"({_unstable_note(nl)}; median IAE_post "
                f"{_g(_med(nl['iae_post']))})."
            ),
        ),
        sub_claim_row(
            f"{claim}b",
            f"{m.capitalize()}: loosely tuned GPC (Table 1, λ = {GPC_LAMBDAS[0]:g}) gives large "
            "outputs or instability",
            "post-start-up excursion beyond the setpoint range, in ranges (inf if unstable)",
            excursion,
            large,
            f"unstable or > {EXCURSION_RANGES:g}",
            lambda k, n: (
                f"'Large' = leaving the setpoint range by more than the range (100 % "
                f"overshoot) after the start-up, or instability (|y| > 100); {_frac(k, n)} "
                f"seeds (GPC orders: {loose['orders'].iloc[0]}, A15): {n_unst} unstable, "
                f"leaving the envelope at sample "
                f"{_g(_med(t_unst)) if n_unst else '-'} (median), i.e. during the start-up, "
                f"after u reached |u| = {_g(_med(loose['max_abs_u']))} (median; bounds ±100) "
                f"where the u² term dominates."
            ),
        ),
        sub_claim_row(
            f"{claim}c",
            f"{m.capitalize()}: heavily penalised GPC is better than loosely tuned",
            f"post-start-up IAE of GPC at the best λ = {lam:g} (inf if unstable)",
            heavy["iae_post"],
            better,
            "stable and < loosely tuned IAE_post",
            lambda k, n: (
                f"Best λ = the λ > {GPC_LAMBDAS[0]:g} of the sweep with the lowest median "
                f"IAE_post (selection on the same seeds, which favours GPC); {_frac(k, n)} "
                f"seeds stable and better than at λ = {GPC_LAMBDAS[0]:g} "
                f"({int(_stable(heavy).sum())} stable)."
            ),
        ),
        sub_claim_row(
            f"{claim}d",
            f"{m.capitalize()}: but heavily penalised GPC is still unsatisfactory (worse than "
            "NLGPC)",
            f"post-start-up IAE ratio GPC(λ = {lam:g}) / NLGPC (paired by seed)",
            ratio,
            worse,
            f"> {SIMILAR_FACTOR:g}",
            lambda k, n: (
                f"'Unsatisfactory' = worse than NLGPC beyond the band C1a calls similar; "
                f"{_frac(k, n)} seeds (median IAE_post GPC {_g(_med(heavy['iae_post']))}, "
                f"NLGPC {_g(_med(nl['iae_post']))})."
            ),
        ),
        sub_claim_row(
            f"{claim}e",
            f"{m.capitalize()}: a persistent offset remains after much tuning of GPC",
            f"post-start-up max |offset| of the best-tuned GPC ({best_key.split('/', 1)[1]})",
            tuned_off,
            persistent,
            f"stable and > {_g(tau)}",
            lambda k, n: (
                f"Best of the whole grid ({len(grid)} tunings: λ sweep, then forgetting 0.98 "
                f"and orders={OTHER_ORDERS} at λ = {lam:g}) by median IAE_post; an offset "
                f"beyond the noise threshold in "
                f"{_frac(k, n)} seeds (median {_g(_med(tuned_off))} vs NLGPC "
                f"{_g(_med(nl['offset_post']))}; mean signed offset "
                f"{_g(_med(tuned['mean_offset_post']))}). GPC's CARIMA model has integral "
                f"action, so a stable loop is not expected to keep a steady-state offset. "
                f"Penalised harder the median offset is larger ({slow or 'no larger λ'}): "
                f"there GPC is too slow to reach the setpoint within a segment."
            ),
        ),
        bias_row(f"{claim}f", m.capitalize(), nl),
    ]
    per_seed = pd.concat(
        [
            _cols(nl).assign(controller="nlgpc", tuning="Table 1"),
            _cols(loose).assign(controller="gpc", tuning=f"lam={GPC_LAMBDAS[0]:g}"),
            _cols(heavy).assign(controller="gpc", tuning=f"lam={lam:g} (best λ)"),
            _cols(tuned).assign(controller="gpc", tuning=f"{best_key} (best tuned)"),
        ],
        ignore_index=True,
    )
    return rows, {f"{claim.lower()}_{plant}": per_seed}


def _gpc_sweep(f: dict[str, pd.DataFrame], claims: Sequence[str]) -> dict[str, pd.DataFrame]:
    """Every GPC tuning run of C2/C3 (per seed) and its summary by grid point."""
    parts = []
    for c in ("C2", "C3"):
        if c not in claims:
            continue
        plant, _, gp = HAMMERSTEIN_PAIRS[c]
        for key in [k for k in f if k.startswith(f"{gp}/lam=")]:
            parts.append(_cols(f[key], ("lam", "forgetting", "orders")).assign(plant=plant))
    if not parts:
        return {}
    per_seed = pd.concat(parts, ignore_index=True)
    front = ["plant", "lam", "forgetting", "orders"]
    per_seed = per_seed[front + [c for c in per_seed.columns if c not in front]]
    summary = (
        per_seed.groupby(front, sort=True)
        .agg(
            n=("seed", "size"),
            stable_frac=("unstable", lambda s: float((s == 0).mean())),
            median_unstable_at=("unstable_at", lambda s: _med(s[s >= 0]) if (s >= 0).any() else -1),
            median_iae_post=("iae_post", _med),
            q10_iae_post=("iae_post", lambda s: quantile(list(s), 0.1)),
            q90_iae_post=("iae_post", lambda s: quantile(list(s), 0.9)),
            median_offset_post=("offset_post", _med),
            median_excursion_post=("excursion_post", _med),
            median_max_abs_y=("max_abs_y", _med),
        )
        .reset_index()
    )
    return {"gpc_lambda": per_seed, "gpc_tuning_summary": summary}


def _c4(f: dict[str, pd.DataFrame]) -> tuple[list[dict], dict[str, pd.DataFrame]]:
    nl, gp = f["fig7"], f["model4_gpc"]
    tau = float(nl["tau_offset"].iloc[0])
    ok = _stable(nl) & (nl["offset_post"].to_numpy() <= tau)
    n_gpc_unst = int((~_stable(gp)).sum())
    rows = [
        sub_claim_row(
            "C4a",
            "Model 4 (bilinear): NLGPC gives good control",
            "post-start-up max |offset| (inf if unstable)",
            nl["offset_post"],
            ok,
            f"stable and <= {_g(tau)}",
            lambda k, n: (
                f"Threshold = {NOISE_K:g} standard errors of a 10-sample mean of the linear "
                f"part of the output noise, ξ/A; {_frac(k, n)} seeds stable and within it "
                f"({_unstable_note(nl)}; median IAE_post {_g(_med(nl['iae_post']))}, whole-run IAE "
                f"{_g(_med(nl['iae']))}). For comparison GPC (no figure in the paper) is "
                f"unstable in {n_gpc_unst}/{len(gp)} seeds."
            ),
        ),
        bias_row("C4b", "Model 4", nl),
    ]
    per_seed = pd.concat(
        [_cols(nl).assign(controller="nlgpc"), _cols(gp).assign(controller="gpc")],
        ignore_index=True,
    )
    return rows, {"c4_model4": per_seed}


def _c5(f: dict[str, pd.DataFrame]) -> tuple[list[dict], dict[str, pd.DataFrame]]:
    rows, parts, nf_parts = [], [], []
    for j, (case, (text, _)) in enumerate(MISMATCH_CASES.items()):
        df = f[f"c5/{case}"]
        tau = float(df["tau_offset"].iloc[0])
        st = _stable(df)
        stable_df = df[st]
        nf = f[f"c5_noise_free/{case}"]
        nf_off = float(nf["offset_post"].iloc[0])
        n_unst = int((~st).sum())
        rows.append(
            sub_claim_row(
                f"C5{chr(ord('a') + j)}",
                f"No steady-state error whatever the modelling error: {text}",
                "post-start-up max |offset|, stable runs only",
                stable_df["offset_post"],
                (stable_df["offset_post"] <= tau).to_numpy(),
                f"<= {_g(tau)}",
                lambda k, n, n_unst=n_unst, nf_off=nf_off, df=df: (
                    f"The paper's argument assumes a stable loop, so n counts the stable "
                    f"seeds ({n_unst} of {len(df)} unstable"
                    + ("; the premise fails, so nothing supports the claim" if n == 0 else "")
                    + f"); threshold = {NOISE_K:g} noise standard errors of a 10-sample mean; "
                    f"{_frac(k, n)} within it. Noise-free the same mismatch "
                    + (f"leaves {_g(nf_off)}" if math.isfinite(nf_off) else "is unstable too")
                    + f" (median {_g(_med(df['x_clips']))} x clips: samples where the x(t) "
                    f"asked for lay outside what the estimated input map reaches on its "
                    f"gain-sign branch, §7)."
                ),
            )
        )
        parts.append(_cols(df).assign(case=case))
        nf_parts.append(_cols(nf).assign(case=case))

    lam_keys = [f"c5_lambda/lam={lam:g}" for lam in NLGPC_LAMBDAS]
    lam_df = pd.concat([f[k] for k in lam_keys], ignore_index=True)
    lam_df = lam_df.assign(lam=list(NLGPC_LAMBDAS))
    tau_paper = float(lam_df["tau_paper_noise"].iloc[0])
    off = lam_df["offset_post"].to_numpy()
    pred = lam_df["lambda_bias_pred"].to_numpy()
    grows = bool(np.all(np.diff(off) > 0))
    rows.append(
        sub_claim_row(
            "C5λ",
            f"{SENSITIVITY} with a perfect model, the steady-state error of NLGPC's weight on "
            "x stays invisible at the paper's noise for every λ swept (model 1, true "
            "parameters, noise-free)",
            f"post-start-up max |offset| over λ ∈ {list(NLGPC_LAMBDAS)}",
            off,
            off <= tau_paper,
            f"<= {_g(tau_paper)} (model 1's noise threshold at the paper's noise)",
            lambda k, n: (
                f"Finding of this replication: NLGPC weights x itself, not Δx (eq. 33), so "
                f"every λ > 0 leaves a steady-state error even with a perfect model, "
                f"w·κ/(1+κ) with κ = λA(1)/Σ_i s_i (s_i the step response over the horizon). "
                f"Measured {', '.join(_g(v) for v in off)} vs predicted "
                f"{', '.join(_g(v) for v in pred)} ({'growing' if grows else 'not monotone'} "
                f"with λ): negligible at Table 1's λ = {NLGPC_LAMBDAS[0]:g}; {_frac(k, n)} λ "
                f"values stay below the {_g(tau_paper)} an offset needs to show through the "
                f"paper's noise, which is all this row's verdict says."
            ),
        )
    )
    sweeps = {
        "c5_mismatch": pd.concat(parts, ignore_index=True),
        "c5_noise_free": pd.concat(nf_parts, ignore_index=True),
        "nlgpc_lambda_bias": lam_df[
            ["lam", "offset_post", "lambda_bias_pred", "max_abs_offset", "iae", "unstable"]
        ].rename(columns={"lambda_bias_pred": "predicted_bias"}),
    }
    return rows, sweeps


def _cstr_ok(df: pd.DataFrame, settle_max: float) -> np.ndarray:
    return (
        _stable(df)
        & df["in_bounds"].astype(bool).to_numpy()
        & (df["offset_post"].to_numpy() <= df["tau_offset"].to_numpy())
        & (df["max_settling"].to_numpy() <= settle_max)
    )


def _cstr_failures(df: pd.DataFrame, col: str, settle_max: float) -> str:
    """Which criterion each failing run of a CSTR sweep misses, e.g. 'Ts_min=2: offset 0.6 K'."""
    out = []
    for r, ok in zip(df.itertuples(), _cstr_ok(df, settle_max), strict=True):
        if ok:
            continue
        why = []
        if r.unstable:
            why.append("runaway")
        if not r.in_bounds:
            why.append("Fi outside its bounds")
        if r.offset_post > r.tau_offset:
            why.append(f"offset {_g(r.offset_post)} K")
        if r.max_settling > settle_max:
            why.append(f"settling {_g(r.max_settling)}")
        out.append(f"{col}={getattr(r, col):g}: {', '.join(why)}")
    return "; ".join(out) or "none"


def _c6(f: dict[str, pd.DataFrame]) -> tuple[list[dict], dict[str, pd.DataFrame]]:
    settle_max = CSTR_SETTLE_FRACTION * Config.period
    det, noisy, noisy_dz0 = f["fig8"], f["fig8/noise"], f["fig8/noise/dead_zone=0"]
    tau = float(det["tau_offset"].iloc[0])
    crit = f"stable, Fi in bounds, <= {_g(tau)} K, settling <= {settle_max:g} samples"

    def why(df: pd.DataFrame, what: str) -> Callable[[int, int], str]:
        return lambda k, n: (
            f"{what}; tolerance = the 5 % band of the 10 K step, settling within half a "
            f"segment; {_frac(k, n)} runs pass (median settling {_g(_med(df['max_settling']))} "
            f"samples, IAE_post {_g(_med(df['iae_post']))} K·samples). Fi within its bounds in "
            f"{int(df['in_bounds'].sum())}/{len(df)} runs (true by construction: the loop clips "
            f"u); it sits on a bound {_g(100 * _med(df['sat_frac']))} % "
            f"of the samples; median {_g(_med(df['dead_zone_skips']))} dead-zone skips "
            f"({_g(_med(df['skips_at_bound']))} with Fi on a bound) and "
            f"{_g(_med(df['x_clips']))} x clips."
        )

    sweep_keys = [k for k in f if k.startswith("fig8/Ts=")]
    sw = pd.concat([f[k] for k in sweep_keys], ignore_index=True)
    sw = sw.assign(
        Ts_min=[float(k.split("/")[1].split("=")[1]) for k in sweep_keys],
        dead_zone=[float(k.split("/")[2].split("=")[1]) for k in sweep_keys],
    )
    default_dz = RLSConfig.dead_zone
    ts_rows = sw[sw["dead_zone"] == default_dz].sort_values("Ts_min")
    dz_rows = sw[sw["Ts_min"] == CSTRConfig.Ts_min].sort_values("dead_zone")
    ts_fail = _cstr_failures(ts_rows, "Ts_min", settle_max)
    dz_fail = _cstr_failures(dz_rows, "dead_zone", settle_max)
    rows = [
        sub_claim_row(
            "C6a",
            "CSTR: NLGPC controls To well with Fi within its bounds (deterministic default, "
            "no noise)",
            "post-start-up max |offset|, K",
            det["offset_post"],
            _cstr_ok(det, settle_max),
            crit,
            why(det, "Noise-free by default (A18): one run stands for every seed"),
        ),
        sub_claim_row(
            "C6b",
            f"CSTR: as C6a with measurement noise σ = {CSTR_NOISE_STD:g} K (A18 switch)",
            "post-start-up max |offset|, K",
            noisy["offset_post"],
            _cstr_ok(noisy, settle_max),
            crit,
            why(noisy, f"{len(noisy)} noise seeds"),
        ),
        sub_claim_row(
            "C6c",
            f"{SENSITIVITY} C6b with the dead zone off (A8, δ = 0)",
            "post-start-up max |offset|, K",
            noisy_dz0["offset_post"],
            _cstr_ok(noisy_dz0, settle_max),
            crit,
            why(noisy_dz0, f"{len(noisy_dz0)} noise seeds, every update applied"),
        ),
        sub_claim_row(
            "C6d",
            f"{SENSITIVITY} C6a over the sampling interval Ts ∈ {list(CSTR_TS)} min (A11)",
            "post-start-up max |offset|, K",
            ts_rows["offset_post"],
            _cstr_ok(ts_rows, settle_max),
            crit,
            lambda k, n: (
                f"RK4 sub-step kept at the default's {CSTRConfig.Ts_min / CSTRConfig.n_sub:g} "
                f"min; the schedule stays 50 samples per setpoint; {_frac(k, n)} intervals "
                f"pass (failing: {ts_fail})."
            ),
        ),
        sub_claim_row(
            "C6e",
            f"{SENSITIVITY} C6a over the dead zone δ ∈ {list(CSTR_DEAD_ZONES)} (A8)",
            "post-start-up max |offset|, K",
            dz_rows["offset_post"],
            _cstr_ok(dz_rows, settle_max),
            crit,
            lambda k, n: (
                f"{_frac(k, n)} pass (failing: {dz_fail}); skipped updates with "
                f"Fi on a bound: "
                + ", ".join(
                    f"δ={r.dead_zone:g}: {r.skips_at_bound:.0f} of {r.skips_counted:.0f}"
                    for r in dz_rows.itertuples()
                )
                + " (sweeps/cstr_ts_dead_zone.csv has every Ts)."
            ),
        ),
    ]
    front = ["Ts_min", "dead_zone"]
    sweep = sw[front + [c for c in _cols(sw).columns]].sort_values(front).reset_index(drop=True)
    per_seed = pd.concat(
        [
            _cols(det).assign(noise_std=0.0, dead_zone=RLSConfig.dead_zone),
            _cols(noisy).assign(noise_std=CSTR_NOISE_STD, dead_zone=RLSConfig.dead_zone),
            _cols(noisy_dz0).assign(noise_std=CSTR_NOISE_STD, dead_zone=0.0),
        ],
        ignore_index=True,
    )
    return rows, {"c6_cstr": per_seed, "cstr_ts_dead_zone": sweep}


def _c7(f: dict[str, pd.DataFrame]) -> tuple[list[dict], dict[str, pd.DataFrame]]:
    rows, parts = [], []
    for j, (case, (text, _)) in enumerate(NEW_PLANTS.items()):
        df = f[f"c7/{case}"]
        tau = float(df["tau_offset"].iloc[0])
        ok = _stable(df) & (df["offset_post"].to_numpy() <= tau)
        rows.append(
            sub_claim_row(
                f"C7{chr(ord('a') + j)}",
                f"Not restricted to an order or nonlinearity: {text}",
                "post-start-up max |offset| (inf if unstable)",
                df["offset_post"],
                ok,
                f"stable and <= {_g(tau)}",
                lambda k, n, df=df: (
                    f"Controller structure = the plant's; threshold = {NOISE_K:g} standard "
                    f"errors of a 10-sample mean of this plant's ξ/A; {_frac(k, n)} seeds "
                    f"stable and within it ({_unstable_note(df)}; median "
                    f"IAE_post {_g(_med(df['iae_post']))}, max |u| {_g(_med(df['max_abs_u']))})."
                ),
            )
        )
        parts.append(_cols(df).assign(case=case))
    return rows, {"c7_plants": pd.concat(parts, ignore_index=True)}


STATEMENTS = {
    "C1": "Model 1 (linear): NLGPC and GPC give similar responses; NLGPC more active at "
    "setpoint changes",
    "C2": "Model 2: NLGPC controls well; GPC does not (large outputs or instability loosely "
    "tuned, better but unsatisfactory heavily penalised, a persistent offset after much tuning)",
    "C3": "Model 3: as C2",
    "C4": "Model 4 (bilinear): NLGPC gives good control",
    "C5": "NLGPC has no steady-state error whatever the modelling error (§3.1.2)",
    "C6": "CSTR: NLGPC controls To well with a simple Hammerstein model, Fi within its bounds",
    "C7": "The algorithm is not restricted to a particular order of dynamics or nonlinearity",
}


def _runs_of(claim: str, frames: dict[str, pd.DataFrame]) -> int:
    prefixes = {
        "C1": ("fig1", "fig2"),
        "C2": ("fig3", "fig4/"),
        "C3": ("fig5", "fig6/"),
        "C4": ("fig7", "model4_gpc"),
        "C5": ("c5",),
        "C6": ("fig8",),
        "C7": ("c7/",),
    }[claim]
    return int(sum(len(df) for k, df in frames.items() if k.startswith(prefixes)))


def evaluate_claims(
    seeds: Iterable[int] = range(20),
    workers: int = 2,
    claims: Sequence[str] = CLAIMS,
) -> ClaimsOutput:
    """Evaluate the claims C1–C7 of SPEC §11 over noise ``seeds``.

    Parameters
    ----------
    seeds
        Noise seeds of every stochastic run (at least 20 for the reported table).
        Deterministic runs (noise-free CSTR, fixed-model λ sweep, noise-free
        mismatch runs) use the first seed only.
    workers
        Worker processes; the numbers do not depend on it.
    claims
        A subset of :data:`CLAIMS` (for tests); the table then has only these.

    Returns
    -------
    ClaimsOutput
        The table (columns :data:`COLUMNS`) and the sweeps behind it.
    """
    seeds = tuple(int(s) for s in seeds)
    if not seeds:
        raise ValueError("seeds: must name at least one seed")
    unknown = [c for c in claims if c not in CLAIMS]
    if unknown:
        raise ValueError(f"claims: unknown {unknown}, choose from {list(CLAIMS)}")
    claims = tuple(c for c in CLAIMS if c in claims)
    frames = _execute(_plan_stage1(claims, seeds), workers)
    frames.update(_execute(_plan_stage2(claims, seeds, frames), workers))

    evaluators: dict[str, Callable[[dict[str, pd.DataFrame]], tuple[list, dict]]] = {
        "C1": _c1,
        "C2": lambda f: _c23("C2", f),
        "C3": lambda f: _c23("C3", f),
        "C4": _c4,
        "C5": _c5,
        "C6": _c6,
        "C7": _c7,
    }
    rows: list[dict[str, Any]] = []
    sweeps: dict[str, pd.DataFrame] = {}
    for c in claims:
        subs, sw = evaluators[c](frames)
        rows.append(_summary(c, STATEMENTS[c], subs, _runs_of(c, frames)))
        rows.extend(subs)
        sweeps.update(sw)
    sweeps.update(_gpc_sweep(frames, claims))
    table = pd.DataFrame(rows, columns=COLUMNS)
    return ClaimsOutput(table=table, sweeps=sweeps, n_runs=sum(len(df) for df in frames.values()))
