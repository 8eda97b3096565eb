"""The claims under every reading of the paper and of the analysis: a multiverse.

For every ledger item (method §12) with an alternative reading, every row of the
claims table (method §11: C1–C7 and the rows beyond the paper, the tuning-map
re-reads and the disturbance rows) is evaluated again with that one item switched
and every other at its default. The analysis's own choices (method §11.1: the
offset threshold, the offset window, the verdict rule's cut-offs, the disturbance
floor; :data:`experiments.claims.analysis.ANALYSIS_SWITCHES`) are switches too:
they re-judge the default reading's stored per-seed records, with no new runs.

A switch is a set of config settings plus the plants and controllers it applies
to (:data:`experiments.studies.readings.SWITCHES`, with a reason per option). A run
gets a switch's settings only if its composed config holds every key, its plant
and controller are among the switch's, and the run does not set one of the keys
itself (a claim that sweeps a key, e.g. C6's Ts × dead-zone grid, keeps its
sweep). The run is then filed under its own key, so the claim code is the same;
a run the switch does not reach is the default reading's run, reused (same key,
same seeds: the same numbers), not run again. Every switch of :data:`SWITCHES`
is run, so a reading added there reaches the CSV, the robustness labels and the
report with no other edit.

    python -m experiments.studies.multiverse [--seeds N] [--workers 2]
    # writes results/multiverse.csv, figures/multiverse.{png,pdf},
    #        figures/multiverse_spec_curve.{png,pdf} (experiments.studies.multiverse_figures)

The seeds are the claims' (``results/claims_seeds.json``) unless ``--seeds`` says
otherwise; with fewer, the default reading's rows are taken from ``claims.csv`` (one
verdict per row) and the other readings' ``seeds`` column says how many they had.

``results/multiverse.csv``: one row per (reading, claims-table row) with the
verdict, ``n``, ``n_pass``, the median and q10/q90 of the row's metric,
``default`` (true for the default reading), ``applied`` (whether the switch
reached any run of that row; if not, the row repeats the default's; an analysis
choice re-judges every row) and ``seeds`` (noise seeds per stochastic run).
:func:`experiments.claims.robust.flips` says which readings change which
verdicts and :func:`experiments.claims.robust.labels` turns them into
``claims.csv``'s ``robust`` column: ``make multiverse`` then relabels
``claims.csv`` (:mod:`experiments.claims.assemble`, the one place that assembles
it); the study itself writes only its CSV and figures.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from ..app import cache
from ..app.io import FIGURES, RESULTS, write_csv
from ..claims.analysis import ANALYSIS_SWITCHES, AnalysisSwitch
from ..claims.evaluate import judge_claims, row_runs, run_claims
from ..claims.execute import execute
from ..claims.keys import RunKey, Task, Value
from ..claims.robust import flips
from .multiverse_figures import plot_grid, plot_spec_curve
from .readings import DEFAULT, SWITCHES, Switch, applies

__all__ = ["DEFAULT", "SWITCHES", "Applier", "Switch", "applies", "run_multiverse", "write"]


class Applier:
    """The ``extra`` of :func:`~experiments.claims.evaluate.evaluate_claims` for one switch.

    Records the keys it applied the switch to (``applied``).
    """

    def __init__(self, switch: Switch) -> None:
        self.switch = switch
        self.applied: set[RunKey] = set()

    def __call__(self, key: RunKey) -> tuple[tuple[str, Value], ...]:
        if not applies(self.switch, key):
            return ()
        self.applied.add(key)
        return self.switch.settings


def _rows(table: pd.DataFrame, reading: Switch | AnalysisSwitch | None, seeds: int,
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


def reusing(cache: dict[RunKey, pd.DataFrame]):  # type: ignore[no-untyped-def]
    """An executor that takes a task's records from ``cache`` (the default reading's, same
    seeds) when its key is there, and runs the others."""

    def run(tasks: Sequence[Task], workers: int) -> dict[RunKey, pd.DataFrame]:
        todo = [t for t in tasks if t.key not in cache]
        out = execute(todo, workers) if todo else {}
        return {t.key: cache[t.key] if t.key in cache else out[t.key] for t in tasks}

    return run


def run_multiverse(
    seeds: Sequence[int],
    workers: int = 2,
    switches: Sequence[Switch] = SWITCHES,
    claims: Sequence[str] | None = None,
    analysis_switches: Sequence[AnalysisSwitch] = ANALYSIS_SWITCHES,
    default_table: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """Evaluate the claims at the default and under each switch; the rows of the CSV.

    ``default_table``: the default reading's rows to write instead of this run's own (the
    committed ``claims.csv`` when the other readings run fewer seeds than it has).
    """
    kw = {} if claims is None else {"claims": tuple(claims)}
    seeds = list(seeds)
    t0 = time.perf_counter()
    frames = run_claims(seeds=seeds, workers=workers, **kw)
    base = judge_claims(frames, **kw).table
    shown = base if default_table is None else default_table
    n_default = len(seeds) if default_table is None else int(default_table.attrs.get("seeds", 0))
    rows = _rows(shown, None, n_default or len(seeds), None)
    print(f"multiverse: default: {time.perf_counter() - t0:.1f} s", flush=True)
    errors: list[str] = []
    for sw in switches:
        t0 = time.perf_counter()
        applier = Applier(sw)
        try:
            f = run_claims(seeds=seeds, workers=workers, extra=applier,
                           execute_fn=reusing(frames), **kw)  # fmt: skip
            table = judge_claims(f, **kw).table
        except Exception as e:  # a reading that cannot be run is recorded, not fatal
            print(f"multiverse: {sw.label}: {type(e).__name__}: {e}", flush=True)
            errors.append(f"{sw.label}: {type(e).__name__}: {e}")
            continue
        rows += _rows(table, sw, len(seeds), applier.applied)
        print(f"multiverse: {sw.label}: {time.perf_counter() - t0:.1f} s", flush=True)
    for asw in analysis_switches:
        table = judge_claims(frames, analysis=asw.analysis, **kw).table
        rows += _rows(table, asw, len(seeds), None)
    if errors:
        print("multiverse: readings that failed to run:\n  " + "\n  ".join(errors))
    return pd.DataFrame(rows)


def write(df: pd.DataFrame, results_dir: Path = RESULTS, figures_dir: Path = FIGURES) -> None:
    """Write the CSV and both figures."""
    results_dir.mkdir(parents=True, exist_ok=True)
    figures_dir.mkdir(parents=True, exist_ok=True)
    write_csv(df, results_dir / "multiverse.csv")  # atomic, the fixed float format
    plot_grid(df, figures_dir / "multiverse.png")
    plot_spec_curve(df, figures_dir / "multiverse_spec_curve.png")


def claims_seeds(results_dir: Path = RESULTS) -> range:
    """The seeds of ``results_dir/claims.csv`` (its record), the claims' default without one."""
    from ..claims.evaluate import DEFAULT_SEEDS
    from ..paper.reproduce import read_claims_seeds

    return read_claims_seeds(results_dir) or range(DEFAULT_SEEDS)


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m experiments.studies.multiverse [--seeds N] [--workers W]``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=None,
                   help="noise seeds per stochastic run (default: the claims')")  # fmt: skip
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--cache", type=Path, default=None, metavar="DIR",
                   help="keep each claims task's runs in DIR and give them again while code "
                   "and config are unchanged: an interrupted multiverse resumes "
                   "(experiments.app.cache; make multiverse: .cache/runs)")  # fmt: skip
    a = p.parse_args(argv)
    if a.cache is not None and a.cache.exists() and not a.cache.is_dir():
        p.error(f"--cache: {a.cache} is a file; give a directory (make multiverse: .cache/runs)")
    with cache.enabled(a.cache):
        _main(a)


def _main(a: argparse.Namespace) -> None:
    own = claims_seeds()
    if a.seeds is not None and a.seeds < 1:
        raise SystemExit(f"--seeds: must be >= 1, got {a.seeds}")
    seeds = own if a.seeds is None else range(own.start, own.start + a.seeds)
    t0 = time.perf_counter()
    default_table = None
    if len(seeds) != len(own) and (RESULTS / "claims.csv").exists():
        default_table = pd.read_csv(RESULTS / "claims.csv")
        default_table.attrs["seeds"] = len(own)
    df = run_multiverse(seeds, a.workers, default_table=default_table)
    write(df)
    print(flips(df).to_string(index=False))
    if cache.active() is not None:
        hit, miss = cache.counts()
        print(f"cache {cache.active()}: {hit} of {hit + miss} claims tasks given again")
    print(f"multiverse: {time.perf_counter() - t0:.0f} s in all")


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
