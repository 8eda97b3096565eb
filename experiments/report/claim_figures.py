"""REPORT.md's links to each claims row's evidence figure, ``figures/claims/<claim>.png``
(drawn by :mod:`experiments.studies.claim_figures` under ``make report``;
``templates/claim_figures.md.j2``)."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

from .format import render

CLAIMS_DIR = "claims"  # figures/<this>/<claim>.png, as experiments.studies.claim_figures draws


def figure_path(figures_dir: Path, claim: str) -> Path:
    """Where the figure of claims row ``claim`` is (``figures/claims/<claim>.png``)."""
    return Path(figures_dir) / CLAIMS_DIR / f"{claim}.png"


def claim_figures_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """REPORT.md's links, one per claims row, to the figures that exist (empty: none)."""
    path = Path(results_dir) / "claims.csv"
    if not path.exists():
        return ""
    claims = pd.read_csv(path)
    by_claim: dict[str, list[str]] = {}
    for c in claims["claim"].astype(str):
        fig = figure_path(figures_dir, c)
        if fig.exists():
            rel = os.path.relpath(fig.resolve(), Path(report_dir).resolve())
            by_claim.setdefault(c[:2], []).append(f"[{c}]({rel})")
    if not by_claim:
        return ""
    return render("claim_figures.md.j2", by_claim=by_claim)
