"""Section "NLGPC and GPC on the same axes": the comparison figures, model by model."""

from __future__ import annotations

import os
from pathlib import Path

from ..paper.registry import COMPARISONS


def comparison_section(figures_dir: Path, report_dir: Path) -> str:
    """The comparison figures, NLGPC and GPC on the same axes, model by model."""
    parts = ["## NLGPC and GPC on the same axes", ""]
    for plant, runs in COMPARISONS.items():
        png = Path(figures_dir) / f"compare_{plant}.png"
        if not png.exists():
            continue
        rel = Path(os.path.relpath(png, report_dir)).as_posix()
        names = ", ".join(f"`{e.name}`" for e in runs)
        parts += [
            f"**{plant}** ({names}; [PDF]({rel[: -len('.png')]}.pdf)):",
            "",
            f"![{plant}]({rel})",
            "",
        ]
    return "\n".join(parts) if len(parts) > 2 else ""
