"""The one look of every figure, and saving it reproducibly.

Every figure of the replication (the paper's, the comparisons, the bands and the
studies') is drawn under the style file ``experiments/paper/nlgpc.mplstyle``
(:data:`STYLE`) and written by :func:`save`: PNG and PDF, atomically, without the
timestamps and version strings matplotlib would otherwise embed, so that the same
CSV gives byte-identical files. Importing this module selects the non-interactive Agg
backend (no other module needs to); :func:`styled` opens the style and
:func:`bottom_legend` is the legend below the panels of the studies' grids.
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from ..app.io import FIGURES, atomic_write

STYLE = Path(__file__).with_name("nlgpc.mplstyle")
FORMATS = ("png", "pdf")

# Savefig metadata that would otherwise carry the date or the matplotlib version.
PNG_METADATA = {"Software": None}
PDF_METADATA = {"Creator": None, "Producer": None, "CreationDate": None, "ModDate": None}

# y label, u label, output legend label, per kind of plant
LABELS: dict[str, tuple[str, str, str]] = {
    "hammerstein": ("output y [–]", "input u [–]", "output y"),
    "cstr": ("outlet temperature To [K]", "feed flow Fi [kg/h]", "output To"),
}
STOP_COLOR = "#b2182b"
PREVIEW_COLOR = "#1b7837"
RUN_COLORS = ("C0", "C3", "C2")  # NLGPC, GPC (Table 1), GPC (best λ) on the comparison figures


def styled() -> AbstractContextManager[None]:
    """The replication's style (:data:`STYLE`) on matplotlib's defaults, whatever
    matplotlibrc the user has: ``with styled(): fig = ...``."""
    return plt.style.context(STYLE, after_reset=True)


def bottom_legend(fig: Figure, handles: Sequence[Any], labels: Sequence[str] | None = None) -> None:
    """One legend for every panel, centred below them in rows of four entries."""
    extra = {} if labels is None else {"labels": labels}
    fig.legend(handles=handles, loc="lower center", ncols=4, fontsize=7, **extra)


def save(
    fig: Figure,
    stem: str,
    figures_dir: Path = FIGURES,
    formats: Sequence[str] = FORMATS,
    dpi: float | None = None,
    style: bool = True,
) -> list[Path]:
    """Write ``<stem>.png`` and ``<stem>.pdf`` atomically, with no timestamps; close ``fig``.

    ``formats`` and ``dpi`` (default: the style's) narrow that; ``style=False`` saves under
    the settings the figure was drawn with instead of :func:`styled`'s.
    """
    paths = []
    extra = {} if dpi is None else {"dpi": dpi}
    try:
        for ext in formats:
            path = Path(figures_dir) / f"{stem}.{ext}"
            metadata = PNG_METADATA if ext == "png" else PDF_METADATA
            with styled() if style else nullcontext():
                atomic_write(
                    path,
                    lambda p, ext=ext, md=metadata: fig.savefig(
                        p, format=ext, metadata=md, **extra
                    ),
                )
            paths.append(path)
    finally:
        plt.close(fig)
    return paths
