"""REPORT.md's opening: the fixed header and the counts of what was run (``metrics.csv``).

The text is ``templates/header.md.j2``; only the counts come from here.
"""

from __future__ import annotations

import pandas as pd

from ..paper.registry import EXPERIMENTS
from .format import TEMPLATES, render

TEMPLATE = "header.md.j2"
HEADER = (TEMPLATES / TEMPLATE).read_text(encoding="utf-8")  # the fixed prose, counts as names


def header_section(metrics: pd.DataFrame) -> str:
    """The fixed header and the counts of what was run, read from ``metrics``."""
    shown = [n for n in EXPERIMENTS if n in metrics.index]
    paper = [n for n in shown if EXPERIMENTS[n].figure is not None]
    return render(TEMPLATE, shown=len(shown), paper=len(paper))
