"""Metrics regression: re-run the paper experiments, compare them with results/metrics.csv.

    python -m experiments.compare [--reference results/metrics.csv]

Prints a table of every metric that moved (old, new, difference) and exits 1 when
one moved beyond tolerance. The runs are deterministic (seeded Generators), so
the tolerance only absorbs floating-point differences between machines and
library builds: relative 1e-6 plus absolute 1e-9. A change larger than that is a
change of behaviour and is reviewed as a diff of results/metrics.csv after
``make results``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.io import RESULTS
from experiments.reproduce import run_paper

RTOL = 1e-6
ATOL = 1e-9
KEY = "name"


def compare(reference: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """Every (experiment, metric) that differs: columns name, metric, old, new, diff, beyond."""
    rows = []
    ref = reference.set_index(KEY)
    cur = new.set_index(KEY)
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
            beyond = not _close(a, b)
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


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference", type=Path, default=RESULTS / "metrics.csv")
    args = parser.parse_args(argv)
    if not args.reference.exists():
        print(f"no reference {args.reference}: run `make results` and commit it", file=sys.stderr)
        return 1
    reference = pd.read_csv(args.reference)
    new, _ = run_paper()
    # round-trip through CSV so both sides have the same precision and types
    from io import StringIO

    from experiments.io import FLOAT_FORMAT

    buf = StringIO()
    new.to_csv(buf, index=False, float_format=FLOAT_FORMAT)
    new = pd.read_csv(StringIO(buf.getvalue()))
    table = compare(reference, new)
    n_metrics = reference.shape[0] * (reference.shape[1] - 1)
    if table.empty:
        print(
            f"metrics regression: {n_metrics} values of {len(reference)} runs match "
            f"{args.reference.name} (rtol {RTOL:g}, atol {ATOL:g})"
        )
        return 0
    with pd.option_context("display.width", 200, "display.max_rows", 500):
        print(table.to_string(index=False))
    bad = int(table["beyond"].sum())
    print(
        f"metrics regression: {len(table)} of {n_metrics} values moved, {bad} beyond tolerance "
        f"(rtol {RTOL:g}, atol {ATOL:g})"
    )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
