"""Regression: re-run the paper experiments and the claims, compare with the committed results.

    python -m experiments.checks.compare [--reference results/metrics.csv]
        [--claims results/claims.csv] [--no-claims]

Prints a table of every value that moved (old, new, difference) and exits 1 when
one moved beyond tolerance. The runs are deterministic (seeded Generators), so
the tolerance only absorbs floating-point differences between machines and
library builds: relative 1e-6 plus absolute 1e-9. A change larger than that is a
change of behaviour and is reviewed as a diff of results/ after ``make results``.

``claims.csv`` is re-evaluated over the seeds recorded beside it
(``results/claims_seeds.json``, written by ``experiments.paper.reproduce``; the
default 200 without a record) and compared the same way, keyed by ``claim``: numbers to the same
tolerance; verdicts, counts and the other labels exactly; in the free text
(reasons, statements, thresholds) the words exactly and each number written
there to the resolution it was printed with (3 significant digits).
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..app.io import ATOL, RESULTS, RTOL  # the tolerance write_csv keeps a file within
from ..claims.assemble import claims_table
from ..paper.reproduce import DEFAULT_SEEDS, read_claims_seeds, run_paper

KEY = "name"
CLAIMS_KEY = "claim"
TEXT_COLUMNS = ("statement", "metric", "threshold", "reason")  # claims.csv's free text
TEXT_RTOL = 5e-3  # half a unit of the 3rd significant digit, as the numbers are printed
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?inf")


def compare(
    reference: pd.DataFrame,
    new: pd.DataFrame,
    key: str = KEY,
    text_columns: Sequence[str] = (),
) -> pd.DataFrame:
    """Every (row, column) that differs: columns name, metric, old, new, diff, beyond.

    ``key`` names the rows (``name`` for metrics.csv, ``claim`` for claims.csv);
    ``text_columns`` are compared by :func:`text_close`.
    """
    rows = []
    ref = reference.set_index(key)
    cur = new.set_index(key)
    for name in sorted(set(ref.index) | set(cur.index)):
        if name not in ref.index or name not in cur.index:
            rows.append(
                dict(
                    name=name,
                    metric="(row)",
                    old="present" if name in ref.index else "-",
                    new="present" if name in cur.index else "-",
                    diff="",
                    beyond=True,
                )
            )
            continue
        for col in sorted(set(ref.columns) | set(cur.columns)):
            a = ref.at[name, col] if col in ref.columns else None
            b = cur.at[name, col] if col in cur.columns else None
            if _same(a, b):
                continue
            beyond = not (text_close(a, b) if col in text_columns else _close(a, b))
            diff = (float(b) - float(a)) if _numeric(a) and _numeric(b) else ""
            rows.append(dict(name=name, metric=col, old=a, new=b, diff=diff, beyond=beyond))
    return pd.DataFrame(rows, columns=["name", "metric", "old", "new", "diff", "beyond"])


def _numeric(v: object) -> bool:
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)


def _same(a: object, b: object) -> bool:
    if _numeric(a) and _numeric(b):
        fa, fb = float(a), float(b)  # type: ignore[arg-type]
        return fa == fb or (np.isnan(fa) and np.isnan(fb))
    if pd.isna(a) and pd.isna(b):  # type: ignore[arg-type]
        return True
    return str(a) == str(b)


def _close(a: object, b: object) -> bool:
    if _numeric(a) and _numeric(b):
        fa, fb = float(a), float(b)  # type: ignore[arg-type]
        if np.isnan(fa) or np.isnan(fb) or np.isinf(fa) or np.isinf(fb):
            return fa == fb or (np.isnan(fa) and np.isnan(fb))
        return abs(fa - fb) <= ATOL + RTOL * abs(fa)
    return _same(a, b)


def text_close(a: object, b: object) -> bool:
    """Two texts equal but for the numbers written in them, each within :data:`TEXT_RTOL`."""
    sa, sb = str(a), str(b)
    if _NUMBER.sub("#", sa) != _NUMBER.sub("#", sb):
        return False
    for x, y in zip(_NUMBER.findall(sa), _NUMBER.findall(sb), strict=True):
        fx, fy = float(x), float(y)
        if fx != fy and (np.isinf(fx) or not abs(fx - fy) <= ATOL + TEXT_RTOL * abs(fx)):
            return False
    return True


def _round_trip(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` through CSV, so both sides have the same precision and types."""
    from io import StringIO

    from ..app.io import FLOAT_FORMAT

    buf = StringIO()
    df.to_csv(buf, index=False, float_format=FLOAT_FORMAT)
    return pd.read_csv(StringIO(buf.getvalue()))


def _report(table: pd.DataFrame, what: str, n_values: int, name: str) -> int:
    """Print the diff table and a summary line; 1 if a value moved beyond tolerance."""
    if table.empty:
        print(f"{what} regression: {n_values} values match {name} (rtol {RTOL:g}, atol {ATOL:g})")
        return 0
    with pd.option_context("display.width", 200, "display.max_rows", 500):
        print(table.to_string(index=False))
    bad = int(table["beyond"].sum())
    print(
        f"{what} regression: {len(table)} of {n_values} values moved, {bad} beyond tolerance "
        f"(rtol {RTOL:g}, atol {ATOL:g})"
    )
    return 1 if bad else 0


def compare_claims(reference: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """:func:`compare` for claims.csv: keyed by claim, its free text by :func:`text_close`."""
    return compare(reference, new, key=CLAIMS_KEY, text_columns=TEXT_COLUMNS)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference", type=Path, default=RESULTS / "metrics.csv")
    parser.add_argument("--claims", type=Path, default=RESULTS / "claims.csv")
    parser.add_argument("--no-claims", action="store_true", help="compare the metrics only")
    args = parser.parse_args(argv)
    refs = [args.reference] + ([] if args.no_claims else [args.claims])
    for ref in refs:
        if not ref.exists():
            print(f"no reference {ref}: run `make results` and commit it", file=sys.stderr)
            return 1
    reference = pd.read_csv(args.reference)
    new, _ = run_paper()
    table = compare(reference, _round_trip(new))
    status = _report(
        table, "metrics", reference.shape[0] * (reference.shape[1] - 1), args.reference.name
    )
    if not args.no_claims:
        ref_claims = pd.read_csv(args.claims)
        seeds = read_claims_seeds(args.claims.parent) or range(DEFAULT_SEEDS)
        new_claims, _ = claims_table(seeds)
        table = compare_claims(ref_claims, _round_trip(new_claims))
        n_values = ref_claims.shape[0] * (ref_claims.shape[1] - 1)
        status |= _report(table, "claims", n_values, args.claims.name)
    return status


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
