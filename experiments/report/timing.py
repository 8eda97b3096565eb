"""Section "Measured times": ``results/timing.csv`` when present."""

from __future__ import annotations

from pathlib import Path

from .format import markdown_table
from .inputs import read_input


def timing_section(results_dir: Path) -> str:
    df = read_input(Path(results_dir) / "timing.csv")
    if df is None:
        return ""
    return "\n".join(["## Measured times", "", markdown_table(df), ""])
