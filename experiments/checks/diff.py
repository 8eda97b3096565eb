"""The regression diff: two versions of a table, keyed by row, compared column by column.

:func:`compare` is the one comparison of every regression check
(:mod:`experiments.checks.compare` for ``metrics.csv`` and ``claims.csv``,
:mod:`experiments.checks.results` for every other file). The rows of both sides are
matched by a key column (a pandas merge); each column is compared at once over the
matched rows (``np.isclose``), never cell by cell. The tolerances:

- numbers: ``|new − old| <= ATOL + RTOL·|old|`` (rtol 1e-6, atol 1e-9; the runs are
  seeded, so this absorbs only floating-point differences between machines and
  library builds); NaN equals NaN, ±inf only itself;
- labels, verdicts, counts written as text: exactly (as text);
- free text (``text_columns``: claims.csv's reasons, statements, thresholds): the words
  exactly, each number written there to the resolution it was printed with
  (:data:`TEXT_RTOL`, 3 significant digits);
- a row on one side only: always beyond tolerance (one line, ``(row)``).

:func:`summary` is the one line under the table: how many values were compared, how many
moved and how many of those beyond tolerance, the rows only one side has, and the file
as the user named it. ``pandas.testing.assert_frame_equal`` stops at the first column
that differs and names rows by position; it is the tests' oracle of the tolerance
(tests/experiments/test_compare.py), not the listing.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..app.io import ATOL, RESULTS, RTOL  # the one tolerance (write_csv keeps a file within it)

TEXT_RTOL = 5e-3  # half a unit of the 3rd significant digit, as the numbers are printed
DIFF_COLUMNS = ["name", "metric", "old", "new", "diff", "beyond"]
ROW = "(row)"  # the metric of a row that one side lacks
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?inf")


def _numeric(v: object) -> bool:
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)


def _numeric_mask(col: pd.Series) -> np.ndarray:
    """Which cells of ``col`` are numbers (a bool is not): the whole column for a numeric
    dtype, cell by type for an object column (text with NaN in it)."""
    if pd.api.types.is_bool_dtype(col):
        return np.zeros(len(col), dtype=bool)
    if pd.api.types.is_numeric_dtype(col):
        return np.ones(len(col), dtype=bool)
    return col.map(_numeric).to_numpy(dtype=bool)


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


def _column(df: pd.DataFrame, col: str, n: int) -> pd.Series:
    """``df[col]``, or a column of None when ``df`` lacks it (compared as missing values)."""
    if col in df.columns:
        return df[col].reset_index(drop=True)
    return pd.Series([None] * n, dtype=object)


def _compare_column(a: pd.Series, b: pd.Series, text: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(moved, beyond)`` masks of one column over the matched rows."""
    num = _numeric_mask(a) & _numeric_mask(b)
    fa = pd.to_numeric(a.where(num), errors="coerce").to_numpy(dtype=float)
    fb = pd.to_numeric(b.where(num), errors="coerce").to_numpy(dtype=float)
    with np.errstate(invalid="ignore"):
        same_num = (fa == fb) | (np.isnan(fa) & np.isnan(fb))
        finite = np.isfinite(fa) & np.isfinite(fb)
        close_num = np.where(finite, np.isclose(fb, fa, rtol=RTOL, atol=ATOL), same_num)
    same_other = (a.isna() & b.isna()).to_numpy() | (a.astype(str) == b.astype(str)).to_numpy()
    same = np.where(num, same_num, same_other)
    close = np.where(num, close_num, same_other)
    if text:
        for i in np.flatnonzero(~same & ~num):
            close[i] = text_close(a.iat[i], b.iat[i])
    return ~same, ~same & ~close


def _part(*values: object) -> pd.DataFrame:
    """The diff rows of one column (or of the one-sided rows): :data:`DIFF_COLUMNS`, ``_col``."""
    return pd.DataFrame(dict(zip([*DIFF_COLUMNS, "_col"], values, strict=True)))


def compare(
    reference: pd.DataFrame,
    new: pd.DataFrame,
    key: str = "name",
    text_columns: Sequence[str] = (),
) -> pd.DataFrame:
    """Every (row, column) that differs: columns name, metric, old, new, diff, beyond.

    ``key`` names the rows (``name`` for metrics.csv, ``claim`` for claims.csv, the
    composite key of :func:`keyed` for the others);
    ``text_columns`` are compared by :func:`text_close`. Sorted by row, then column.
    """
    pool = set(reference[key]) | set(new[key])
    try:
        names = sorted(pool)
    except TypeError:  # keys of two types (a garbage file): in the order of their text
        names = sorted(pool, key=str)
    rank = {n: i for i, n in enumerate(names)}
    m = (
        reference[[key]]
        .astype(object)
        .merge(new[[key]].astype(object), on=key, how="outer", indicator=True)
    )  # as objects: keys of two dtypes (1 and "1") are two rows, never a merge error
    parts = []
    one_side = m[m["_merge"] != "both"]
    if len(one_side):
        left = (one_side["_merge"] == "left_only").to_numpy()
        old, new_ = np.where(left, "present", "-"), np.where(left, "-", "present")
        parts.append(_part(one_side[key].to_numpy(), ROW, old, new_, "", True, -1))
    both = m[m["_merge"] == "both"]
    ref = reference.set_index(key).loc[both[key]]
    cur = new.set_index(key).loc[both[key]]
    columns = sorted(set(ref.columns) | set(cur.columns))
    for j, col in enumerate(columns):
        a, b = _column(ref, col, len(both)), _column(cur, col, len(both))
        moved, beyond = _compare_column(a, b, col in text_columns)
        if not moved.any():
            continue
        a, b = a[moved].reset_index(drop=True), b[moved].reset_index(drop=True)
        num = _numeric_mask(a) & _numeric_mask(b)
        diff = np.full(len(a), "", dtype=object)
        if num.any():
            with np.errstate(invalid="ignore"):
                fa, fb = (pd.to_numeric(c[num]).to_numpy(dtype=float) for c in (a, b))
                diff[num] = fb - fa
        old, new_ = a.to_numpy(dtype=object), b.to_numpy(dtype=object)
        parts.append(_part(both[key].to_numpy()[moved], col, old, new_, diff, beyond[moved], j))
    if not parts:
        return pd.DataFrame(columns=DIFF_COLUMNS)
    out = pd.concat(parts, ignore_index=True)
    out["_row"] = out["name"].map(rank)
    out = out.sort_values(["_row", "_col"], kind="stable")
    out["beyond"] = out["beyond"].astype(bool)
    return out[DIFF_COLUMNS].reset_index(drop=True)


def n_compared(reference: pd.DataFrame, new: pd.DataFrame, key: str) -> int:
    """How many values :func:`compare` looked at: every column (the key aside) of each
    row both sides have, and one per row that only one side has."""
    ra, rb = set(reference[key]), set(new[key])
    cols = (set(reference.columns) | set(new.columns)) - {key}
    return len(ra & rb) * len(cols) + len(ra ^ rb)


def shown(path: Path) -> str:
    """A file as the user named it; one in the checkout's ``results/`` (the commands'
    default) as ``results/<rel>``."""
    path = Path(path)
    if path.is_absolute() and path.is_relative_to(RESULTS):
        return f"results/{path.relative_to(RESULTS).as_posix()}"
    return path.as_posix()


def summary(table: pd.DataFrame, label: str, n_values: int, what: str = "") -> str:
    """The line under a diff: ``label: N values match`` or ``label: k of N values moved, b
    beyond tolerance`` with the rows only one side has; ``what`` qualifies the values."""
    tol = f"(rtol {RTOL:g}, atol {ATOL:g})"
    if table.empty:
        return f"{label}: {n_values} values{what} match {tol}"
    rows = table[table["metric"] == ROW]
    gone = int((rows["new"] == "-").sum())
    extra = len(rows) - gone
    side = []
    if gone:
        side.append(f"{gone} rows missing from the re-run")
    if extra:
        side.append(f"{extra} rows only in the re-run (not in {label})")
    text = f"{len(table)} of {n_values} values{what} moved, {int(table['beyond'].sum())} beyond "
    return f"{label}: {text}tolerance {tol}" + (f"; {', '.join(side)}" if side else "")


KEY = "row"  # the composite key column added to both sides before compare()


def keyed(df: pd.DataFrame, keys: Sequence[str]) -> pd.DataFrame:
    """``df`` with a column :data:`KEY` naming each row by its ``keys`` columns.

    Only the key columns ``df`` has are used (none: the row number); the k-th repeat
    of a key gets `` #k`` so that every row has its own name.
    """
    cols = [c for c in keys if c in df.columns]
    if KEY in df.columns:
        raise ValueError(f"{KEY}: a column of the file; cannot key by it")
    if df.empty:
        return df.assign(**{KEY: pd.Series(dtype=object)})
    if cols:
        text = {c: df[c].astype(str).fillna("nan") for c in cols}  # a missing value: "nan"
        base = f"{cols[0]}=" + text[cols[0]]
        for c in cols[1:]:
            base = base + f" {c}=" + text[c]
    else:
        base = pd.Series([f"#{i}" for i in range(len(df))], index=df.index, dtype=object)
    k = base.groupby(base).cumcount()
    return df.assign(**{KEY: base.where(k == 0, base + " #" + k.astype(str))})


def compare_csv(ref: pd.DataFrame, new: pd.DataFrame, keys: Sequence[str]) -> pd.DataFrame:
    """:func:`compare` of two versions of a CSV, keyed by ``keys`` (:func:`keyed`)."""
    return compare(keyed(ref, keys), keyed(new, keys), key=KEY)
