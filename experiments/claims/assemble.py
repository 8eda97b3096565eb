"""``results/claims.csv``, assembled in one place: the judged table and each row's
robustness label.

Two commands write the file, both through this module:

- ``make figures`` / ``make results`` (:mod:`experiments.paper.reproduce`) evaluate the
  claims (:func:`claims_table`) and :func:`write_claims` the table and the sweeps behind
  it; each row's ``robust`` label comes from the ``results/multiverse.csv`` there is;
- ``make multiverse`` runs the multiverse study (which writes only its own CSV and
  figures), then ``python -m experiments.claims.assemble`` (:func:`relabel`) rewrites
  ``claims.csv``'s ``robust`` column from the new ``multiverse.csv``.

:mod:`experiments.checks.compare` re-evaluates :func:`claims_table`, the same function.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from ..app.io import RESULTS, write_csv
from .evaluate import ClaimsOutput, evaluate_claims
from .robust import apply_labels, read_multiverse

CLAIMS_CSV = "claims.csv"  # results/<this>
SWEEPS = "sweeps"  # results/<this>/<stem>.csv: the per-seed rows and sweeps behind it


def claims_table(
    seeds: Sequence[int], workers: int = 2, results_dir: Path = RESULTS
) -> tuple[pd.DataFrame, ClaimsOutput]:
    """``claims.csv``'s rows: the claims C1–C7 over ``seeds`` with the disturbance
    sub-claims, each row's ``robust`` label from ``results_dir/multiverse.csv``
    (:mod:`experiments.claims.robust`); and the :class:`ClaimsOutput` (its sweeps)."""
    out = evaluate_claims(seeds=seeds, workers=workers, results_dir=results_dir)
    return apply_labels(out.table, read_multiverse(results_dir)), out


def write_claims(table: pd.DataFrame, out: ClaimsOutput, results_dir: Path = RESULTS) -> None:
    """Write ``claims.csv`` (``table``) and one CSV per sweep of ``out``, each atomically."""
    write_csv(table, Path(results_dir) / CLAIMS_CSV)
    for stem, sweep in out.sweeps.items():
        write_csv(sweep, Path(results_dir) / SWEEPS / f"{stem}.csv")


def relabel(results_dir: Path = RESULTS) -> pd.DataFrame | None:
    """Rewrite ``claims.csv``'s ``robust`` column from ``results_dir/multiverse.csv``; the
    relabelled table (None without a ``claims.csv`` or a ``multiverse.csv``)."""
    path = Path(results_dir) / CLAIMS_CSV
    mv = read_multiverse(results_dir)
    if not path.exists() or mv is None:
        return None
    table = apply_labels(pd.read_csv(path), mv)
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
        raise SystemExit(
            f"{RESULTS / CLAIMS_CSV} or {RESULTS / 'multiverse.csv'}: missing; run make "
            "figures and make multiverse first"
        )
    print(f"{RESULTS / CLAIMS_CSV}: robust labels from results/multiverse.csv")


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
