"""Evaluate the claims table: run the plan, compute each row's evidence, apply the table.

    from . import evaluate_claims
    out = evaluate_claims(seeds=range(200), workers=2)
    out.table    # one summary row per claim and one row per sub-claim (C2a, C2b, ...)
    out.sweeps   # the per-seed rows behind every row, and every tuning sweep

Each claim family turns its runs into :class:`~experiments.claims.rows.Evidence`, one
per row of :data:`~experiments.claims.table.ROWS` (:mod:`experiments.claims.evidence`).
:func:`build_row` then applies the row's criterion and rule; nothing about a verdict
is decided outside :mod:`~experiments.claims.criteria` and
:mod:`~experiments.claims.verdict`.

About 15 000 runs with the default 200 seeds (:data:`DEFAULT_SEEDS`): each
stochastic configuration over every seed, as one batch of the batched engine,
and the deterministic ones (noise-free CSTR default, its Ts × dead-zone grid,
the fixed-model λ sweep, the noise-free mismatch and model-1 runs) once, with
the first seed. The λ sweeps pick a best λ and then run the "much tuning"
variants there (a second stage). The ``-map`` rows read the tuning map's best
tuning from ``results/gpc_best_vs_nlgpc.csv`` (:mod:`experiments.claims.inputs`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from ..app.io import RESULTS
from . import gpc_fails_on_hammerstein
from .analysis import DEFAULT as DEFAULT_ANALYSIS
from .analysis import Analysis, Taus
from .evidence import Frames, Judge
from .execute import Extra, execute, with_extra
from .keys import RunKey, Task
from .rows import COLUMNS, LEVEL_COLUMNS, build_row, level_rows, summary_row
from .spec import Scope
from .table import CLAIM_IDS, CLAIMS_TABLE, claim_of, rows_of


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
    frames
        The per-seed records of every run, by key (what :func:`judge_claims` judges).
    by_level
        Each offset and IAE row's metric by setpoint level (``results/claims_by_level.csv``,
        columns :data:`~experiments.claims.rows.LEVEL_COLUMNS`; the disturbance rows,
        judged per level against their floors already, are left out).
    per_seed
        Each row's statistic per run, as its criterion judged it (:data:`PER_SEED_COLUMNS`;
        ``results/claims_per_seed.csv``).
    """

    table: pd.DataFrame
    sweeps: dict[str, pd.DataFrame] = field(default_factory=dict)
    n_runs: int = 0
    frames: dict[RunKey, pd.DataFrame] = field(default_factory=dict)
    by_level: pd.DataFrame = field(default_factory=lambda: pd.DataFrame(columns=LEVEL_COLUMNS))
    per_seed: pd.DataFrame | None = None


PER_SEED_COLUMNS = ["claim", "run", "value", "stable"]
"""``results/claims_per_seed.csv``: a row id, the run's position among the row's runs (the
claims' seed order), the row's statistic for it and whether the run stayed stable."""


def per_seed_rows(claim: str, values: Sequence[float], stable: Sequence[bool]) -> list[dict]:
    """One row of :data:`PER_SEED_COLUMNS` per run of a claims row's evidence."""
    ok = list(stable) if len(stable) == len(values) else [True] * len(values)
    return [
        {"claim": claim, "run": i, "value": float(v), "stable": bool(s)}
        for i, (v, s) in enumerate(zip(values, ok, strict=True))
    ]


def row_runs(row_id: str) -> Callable[[RunKey], bool]:
    """The runs a claims-table row is judged on (for the multiverse's ``applied``): its
    claim's ``row_runs`` for it (the disturbance rows' own runs, a ``-map`` row's NLGPC
    and map-tuned GPC …), else the claim's runs."""
    claim = claim_of(row_id[:2])
    return claim.row_runs(row_id) or claim.runs


DEFAULT_SEEDS = 200  # noise seeds 0 … 199 of every stochastic configuration
LATER_STAGES = max(len(c.later) for c in CLAIMS_TABLE)  # run after stage 1, even if empty


def plan_stage1(
    claims: Sequence[str],
    seeds: Sequence[int],
    disturbances: bool = True,
    results_dir: Path = RESULTS,
) -> list[Task]:
    """Every run the claims need before the best GPC λ is known: each claim's ``keys``
    (:class:`~experiments.claims.spec.Claim`), in claim order, each key once.

    Every task names every seed; :func:`experiments.claims.execute.execute` runs a
    deterministic one once. ``disturbances``: with C5, also the disturbance rows' runs.
    The ``-map`` runs read the tuning map's best tuning from ``results_dir``
    (:func:`experiments.claims.plan.map_best_settings`).
    """
    scope = Scope(disturbances, results_dir)
    tasks: dict[RunKey, Task] = {}
    for c in CLAIMS_TABLE:
        for key in c.keys(scope) if c.id in claims else ():
            tasks.setdefault(key, Task(key, tuple(int(s) for s in seeds)))
    return list(tasks.values())


def run_claims(
    seeds: Iterable[int] = range(DEFAULT_SEEDS),
    workers: int = 2,
    claims: Sequence[str] = CLAIM_IDS,
    extra: Extra | None = None,
    disturbances: bool = True,
    execute_fn: Callable[..., Frames] | None = None,
    results_dir: Path = RESULTS,
) -> Frames:
    """Every run the claims need, by key: the per-seed records :func:`judge_claims` judges.

    ``execute_fn`` replaces :func:`experiments.claims.execute.execute` (the multiverse
    reuses the default reading's runs that a switch does not reach); ``results_dir`` holds
    the tuning map's CSV the ``-map`` runs read (:mod:`experiments.claims.inputs`).
    """
    seeds = tuple(int(s) for s in seeds)
    if not seeds:
        raise ValueError("seeds: must name at least one seed")
    claims = _claim_ids(claims)
    run = with_extra(execute if execute_fn is None else execute_fn, extra)
    frames = run(plan_stage1(claims, seeds, disturbances, results_dir), workers)
    chosen = [c for c in CLAIMS_TABLE if c.id in claims]
    for stage in range(LATER_STAGES):  # each from the records of the stages before it
        tasks: dict[RunKey, Task] = {}
        for c in chosen:
            for key in c.later[stage](frames) if stage < len(c.later) else ():
                tasks.setdefault(key, Task(key, seeds))
        frames.update(run(list(tasks.values()), workers))
    return frames


def _claim_ids(claims: Sequence[str]) -> tuple[str, ...]:
    unknown = [c for c in claims if c not in CLAIM_IDS]
    if unknown:
        raise ValueError(f"claims: unknown {unknown}, choose from {list(CLAIM_IDS)}")
    return tuple(c for c in CLAIM_IDS if c in claims)


def judge_claims(
    frames: Frames,
    claims: Sequence[str] = CLAIM_IDS,
    analysis: Analysis = DEFAULT_ANALYSIS,
    disturbances: bool = True,
) -> ClaimsOutput:
    """The claims table from the per-seed records of :func:`run_claims`, judged with
    ``analysis`` (method §11.1; the default: ``claims.csv``'s). No run is made."""
    claims = _claim_ids(claims)
    ref = frames.get(RunKey("fig2"))
    j = Judge(analysis, Taus.of(analysis, ref))
    rows: list[dict[str, Any]] = []
    levels: list[dict[str, Any]] = []
    per_seed: list[dict[str, Any]] = []
    sweeps: dict[str, pd.DataFrame] = {}
    scope = Scope(disturbances)
    for c in claims:
        claim = claim_of(c)
        evidence, sw = claim.evaluate(frames, j, scope)
        specs = [s for s in rows_of(c) if disturbances or not s.id.startswith("C5-")]
        subs = [build_row(spec, evidence[spec.id], analysis.cuts) for spec in specs]
        for spec in specs:
            ev = evidence[spec.id]
            if not spec.id.startswith("C5-"):
                levels.extend(level_rows(spec, ev))
            per_seed.extend(per_seed_rows(spec.id, ev.values, ev.stable))
        n_runs = int(sum(len(df) for k, df in frames.items() if claim.runs(k)))
        rows.append(summary_row(claim, subs, n_runs, analysis.cuts))
        rows.extend(subs)
        sweeps.update(sw)
    sweeps.update(gpc_fails_on_hammerstein.gpc_sweep(frames, claims))
    table = pd.DataFrame(rows, columns=COLUMNS)
    return ClaimsOutput(
        table=table,
        sweeps=sweeps,
        n_runs=sum(len(df) for df in frames.values()),
        frames=frames,
        by_level=pd.DataFrame(levels, columns=LEVEL_COLUMNS),
        per_seed=pd.DataFrame(per_seed, columns=PER_SEED_COLUMNS),
    )


def evaluate_claims(
    seeds: Iterable[int] = range(DEFAULT_SEEDS),
    workers: int = 2,
    claims: Sequence[str] = CLAIM_IDS,
    extra: Extra | None = None,
    analysis: Analysis = DEFAULT_ANALYSIS,
    disturbances: bool = True,
    results_dir: Path = RESULTS,
) -> ClaimsOutput:  # pragma: no mutate block (runs simulations; `make test` covers it)
    """Evaluate the claims C1–C7 (method §11) over noise ``seeds``.

    Parameters
    ----------
    seeds
        Noise seeds of every stochastic run (the reported table has
        :data:`DEFAULT_SEEDS`; each pass fraction's Wilson interval shows what
        that many seeds pin down). A deterministic run (no noise) is run once,
        with the first seed (:func:`experiments.claims.execute.execute`).
    workers
        Worker processes; the numbers do not depend on it.
    claims
        A subset of the claim ids (for tests); the table then has only these.
    extra
        Settings to add to each run (``key → settings``, :mod:`experiments.studies.multiverse`);
        the runs stay filed under their own key, so the evaluation is unchanged.
    analysis
        How the runs are judged (method §11.1); the default is ``claims.csv``'s.
    disturbances
        With C5, also the disturbance rows (:mod:`experiments.claims.disturbance`).
    results_dir
        Where the tuning map's ``gpc_best_vs_nlgpc.csv`` is (C2, C3's ``-map`` rows).

    Returns
    -------
    ClaimsOutput
        The table (columns :data:`COLUMNS`), the sweeps behind it and the runs' records.
    """
    frames = run_claims(seeds, workers, claims, extra, disturbances, results_dir=results_dir)
    return judge_claims(frames, claims, analysis, disturbances)
