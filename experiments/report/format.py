"""How the report writes a value, a table, a figure link: formatting shared by every section.

The sections' text is written in Jinja2 templates (``experiments/report/templates/``,
one per section, rendered by :func:`render`); the cells and tables inside them by
:func:`fmt` and :func:`markdown_table` (the filters ``fmt`` and ``table``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from jinja2 import Environment, FileSystemLoader, StrictUndefined

TEMPLATES = Path(__file__).parent / "templates"  # one Jinja2 template per section


def fmt(v: Any) -> str:
    """One table cell: 4 significant digits, integers as integers, ±inf and NaN spelled out."""
    if v is None:
        return ""
    if isinstance(v, bool | np.bool_):
        return "yes" if v else "no"
    if isinstance(v, int | np.integer):
        return str(int(v))
    if isinstance(v, float | np.floating):
        f = float(v)
        if math.isnan(f):
            return ""
        if math.isinf(f):
            return "inf" if f > 0 else "−inf"
        if f.is_integer() and abs(f) < 1e9:
            return str(int(f))
        if 1e3 <= abs(f) < 1e9:
            return f"{f:.0f}"
        return f"{f:.4g}"
    return str(v).replace("\n", " ")


def markdown_table(df: pd.DataFrame, columns: Sequence[str] | None = None) -> str:
    """``df`` as a GitHub markdown table (``columns`` in that order, if given)."""
    cols = list(df.columns if columns is None else columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for _, row in df.iterrows():
        lines.append("| " + " | ".join(fmt(row[c]).replace("|", "\\|") for c in cols) + " |")
    return "\n".join(lines)


def link(path: Path, report_dir: Path) -> str:
    """``path`` relative to ``report_dir``: how REPORT.md links a figure."""
    return Path(os.path.relpath(Path(path).resolve(), Path(report_dir).resolve())).as_posix()


def figure_lines(figures_dir: Path, report_dir: Path, stem: str, caption: str) -> list[str]:
    """The markdown image of ``figures/<stem>.png`` with its caption and PDF link; none if
    the figure has not been drawn."""
    png = Path(figures_dir) / f"{stem}.png"
    if not png.exists():
        return []
    rel = link(png, report_dir)
    return [f"![{stem}]({rel})", "", f"{caption} ([PDF]({rel[: -len('.png')]}.pdf))", ""]


def span(values: Sequence[float]) -> str:
    """``a–b`` (3 significant digits) of the finite values, ``a`` if they agree."""
    v = [float(x) for x in values if math.isfinite(float(x))]
    if not v:
        return "none finite"
    lo, hi = f"{min(v):.3g}", f"{max(v):.3g}"
    return lo if lo == hi else f"{lo}–{hi}"


@cache
def _environment() -> Environment:
    """The templates' environment: plain text (no HTML escaping), an unknown name an
    error, a block tag's own line and indent dropped, the file's last newline kept."""
    env = Environment(
        loader=FileSystemLoader(TEMPLATES),
        autoescape=False,
        undefined=StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    env.filters.update(fmt=fmt, table=markdown_table)
    return env


def render(template: str, **context: Any) -> str:
    """The text of ``templates/<template>`` with ``context``'s names."""
    return _environment().get_template(template).render(**context)
