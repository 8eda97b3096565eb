"""REPORT.md's links to each claims row's evidence figure, ``figures/claims/<claim>.png``
(drawn by :mod:`experiments.studies.claim_figures` under ``make report``)."""

from __future__ import annotations

import os
from pathlib import Path

from ..app.csvfile import read_csv

CLAIMS_DIR = "claims"  # figures/<this>/<claim>.png, as experiments.studies.claim_figures draws


def figure_path(figures_dir: Path, claim: str) -> Path:
    """Where the figure of claims row ``claim`` is (``figures/claims/<claim>.png``)."""
    return Path(figures_dir) / CLAIMS_DIR / f"{claim}.png"


def claim_figures_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """REPORT.md's links, one per claims row, to the figures that exist (empty: none)."""
    path = Path(results_dir) / "claims.csv"
    if not path.exists():
        return ""
    claims = read_csv(path)
    by_claim: dict[str, list[str]] = {}
    for c in claims["claim"].astype(str):
        fig = figure_path(figures_dir, c)
        if fig.exists():
            rel = os.path.relpath(fig.resolve(), Path(report_dir).resolve())
            by_claim.setdefault(c[:2], []).append(f"[{c}]({rel})")
    if not by_claim:
        return ""
    lines = [
        "## Each claim's evidence (one figure per row)",
        "",
        "Per row of `claims.csv`: the ECDF over its runs of the statistic it is judged on "
        "(`results/claims_per_seed.csv`), the cut-off, the median and, where the row has "
        "it, the smallest detectable effect; below, the row's verdict under every reading "
        "of the multiverse (`*`: a primary reading of the text on some plant, "
        "`results/ledger.csv`'s `primary_on` says where). "
        "`python -m experiments.studies.claim_figures` draws them (`make report`).",
        "",
    ]
    lines += [f"- {c}: " + " · ".join(links) for c, links in by_claim.items()]
    return "\n".join([*lines, ""])
