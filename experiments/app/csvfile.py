"""Reading a results CSV, validated: a bad file is one line naming it and what is wrong.

    df = read_csv(path, columns=("name", "iae"))   # raises BadFile, never a traceback's worth

Every results file a command reads goes through :func:`read_csv`. The project writes every
CSV whole, one line per row, each ended by a newline (:func:`experiments.app.io.write_csv`).
Checked in order: it exists, is not empty, is UTF-8, ends with a newline, every line has
the header's field count, pandas parses it, it has the ``columns`` asked for, (``rows``)
a row, and it meets its schema (:mod:`.tables`), the first failing cell named. A file cut
exactly at a line end passes; a reader that knows its rows checks them
(:func:`missing_rows`). A command reports :class:`BadFile` as one line, status 2.
"""

from __future__ import annotations

import csv
import functools
import io
from collections.abc import Iterable, Sequence
from pathlib import Path

import pandas as pd

from .tables import schema_problem

BAD_FILE_STATUS = 2  # the exit status of a command refused by a bad input file


class BadFile(ValueError):
    """A results file that is missing, empty, garbage, truncated or lacks a column.

    ``str(e)`` is one line: the file as given, a colon, what is wrong.
    """

    def __init__(self, path: Path | str, problem: str) -> None:
        self.path = Path(path)
        self.problem = problem
        super().__init__(f"{path}: {problem}")


def first_line(e: BaseException) -> str:
    """The first line of an exception's message (its type's name if it has none)."""
    return (str(e).splitlines() or [type(e).__name__])[0]


def _structure(text: str) -> str | None:
    """What is wrong with the CSV text's shape (None: a whole CSV, header and rows)."""
    if not text.strip():
        return "empty file (no header, no rows)"
    if not text.endswith("\n"):
        return "truncated: the last line ends without a newline (the file was cut short)"
    if "\x00" in text:
        return "not a CSV: it holds NUL bytes (a binary file?)"
    try:
        lines = list(csv.reader(io.StringIO(text)))
    except csv.Error as e:
        return f"not a CSV: {e}"
    header = lines[0]
    if any(not c.strip() for c in header):
        return f"not a CSV header: an empty column name in {','.join(header)[:80]!r}"
    for i, fields in enumerate(lines[1:], start=2):
        if fields and len(fields) != len(header):
            return (
                f"row {i - 1} (line {i}) has {len(fields)} fields, the header {len(header)} "
                "(truncated or not one of ours)"
            )
    return None


def read_csv(
    path: Path | str,
    columns: Iterable[str] = (),
    *,
    rows: bool = True,
    usecols: Sequence[str] | None = None,
    dtype: dict[str, type] | None = None,
    keep_default_na: bool = True,
) -> pd.DataFrame:
    """``path`` as a DataFrame, or :class:`BadFile` saying what is wrong with it.

    Parameters
    ----------
    path
        The file, named in the message as given.
    columns
        The columns the reader needs; one missing is an error naming them all.
    rows
        Whether a header without rows is an error.
    usecols, dtype, keep_default_na
        Passed to :func:`pandas.read_csv` (after the checks, which read the whole file).
    """
    p = Path(path)
    if not p.is_file():
        raise BadFile(path, "missing" if not p.exists() else "not a file")
    try:
        text = p.read_bytes().decode("utf-8")
    except UnicodeDecodeError as e:
        raise BadFile(path, f"not UTF-8 text (garbage?): byte {e.start}") from None
    except OSError as e:
        raise BadFile(path, f"cannot be read: {e.strerror}") from None
    key = (
        tuple(usecols) if usecols is not None else None,
        tuple(sorted(dtype.items(), key=lambda kv: kv[0])) if dtype is not None else None,
        keep_default_na,
    )
    parse = _parsed if len(text) <= _KEPT_CHARS else _parsed.__wrapped__  # bounded memory
    df, problem, schema = parse(text, str(p), *key)
    if problem is not None:
        raise BadFile(path, problem)
    assert df is not None
    missing = [c for c in columns if c not in df.columns]
    if missing:
        have = ", ".join(map(str, df.columns[:8])) + (" …" if df.shape[1] > 8 else "")
        raise BadFile(path, f"columns missing: {', '.join(missing)} (it has {have})")
    if rows and df.empty:
        raise BadFile(path, "no rows (a header only)")
    if schema is not None:
        raise BadFile(path, schema)
    return df.copy()  # the caller's own: the parsed frame stays as read for the next call


_KEPT_CHARS = 4_000_000  # a larger file (a user's long trajectory) is parsed each time


@functools.lru_cache(maxsize=128)
def _parsed(
    text: str,
    path: str,
    usecols: tuple[str, ...] | None,
    dtype: tuple[tuple[str, type], ...] | None,
    keep_default_na: bool,
) -> tuple[pd.DataFrame | None, str | None, str | None]:
    """``text`` (the file at ``path``) parsed: ``(df, problem, schema problem)``.

    ``problem`` is what makes it no CSV (then ``df`` is None); the schema's verdict
    (``usecols``: none) comes after the caller's own column and row checks. Kept for the
    same text and arguments: a report, a check and the tests read the same committed
    files many times in one process, and the parse and the schema are most of the cost.
    """
    problem = _structure(text)
    if problem is not None:
        return None, problem, None
    try:
        df = pd.read_csv(
            io.StringIO(text),
            usecols=list(usecols) if usecols is not None else None,
            dtype=dict(dtype) if dtype is not None else None,
            keep_default_na=keep_default_na,
        )
    except (ValueError, pd.errors.ParserError) as e:  # EmptyDataError is a ValueError
        return None, f"not a CSV: {first_line(e)}", None
    schema = schema_problem(path, df) if usecols is None else None
    return df, None, schema


def missing_rows(
    path: Path | str, have: Iterable[object], want: Iterable[object], key: str
) -> None:
    """:class:`BadFile` if rows named ``want`` (by column ``key``) are not among ``have``."""
    got = {str(h) for h in have}
    gone = [str(w) for w in want if str(w) not in got]
    if gone:
        shown = ", ".join(gone[:6]) + (f" … ({len(gone)} in all)" if len(gone) > 6 else "")
        raise BadFile(path, f"incomplete: no row for {key} {shown} (truncated?)")
