"""Run the claims' tasks with extra settings, filing the results under the tasks' own keys.

The multiverse (:mod:`experiments.studies.multiverse`) re-evaluates every claim with one
ledger reading switched. The claim code finds its runs by :class:`RunKey`
(``frames[RunKey("fig1")]``), so the switched runs must come back under the
unswitched keys: :func:`with_extra` wraps the executor to do that. A configuration
that two keys share after the switch is run once and filed under both.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import pandas as pd

from .keys import RunKey, Task, Value
from .plan import PERSIST_GROUP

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
