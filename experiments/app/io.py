"""Writing results: whole files or nothing (write to a temporary file, then rename).

The temporary file gets an ordinary ``open()``'s mode (0666 less the umask). A CSV whose
numbers all agree with the file already there within :data:`RTOL`, :data:`ATOL` and whose
other cells are equal is not rewritten (:func:`write_csv`), so that ``make figures`` on
another CPU leaves a clone clean (rounding cannot promise it: docs/data.md).
"""

from __future__ import annotations

import io
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

PACKAGE = Path(__file__).resolve().parents[1]  # experiments/, or nlgpc_experiments/ installed


def _layout() -> tuple[Path, Path]:
    """``(ROOT, CONFIGS)``: the project folder the commands write into, and the configs:
    a checkout's (also installed editable), or from a wheel the shipped
    ``nlgpc_experiments/configs/`` and the working directory, never site-packages."""
    shipped = PACKAGE / "configs"
    if (shipped / "config.yaml").is_file():
        return Path.cwd(), shipped
    return PACKAGE.parent, PACKAGE.parent / "configs"


ROOT, CONFIGS = _layout()
RESULTS = ROOT / "results"
FIGURES = ROOT / "figures"


def _file_mode() -> int:
    """0666 less this process's umask (read without changing it for good)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


FILE_MODE = _file_mode()

FLOAT_FORMAT = "%.10g"  # CSV precision: enough for the regression check, stable in diffs
RTOL = 1e-6  # the regression tolerance: relative to the committed value ...
ATOL = 1e-9  # ... plus this absolute part (experiments.checks.compare uses the same)


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it onto ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        os.chmod(tmp, FILE_MODE)
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_csv(df: pd.DataFrame, path: Path) -> bool:
    """Write ``df`` as CSV atomically, with a fixed float format, unless ``path`` holds it.

    ``path`` is left untouched (bytes and mtime) when it already holds the same
    table to the regression tolerance (:func:`same_table`). Returns whether the
    file was written.
    """
    text = df.to_csv(index=False, float_format=FLOAT_FORMAT)
    path = Path(path)
    if path.is_file() and same_table(path, text):
        return False
    atomic_write(path, lambda p: p.write_bytes(text.encode("utf-8")))
    return True


def same_table(path: Path, text: str) -> bool:
    """Whether the CSV file ``path`` and the CSV ``text`` hold the same table.

    The same bytes, or else the same header and number of rows, every numeric cell
    within ``ATOL + RTOL·|old|`` of the file's (NaN with NaN, ±inf with itself) and
    every other cell equal as written. An unreadable file is not the same.
    """
    old_bytes = path.read_bytes()
    new_bytes = text.encode("utf-8")
    if old_bytes == new_bytes:
        return True
    try:
        old = pd.read_csv(io.BytesIO(old_bytes), dtype=str, keep_default_na=False)
        new = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
    except (ValueError, UnicodeDecodeError):  # pandas' parser errors are ValueErrors
        return False
    if list(old.columns) != list(new.columns) or old.shape != new.shape:
        return False
    return all(_same_cells(old[c].to_numpy(), new[c].to_numpy()) for c in old.columns)


def _same_cells(old: np.ndarray, new: np.ndarray) -> bool:
    """Cells of one column, as written: equal text, or numbers within the tolerance."""
    differ = old != new
    if not differ.any():
        return True
    try:
        a = old[differ].astype(float)
        b = new[differ].astype(float)
    except ValueError:  # a differing cell that is not a number
        return False
    finite = np.isfinite(a) & np.isfinite(b)
    same_special = ~finite & ((a == b) | (np.isnan(a) & np.isnan(b)))
    close = finite & (np.abs(b - a) <= ATOL + RTOL * np.abs(a))
    return bool(np.all(close | same_special))


def write_text(text: str, path: Path) -> None:
    """Write a text file atomically."""
    atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))
