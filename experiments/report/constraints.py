"""Section "Constraints beyond the paper": ``results/constraints.csv`` and its figures."""

from __future__ import annotations

import os
from pathlib import Path

from .format import markdown_table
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
    cols = [c for c in (*CONSTRAINT_COLUMNS, "max |Δu|") if c in df]
    parts = [
        "## Constraints beyond the paper",
        "",
        "Rate limits (`controller.du_max`, plant units per sample) and control horizons "
        "Nu > 1, solved as bounded problems in x (NLGPC) or Δu (GPC); method §6.1. "
        f"{len(df)} runs, seed {int(df['seed'].iloc[0])} (`results/constraints.csv`, "
        "`python -m experiments.studies.constraints`).",
        "",
        markdown_table(df, cols),
        "",
    ]
    for stem in ("constraints_rate", "constraints_nu"):
        png = Path(figures_dir) / f"{stem}.png"
        if png.exists():
            rel = Path(os.path.relpath(png, report_dir)).as_posix()
            parts += [f"![{stem}]({rel})", ""]
    return "\n".join(parts)
