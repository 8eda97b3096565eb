"""Regression: re-run the paper experiments and the claims, compare with the committed results.

    python -m experiments.checks.compare [--reference results/metrics.csv]
        [--claims results/claims.csv] [--no-claims]

Prints a table of every value that moved (old, new, difference) and exits 1 when
one moved beyond tolerance. Both files are validated before anything is re-run
(:func:`experiments.app.csvfile.read_csv`): an empty, garbage, truncated or
column-missing file is one line naming it and exit status 2. The comparison and its
tolerances are :func:`experiments.checks.diff.compare`'s, the one of every regression
check: the runs are seeded, so a change beyond them is a change of behaviour, reviewed as
a diff of results/ after ``make results``.

``claims.csv`` is re-evaluated over the seeds recorded beside it
(``results/claims_seeds.json``, written by ``experiments.paper.reproduce``; the
default 200 without a record) and compared keyed by ``claim``, its free text
(:data:`TEXT_COLUMNS`) by :func:`~experiments.checks.diff.text_close`. The same
re-evaluation gives each row's statistic per run, compared with
``results/claims_per_seed.csv`` keyed by ``claim, run``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from io import StringIO
from pathlib import Path

import pandas as pd

from ..app.csvfile import read_csv
from ..app.entry import parse_command
from ..app.io import FLOAT_FORMAT, RESULTS
from ..app.rules import check_claims
from ..claims.assemble import PER_SEED_CSV, claims_table
from ..paper.reproduce import run_paper
from .diff import (
    ATOL,
    RTOL,
    TEXT_RTOL,
    compare,
    compare_csv,
    keyed,
    n_compared,
    shown,
    summary,
    text_close,
)
from .diff import KEY as ROW_KEY
from .products import claims_seeds

KEY = "name"
CLAIMS_KEY = "claim"
TEXT_COLUMNS = ("statement", "metric", "threshold", "reason")  # claims.csv's free text
METRICS_COLUMNS = (KEY, "controller", "plant", "iae", "status")  # the least a metrics.csv has
CLAIMS_COLUMNS = (CLAIMS_KEY, "kind", "verdict", "n", "n_pass")  # the least a claims.csv has

__all__ = ["ATOL", "RTOL", "TEXT_RTOL", "compare", "compare_claims", "main", "text_close"]


def compare_claims(reference: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """:func:`compare` for claims.csv: keyed by claim, its free text by :func:`text_close`."""
    return compare(reference, new, key=CLAIMS_KEY, text_columns=TEXT_COLUMNS)


def _round_trip(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` through CSV, so both sides have the same precision and types."""
    buf = StringIO()
    df.to_csv(buf, index=False, float_format=FLOAT_FORMAT)
    return pd.read_csv(StringIO(buf.getvalue()))


def _report(table: pd.DataFrame, what: str, line: str) -> int:
    """Print the diff table and its summary line; 1 if a value moved beyond tolerance."""
    if not table.empty:
        with pd.option_context("display.width", 200, "display.max_rows", 500):
            print(table.to_string(index=False))
    print(f"{what} regression: {line}")
    return 1 if table["beyond"].any() else 0


def _compare_per_seed(path: Path, new: pd.DataFrame | None) -> int:
    """Compare the claims' per-run statistics with the committed ``claims_per_seed.csv``
    (keyed by ``claim, run``); 1 if it is missing or a value moved beyond tolerance."""
    if new is None:
        return 0
    if not path.exists():
        print(f"no reference {path}: run `make results` and commit it", file=sys.stderr)
        return 1
    keys = ("claim", "run")
    ref, fresh = read_csv(path, (*keys, "value", "stable")), _round_trip(new)
    table = compare_csv(ref, fresh, keys)
    n = n_compared(keyed(ref, keys), keyed(fresh, keys), ROW_KEY)
    return _report(table, "claims per seed", summary(table, shown(path), n))


def _options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--reference", type=Path, default=RESULTS / "metrics.csv")
    p.add_argument("--claims", type=Path, default=RESULTS / "claims.csv")
    p.add_argument("--no-claims", action="store_true", help="compare the metrics only")


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 if every value matches, 1 if one moved beyond tolerance."""
    args = parse_command(__doc__, argv, options=_options)
    refs = [args.reference] + ([] if args.no_claims else [args.claims])
    for ref in refs:
        if not ref.exists():
            print(f"no reference {ref}: run `make results` and commit it", file=sys.stderr)
            return 1
    reference = read_csv(args.reference, METRICS_COLUMNS)  # both before any re-run
    ref_claims = None if args.no_claims else read_csv(args.claims, CLAIMS_COLUMNS)
    if not args.no_claims:  # its counts against its rows, before any re-run
        check_claims(args.claims, args.claims.parent / PER_SEED_CSV)
    seeds = None if args.no_claims else claims_seeds(args.claims.parent)
    new = _round_trip(run_paper()[0])
    table = compare(reference, new)
    status = _report(
        table, "metrics", summary(table, shown(args.reference), n_compared(reference, new, KEY))
    )
    if ref_claims is not None:
        new_table, out = claims_table(seeds)
        new_claims = _round_trip(new_table)
        table = compare_claims(ref_claims, new_claims)
        n_values = n_compared(ref_claims, new_claims, CLAIMS_KEY)
        status |= _report(table, "claims", summary(table, shown(args.claims), n_values))
        status |= _compare_per_seed(args.claims.parent / PER_SEED_CSV, out.per_seed)
    return status


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
