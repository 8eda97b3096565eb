"""Section "Measured times": ``results/timing.csv`` when present."""

from __future__ import annotations

from pathlib import Path

from .format import render
from .inputs import read_input


def timing_section(results_dir: Path) -> str:
    df = read_input(Path(results_dir) / "timing.csv")
    return "" if df is None else render("timing.md.j2", df=df)
