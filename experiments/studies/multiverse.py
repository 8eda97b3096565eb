"""The claims under every reading of the paper and of the analysis: a multiverse.

For every ledger item (method §12) with an alternative reading, every row of the
claims table (method §11: C1–C7 and the rows beyond the paper, the tuning-map
re-reads and the disturbance rows) is evaluated again with that one item switched
and every other at its default. The analysis's own choices (method §11.1: the
offset threshold, the offset window, the verdict rule's cut-offs, the disturbance
floor; :data:`experiments.claims.analysis.ANALYSIS_SWITCHES`) are switches too:
they re-judge the default reading's stored per-seed records, with no new runs.

The switches are :data:`experiments.studies.readings.SWITCHES`. A run gets a switch's
settings only where :func:`~experiments.studies.readings.applies` (a claim that sweeps a
key, e.g. C6's Ts × dead-zone grid, keeps its sweep) and is then filed under its own key,
so the claim code is the same; a run the switch does not reach is the default reading's
run, reused (same key, same seeds: the same numbers), not run again.

    python -m experiments.studies.multiverse [--seeds N] [--workers 2] [--readings ID,...]
    # writes results/multiverse.csv, figures/multiverse.{png,pdf},
    #        figures/multiverse_spec_curve.{png,pdf} (experiments.studies.multiverse_figures)

The seeds are the claims' (``results/claims_seeds.json``) unless ``--seeds`` says
otherwise; with fewer, the default reading's rows are taken from ``claims.csv`` (one
verdict per row) and the other readings' ``seeds`` column says how many they had.

``results/multiverse.csv`` (its columns: docs/data.md, section (p)) has one row per
(reading, claims-table row). :func:`experiments.claims.robust.flips` says which readings
change which verdicts and :func:`experiments.claims.robust.labels` turns them into
``claims.csv``'s ``robust`` column: ``make multiverse`` then relabels ``claims.csv``
(:mod:`experiments.claims.assemble`); the study itself writes only its CSV and figures.

The joint primary readings (:data:`~experiments.studies.readings.JOINT_READINGS`,
``ledger`` = ``joint``, ``option`` = ``P1[A1 default; A4 future_x=zero; …]``) come after
the analysis choices: every entry at a primary value at once, the claims' headline
(:mod:`experiments.claims.headline`). They are not readings of one entry, so they take no
part in the ``robust`` label or the figures. A (run, settings) unit two joint readings
share is run once (a memo across them; the runs a joint reading does not reach are the
default's). ``--readings P1,P2`` (or ``A1 noise_var=1e-4``, a reading's label) runs only
those readings and splices their rows into the committed ``results/multiverse.csv`` in
the study's order (:func:`splice`), every other row as it is.
"""

from __future__ import annotations

import argparse
import functools
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from ..app import cache
from ..app.entry import ConfigError, command, parse_command
from ..app.io import FIGURES, RESULTS, write_csv
from ..app.progress import progress
from ..claims.analysis import ANALYSIS_SWITCHES, AnalysisSwitch
from ..claims.assemble import read_claims_seeds
from ..claims.evaluate import DEFAULT_SEEDS, judge_claims, row_runs, run_claims
from ..claims.execute import execute
from ..claims.keys import RunKey, Task, Value
from ..claims.robust import flips
from .multiverse_figures import plot_grid, plot_spec_curve
from .readings import (
    DEFAULT,
    JOINT,
    JOINT_READINGS,
    SWITCHES,
    JointReading,
    Switch,
    applies,
    joint_settings,
)

Reading = Switch | AnalysisSwitch | JointReading


class Applier:
    """The ``extra`` of :func:`~experiments.claims.evaluate.evaluate_claims` for one reading:
    ``settings(key)`` (a switch's where it applies, a joint reading's
    :func:`~experiments.studies.readings.joint_settings`); records the keys it gave any
    setting (``applied``)."""

    def __init__(self, settings: Callable[[RunKey], tuple[tuple[str, Value], ...]]) -> None:
        self.settings = settings
        self.applied: set[RunKey] = set()

    def __call__(self, key: RunKey) -> tuple[tuple[str, Value], ...]:
        out = self.settings(key)
        if out:
            self.applied.add(key)
        return out


def _switched(sw: Switch, key: RunKey) -> tuple[tuple[str, Value], ...]:
    """A switch's settings for the run ``key``: all of them where it applies, else none."""
    return sw.settings if applies(sw, key) else ()


def _rows(table: pd.DataFrame, reading: Reading | None, seeds: int,
          applied: set[RunKey] | None) -> list[dict[str, object]]:  # fmt: skip
    """The CSV rows of one reading's claims table."""
    out = []
    for r in table.itertuples(index=False):
        if reading is None or isinstance(reading, AnalysisSwitch):
            hit = reading is not None  # an analysis choice re-judges every row
        else:
            hit = any(row_runs(r.claim)(k) for k in applied or ())
        out.append(
            {
                "ledger": reading.ledger if reading else DEFAULT,
                "option": reading.option if reading else DEFAULT,
                "claim": r.claim,
                "kind": r.kind,
                "counted": bool(r.counted),
                "verdict": r.verdict,
                "n": int(r.n),
                "n_pass": int(r.n_pass),
                "median": r.median,
                "q10": r.q10,
                "q90": r.q90,
                "default": reading is None,
                "applied": hit,
                "seeds": seeds,
            }
        )
    return out


def memo(cache: dict[RunKey, pd.DataFrame], done: dict[Task, pd.DataFrame],
         counts: dict[str, int]):  # type: ignore[no-untyped-def]  # fmt: skip
    """An executor that takes a task's records from ``cache`` (the default reading's, same
    seeds) when its key is there, or from ``done`` when run before (shared by the joint
    readings: same key, same seeds), and runs the others; ``counts`` tallies
    ``run``/``reused``."""

    def run(tasks: Sequence[Task], workers: int) -> dict[RunKey, pd.DataFrame]:
        todo = [t for t in tasks if t.key not in cache and t not in done]
        counts["run"] = counts.get("run", 0) + len(todo)
        counts["reused"] = counts.get("reused", 0) + len(tasks) - len(todo)
        out = execute(todo, workers) if todo else {}
        done.update({t: out[t.key] for t in todo})
        return {t.key: cache[t.key] if t.key in cache else done[t] for t in tasks}

    return run


def order(
    switches: Sequence[Switch] = SWITCHES,
    analysis_switches: Sequence[AnalysisSwitch] = ANALYSIS_SWITCHES,
    joints: Sequence[JointReading] = JOINT_READINGS,
) -> list[tuple[str, str]]:
    """The readings' ``(ledger, option)`` in the CSV's order: the default, the switches,
    the analysis choices, the joint readings."""
    return [
        (DEFAULT, DEFAULT),
        *((r.ledger, r.option) for r in (*switches, *analysis_switches, *joints)),
    ]


def select(ids: Sequence[str], switches: Sequence[Switch] = SWITCHES,
           analysis_switches: Sequence[AnalysisSwitch] = ANALYSIS_SWITCHES,
           joints: Sequence[JointReading] = JOINT_READINGS) -> list[Reading]:  # fmt: skip
    """The readings named by ``ids`` (a joint reading's name ``P3``, ``joint`` for all of
    them, or a reading's label ``A1 noise_var=1e-4``); ``ValueError`` naming an unknown one."""
    every: list[Reading] = [*switches, *analysis_switches, *joints]
    out: list[Reading] = []
    for i in ids:
        i = i.strip()
        hit = [r for r in every if r.label == i or (isinstance(r, JointReading)
               and (r.name == i or i == JOINT))]  # fmt: skip
        if not hit:
            names = [j.name for j in joints] + [JOINT] + [r.label for r in (*switches,
                     *analysis_switches)]  # fmt: skip
            raise ValueError(f"--readings: unknown {i!r}; choose from {names}")
        out += [r for r in hit if r not in out]
    return out


def splice(
    old: pd.DataFrame, new: pd.DataFrame, readings: Sequence[tuple[str, str]]
) -> pd.DataFrame:
    """``old`` with the readings of ``new`` put in (replacing ``old``'s rows of them), every
    reading in the order ``readings`` (:func:`order`); ``old``'s other rows as they are.

    A reading of ``new`` that ``readings`` does not name is a ``ValueError``; a reading of
    ``old`` not in ``readings`` (one the code no longer has) is dropped.
    """
    rank = {r: i for i, r in enumerate(readings)}
    got = list(dict.fromkeys(zip(new["ledger"], new["option"], strict=True)))
    bad = [r for r in got if r not in rank]
    if bad:
        raise ValueError(f"splice: readings {bad} are not the study's")
    keys_old = pd.Series(list(zip(old["ledger"], old["option"], strict=True)), index=old.index)
    kept = old[~keys_old.isin(got) & keys_old.isin(list(rank))]
    both = pd.concat([kept, new[list(old.columns)]], ignore_index=True)
    pos = [rank[r] for r in zip(both["ledger"], both["option"], strict=True)]
    both["_rank"] = pos
    both["_row"] = range(len(both))
    return (
        both.sort_values(["_rank", "_row"], kind="stable")
        .drop(columns=["_rank", "_row"])
        .reset_index(drop=True)
    )


def run_multiverse(
    seeds: Sequence[int],
    workers: int = 2,
    switches: Sequence[Switch] = SWITCHES,
    claims: Sequence[str] | None = None,
    analysis_switches: Sequence[AnalysisSwitch] = ANALYSIS_SWITCHES,
    default_table: pd.DataFrame | None = None,
    joints: Sequence[JointReading] = JOINT_READINGS,
    with_default: bool = True,
) -> pd.DataFrame:
    """Evaluate the claims at the default, under each switch, each analysis choice and
    each joint reading; the rows of the CSV.

    ``default_table``: the default reading's rows to write instead of this run's own (the
    committed ``claims.csv`` when the other readings run fewer seeds than it has).
    ``with_default=False`` leaves the default reading's rows out (``--readings``: its
    runs are still made, the others reuse them).
    """
    kw = {} if claims is None else {"claims": tuple(claims)}
    seeds = list(seeds)
    t0 = time.perf_counter()
    frames = run_claims(seeds=seeds, workers=workers, **kw)
    base = judge_claims(frames, **kw).table
    shown = base if default_table is None else default_table
    n_default = len(seeds) if default_table is None else int(default_table.attrs.get("seeds", 0))
    rows = _rows(shown, None, n_default or len(seeds), None) if with_default else []
    print(f"multiverse: default: {time.perf_counter() - t0:.1f} s", flush=True)
    errors: list[str] = []
    done: dict[Task, pd.DataFrame] = {}
    counts: dict[str, int] = {}

    def reading_rows(r: Switch | JointReading, name: str, settings: Any, run: Any) -> None:
        """One switch's or joint reading's rows, its runs made by the executor ``run``."""
        t0 = time.perf_counter()
        applier = Applier(settings)
        try:
            f = run_claims(seeds=seeds, workers=workers, extra=applier, execute_fn=run, **kw)
            table = judge_claims(f, **kw).table
        except Exception as e:  # a reading that cannot be run is recorded, not fatal
            print(f"multiverse: {name}: {type(e).__name__}: {e}", flush=True)
            errors.append(f"{name}: {type(e).__name__}: {e}")
            return
        rows.extend(_rows(table, r, len(seeds), applier.applied))
        print(f"multiverse: {name}: {time.perf_counter() - t0:.1f} s", flush=True)

    for sw in progress(list(switches), desc="multiverse: readings"):
        reading_rows(sw, sw.label, functools.partial(_switched, sw), memo(frames, {}, {}))
    for asw in analysis_switches:
        table = judge_claims(frames, analysis=asw.analysis, **kw).table
        rows += _rows(table, asw, len(seeds), None)
    for jr in joints:
        reading_rows(jr, jr.name, functools.partial(joint_settings, jr), memo(frames, done, counts))
    if joints:
        print(f"multiverse: joint readings: {counts.get('run', 0)} tasks run, "
              f"{counts.get('reused', 0)} given again", flush=True)  # fmt: skip
    if errors:
        print("multiverse: readings that failed to run:\n  " + "\n  ".join(errors))
    return pd.DataFrame(rows)


def write(df: pd.DataFrame, results_dir: Path = RESULTS, figures_dir: Path = FIGURES) -> None:
    """Write the CSV and both figures."""
    results_dir.mkdir(parents=True, exist_ok=True)
    figures_dir.mkdir(parents=True, exist_ok=True)
    write_csv(df, results_dir / "multiverse.csv")  # atomic, the fixed float format
    one = df[df["ledger"] != JOINT]  # the figures show one entry at a time
    plot_grid(one, figures_dir / "multiverse.png")
    plot_spec_curve(one, figures_dir / "multiverse_spec_curve.png")


CACHE_HELP = (
    "keep each claims task's runs in DIR and give them again while code and config are "
    "unchanged: an interrupted multiverse resumes (experiments.app.cache; make multiverse: "
    ".cache/runs)"
)


def _options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seeds", type=int, default=None,
                   help="noise seeds per stochastic run (default: the claims')")  # fmt: skip
    p.add_argument("--readings", default=None, metavar="ID[,ID...]",
                   help="run only these readings (P1 … of the joint readings, 'joint' for "
                   "all of them, or a label such as 'A1 noise_var=1e-4') and splice their "
                   "rows into results/multiverse.csv, the other rows as they are")  # fmt: skip


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m experiments.studies.multiverse [--seeds N] [--workers W]``."""
    a = parse_command(__doc__, argv, workers=2, options=_options, cache=CACHE_HELP)
    own = read_claims_seeds(RESULTS) or range(DEFAULT_SEEDS)  # the claims' seeds
    if a.seeds is not None and a.seeds < 1:
        raise ConfigError(f"--seeds: must be >= 1, got {a.seeds}")
    seeds = own if a.seeds is None else range(own.start, own.start + a.seeds)
    t0 = time.perf_counter()
    default_table = None
    if len(seeds) != len(own) and (RESULTS / "claims.csv").exists():
        default_table = pd.read_csv(RESULTS / "claims.csv")
        default_table.attrs["seeds"] = len(own)
    with cache.enabled(a.cache):
        if a.readings is None:
            df = run_multiverse(seeds, a.workers, default_table=default_table)
        else:
            df = _run_some(a.readings, seeds, a.workers)
        write(df)
        print(flips(df).to_string(index=False))
        if cache.active() is not None:
            hit, miss = cache.counts()
            print(f"cache {cache.active()}: {hit} of {hit + miss} claims tasks given again")
    print(f"multiverse: {time.perf_counter() - t0:.0f} s in all")


def _run_some(ids: str, seeds: Sequence[int], workers: int) -> pd.DataFrame:
    """``--readings``: the named readings run and spliced into the committed CSV."""
    try:
        chosen = select(ids.split(","))
    except ValueError as e:
        raise ConfigError(str(e)) from None
    path = RESULTS / "multiverse.csv"
    if not path.exists():
        raise ConfigError(f"--readings: {path} does not exist; run the whole multiverse first")
    old = pd.read_csv(path)
    others = set(old.loc[old["ledger"] != DEFAULT, "seeds"].unique())
    if others and others != {len(seeds)}:
        raise ConfigError(f"--readings: {path} has {sorted(others)} seeds per reading, this run "
                         f"{len(seeds)}; give --seeds to match")  # fmt: skip
    new = run_multiverse(
        seeds, workers,
        switches=[r for r in chosen if isinstance(r, Switch)],
        analysis_switches=[r for r in chosen if isinstance(r, AnalysisSwitch)],
        joints=[r for r in chosen if isinstance(r, JointReading)],
        with_default=False,
    )  # fmt: skip
    return splice(old, new, order())


if __name__ == "__main__":
    command(main)
