"""Section "Constraints beyond the paper": ``results/constraints.csv`` and its figures
(``templates/constraints.md.j2``)."""

from __future__ import annotations

import os
from pathlib import Path

from .format import render
from .inputs import read_input

CONSTRAINT_COLUMNS = ("study", "case", "du_max", "Nu", "N2", "iae", "max_abs_offset", "status")


def constraints_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """Beyond the paper: rate limits and Nu > 1 (method §6.1), from results/constraints.csv."""
    df = read_input(Path(results_dir) / "constraints.csv")
    if df is None or df.empty:
        return ""
    df = df.copy()
    if "max_move" in df:
        df["max |Δu|"] = df["max_move"]
    figures = []
    for stem in ("constraints_rate", "constraints_nu"):
        png = Path(figures_dir) / f"{stem}.png"
        if png.exists():
            figures.append((stem, Path(os.path.relpath(png, report_dir)).as_posix()))
    return render(
        "constraints.md.j2",
        runs=len(df),
        seed=int(df["seed"].iloc[0]),
        df=df,
        columns=[c for c in (*CONSTRAINT_COLUMNS, "max |Δu|") if c in df],
        figures=figures,
    )
