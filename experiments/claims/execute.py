"""Running the claims' tasks over seeds: one batch of the batched engine per task.

One task is a key and the seeds to run it with; the worker composes the overrides
once and sets ``seed`` on the experiment once and runs every seed of the task as one
batch (:func:`experiments.app.batch.run_experiment_batch`): member ``s`` is the
single run with ``seed=<s>`` to 1e-9 (tests/experiments/test_batch.py;
tests/experiments/test_claims.py checks a task's batched records against its
single-run records). Every run is seeded, so the numbers do not depend on ``workers``.

**Deterministic runs once** (method §11). A configuration whose outcome cannot
depend on the seed (:func:`~experiments.claims.records.is_deterministic`: no
equation noise, no measurement noise; nothing else in a run draws from the
seed's Generator) is run with the first seed only and counts as one run
(``n = 1``), whatever seeds its task names: :func:`run_task` applies the rule to
the configuration it composes, so a ledger reading that adds noise to a
noise-free run (A18) gets every seed, and one that removes it gets one.

**Extra settings** (:func:`with_extra`). The multiverse (:mod:`experiments.studies.multiverse`)
re-evaluates every claim with one ledger reading switched. The claim code finds its runs by
:class:`RunKey` (``frames[RunKey("fig1")]``), so the switched runs must come back under the
unswitched keys: :func:`with_extra` wraps the executor to do that. A configuration that two
keys share after the switch is run once and filed under both.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import pandas as pd

from ..app import cache
from ..app.batch import member_row, run_experiment_batch
from ..app.build import build
from ..app.compose import compose_config
from ..app.entry import worker_pool
from ..app.progress import progress
from ..app.settings import with_seed
from .keys import RunKey, Task, Value
from .plan import PERSIST_GROUP
from .records import config_fields, is_deterministic, run_record


def run_task(task: Task) -> list[dict[str, Any]]:
    """Worker: build the key's experiment once, run all its seeds as one batch (seed order).

    A deterministic configuration (:func:`experiments.claims.records.is_deterministic`)
    runs the first seed only: one run stands for every seed.
    """
    overrides = list(task.key.overrides())
    cfg = with_seed(compose_config(overrides), task.seeds[0])  # the labels' (rows: their own)
    exp = build(cfg)
    seeds = task.seeds[:1] if is_deterministic(cfg) else task.seeds
    res = run_experiment_batch(exp, seeds)
    fields = config_fields(cfg, exp)  # the same for every seed
    out = []
    for i, s in enumerate(seeds):
        result = res.member(i)
        row = member_row(exp, result)
        row["seed"] = int(s)
        out.append(_record(task, overrides, cfg, result, row, fields))
    return out


def _record(
    task: Task,
    overrides: Sequence[str],
    cfg: Any,
    result: Any,
    row: dict[str, Any],
    fields: Any = None,
) -> dict[str, Any]:
    rec: dict[str, Any] = {"key": str(task.key), "overrides": " ".join(overrides)}
    rec.update(run_record(cfg, result, row, fields))
    return rec


TASK = "claims-task"  # the cache's kind of a task's records


def _cache_parts(task: Task) -> list[Any]:
    """What a task's records depend on besides the code: its key, overrides and seeds."""
    return [str(task.key), list(task.key.overrides()), [int(s) for s in task.seeds]]


def execute(tasks: Sequence[Task], workers: int) -> dict[RunKey, pd.DataFrame]:
    """Run every task; the records of each key in seed order, whatever ``workers`` is.

    A deterministic task runs its first seed only (:func:`run_task`).
    """
    if workers < 1:
        raise ValueError(f"workers: must be >= 1, got {workers}")
    if not tasks:
        return {}
    # A task this code ran before gives its records again when the cache is on (make
    # figures; experiments.app.cache); the others run.
    results: list[list[dict[str, Any]]] = [cache.load(TASK, _cache_parts(t)) for t in tasks]
    # Longest tasks (most seeds) first, so that the workers finish together; the records
    # go back to the tasks' own order, so nothing downstream sees the schedule.
    todo = [i for i in range(len(tasks)) if cache.is_missing(results[i])]
    order = sorted(todo, key=lambda i: -len(tasks[i].seeds))

    def keep(i: int, recs: list[dict[str, Any]]) -> None:
        results[i] = recs
        cache.store(TASK, _cache_parts(tasks[i]), recs)  # as it arrives: Ctrl-C keeps it

    if workers == 1:
        for i in order:
            keep(i, run_task(tasks[i]))
    else:
        with worker_pool(workers) as pool:
            done = progress(
                pool.map(run_task, [tasks[i] for i in order]),
                total=len(order),
                desc="claims: configs run",
            )
            for i, recs in zip(order, done, strict=True):
                keep(i, recs)
    return {t.key: pd.DataFrame(recs) for t, recs in zip(tasks, results, strict=True)}


# --- Extra settings (the multiverse's readings), filed under the tasks' own keys ---------------

Extra = Callable[[RunKey], tuple[tuple[str, Value], ...]]
# Settings a group's runs keep whatever the reading: the persistence runs (C2e-persists …,
# experiments.claims.plan.PERSIST_GROUP) test an offset at the end of long segments, so a
# reading of the schedule (A2's period) does not shorten them.
KEPT: dict[str, tuple[str, ...]] = {PERSIST_GROUP: ("period", "samples")}


def extra_for(key: RunKey, extra: Extra) -> tuple[tuple[str, Value], ...]:
    """``extra(key)`` without the settings :data:`KEPT` keeps for ``key``'s group."""
    kept = KEPT.get(key.group, ())
    return tuple((k, v) for k, v in extra(key) if k not in kept)


Executor = Callable[[Sequence[Task], int], dict[RunKey, pd.DataFrame]]


def with_extra(execute: Executor, extra: Extra | None) -> Executor:
    """``execute`` with ``extra(key)``'s settings added to every task's key (``None``: as is)."""
    if extra is None:
        return execute

    def run(tasks: Sequence[Task], workers: int) -> dict[RunKey, pd.DataFrame]:
        moved = [Task(t.key.with_(*extra_for(t.key, extra)), t.seeds) for t in tasks]
        # A switch can make two runs one configuration (C6's dead-zone-0 run and the default
        # switched to dead zone 0): run it once. With different seeds, in separate rounds.
        todo, done = list(dict.fromkeys(moved)), {}
        while todo:
            keys: set[RunKey] = set()
            now = [t for t in todo if t.key not in keys and not keys.add(t.key)]
            out = execute(now, workers)
            done.update({t: out[t.key] for t in now})
            todo = [t for t in todo if t not in done]
        return {t.key: done[m] for t, m in zip(tasks, moved, strict=True)}

    return run
