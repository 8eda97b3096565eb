"""``results/claims.csv``, assembled in one place: the judged table, each row's
robustness label and its headline verdict (under the text's primary readings).

Two commands write the file, both through this module:

- ``make figures`` / ``make results`` (:mod:`experiments.paper.reproduce`) evaluate the
  claims (:func:`claims_table`) and :func:`write_claims` the table and the sweeps behind
  it; each row's ``robust`` label comes from the ``results/multiverse.csv`` there is;
- ``make multiverse`` runs the multiverse study (which writes only its own CSV and
  figures), then ``python -m experiments.claims.assemble`` (:func:`relabel`) rewrites
  ``claims.csv``'s ``robust``, ``headline`` and ``headline_reason`` columns from the new
  ``multiverse.csv`` (:mod:`experiments.claims.robust`, :mod:`experiments.claims.headline`).

:mod:`experiments.checks.compare` re-evaluates :func:`claims_table`, the same function.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from ..app.entry import ConfigError
from ..app.io import RESULTS, write_csv, write_text
from .evaluate import ClaimsOutput, evaluate_claims
from .headline import apply_headlines
from .robust import apply_labels, read_multiverse

CLAIMS_CSV = "claims.csv"  # results/<this>
BY_LEVEL_CSV = "claims_by_level.csv"  # results/<this>: each offset/IAE row by setpoint level
PER_SEED_CSV = "claims_per_seed.csv"  # results/<this>: each row's statistic per run
CLAIMS_SEEDS = "claims_seeds.json"  # results/<this>: the seeds of claims.csv
SWEEPS = "sweeps"  # results/<this>/<stem>.csv: the per-seed rows and sweeps behind it


def write_claims_seeds(seeds: Sequence[int], results_dir: Path = RESULTS) -> None:
    """``results/claims_seeds.json``: the seeds ``claims.csv`` was evaluated over."""
    s = [int(v) for v in seeds]
    if not s or s != list(range(s[0], s[0] + len(s))):
        raise ValueError(f"seeds: must be one or more consecutive integers, got {s[:5]}")
    text = json.dumps({"first": s[0], "n_seeds": len(s)}, indent=2) + "\n"
    write_text(text, Path(results_dir) / CLAIMS_SEEDS)


def read_claims_seeds(results_dir: Path = RESULTS) -> range | None:
    """The seeds recorded by :func:`write_claims_seeds`, None if there is no record."""
    path = Path(results_dir) / CLAIMS_SEEDS
    if not path.exists():
        return None
    d = json.loads(path.read_text())
    return range(int(d["first"]), int(d["first"]) + int(d["n_seeds"]))


def claims_table(
    seeds: Sequence[int], workers: int = 2, results_dir: Path = RESULTS
) -> tuple[pd.DataFrame, ClaimsOutput]:
    """``claims.csv``'s rows: the claims C1–C7 over ``seeds`` with the disturbance
    sub-claims, each row's ``robust`` label from ``results_dir/multiverse.csv``
    (:mod:`experiments.claims.robust`); and the :class:`ClaimsOutput` (its sweeps)."""
    out = evaluate_claims(seeds=seeds, workers=workers, results_dir=results_dir)
    return label(out.table, read_multiverse(results_dir)), out


def label(table: pd.DataFrame, mv: pd.DataFrame | None) -> pd.DataFrame:
    """``table`` with the columns the multiverse ``mv`` gives: ``robust`` (its flips),
    ``headline`` and ``headline_reason`` (its verdict under the primary readings)."""
    return apply_headlines(apply_labels(table, mv), mv)


def write_claims(table: pd.DataFrame, out: ClaimsOutput, results_dir: Path = RESULTS) -> None:
    """Write ``claims.csv`` (``table``), ``claims_by_level.csv``, ``claims_per_seed.csv``
    (each row's statistic per run, what the claim figures draw) and one CSV per sweep of
    ``out``, each atomically."""
    write_csv(table, Path(results_dir) / CLAIMS_CSV)
    write_csv(out.by_level, Path(results_dir) / BY_LEVEL_CSV)
    if out.per_seed is not None:
        write_csv(out.per_seed, Path(results_dir) / PER_SEED_CSV)
    for stem, sweep in out.sweeps.items():
        write_csv(sweep, Path(results_dir) / SWEEPS / f"{stem}.csv")


def relabel(results_dir: Path = RESULTS) -> pd.DataFrame | None:
    """Rewrite ``claims.csv``'s ``robust`` and headline columns from
    ``results_dir/multiverse.csv``; the relabelled table (None without a ``claims.csv``
    or a ``multiverse.csv``)."""
    path = Path(results_dir) / CLAIMS_CSV
    mv = read_multiverse(results_dir)
    if not path.exists() or mv is None:
        return None
    table = label(pd.read_csv(path), mv)
    write_csv(table, path)
    return table


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m experiments.claims.assemble``: relabel ``results/claims.csv``."""
    import argparse

    p = argparse.ArgumentParser(
        description="relabel results/claims.csv's robust column from results/multiverse.csv"
    )
    p.parse_args(argv)
    table = relabel()
    if table is None:
        raise ConfigError(
            f"{RESULTS / CLAIMS_CSV} or {RESULTS / 'multiverse.csv'}: missing; run make "
            "figures and make multiverse first"
        )
    print(f"{RESULTS / CLAIMS_CSV}: robust labels and headlines from results/multiverse.csv")


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
