"""Section "NLGPC and GPC on the same axes": the comparison figures, model by model
(``templates/comparison.md.j2``)."""

from __future__ import annotations

import os
from pathlib import Path

from ..paper.registry import COMPARISONS
from .format import render


def comparison_section(figures_dir: Path, report_dir: Path) -> str:
    """The comparison figures, NLGPC and GPC on the same axes, model by model (empty: none
    drawn)."""
    figures = []
    for plant, runs in COMPARISONS.items():
        png = Path(figures_dir) / f"compare_{plant}.png"
        if png.exists():
            rel = Path(os.path.relpath(png, report_dir)).as_posix()
            figures.append((plant, ", ".join(f"`{e.name}`" for e in runs), rel))
    return render("comparison.md.j2", figures=figures)
