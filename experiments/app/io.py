"""Writing results: whole files or nothing (write to a temporary file, then rename).

The temporary file gets the mode an ordinary ``open()`` would give (0666 less the
umask, so 0644 under the usual umask 022), not ``mkstemp``'s private 0600.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import pandas as pd

PACKAGE = Path(__file__).resolve().parents[1]  # experiments/, or nlgpc_experiments/ installed


def _layout() -> tuple[Path, Path]:
    """``(ROOT, CONFIGS)``: the project folder the commands write into, and the configs.

    In a source checkout (also when installed editable, ``make venv``) both are the
    checkout's: ``configs/`` and ``results/``, ``figures/``, ``REPORT.md`` beside
    ``experiments/``. Installed from a wheel, the configs are the package data shipped in
    ``nlgpc_experiments/configs/`` and the project folder is the current working
    directory, never site-packages.
    """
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


def write_csv(df: pd.DataFrame, path: Path) -> None:
    """Write ``df`` as CSV atomically, with a fixed float format."""
    atomic_write(path, lambda p: df.to_csv(p, index=False, float_format=FLOAT_FORMAT))


def write_text(text: str, path: Path) -> None:
    """Write a text file atomically."""
    atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))
