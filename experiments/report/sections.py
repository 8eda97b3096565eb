"""The sections that are a template filled from one input: fixed prose, a table or a few
figure links, nothing computed beyond counts.

- REPORT.md's opening (``templates/header.md.j2``): the fixed header and the counts of
  what was run (``metrics.csv``);
- "Each claim's evidence": a link per claims row to ``figures/claims/<claim>.png`` (drawn
  by :mod:`experiments.studies.claim_figures` under ``make report``);
- "NLGPC and GPC on the same axes": the comparison figures, model by model;
- "The paper's claims, in detail": the whole of ``results/claims.csv``;
- "Constraints beyond the paper": ``results/constraints.csv`` and its figures;
- "Measured times": ``results/timing.csv`` when present.
"""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

from ..app.csvfile import read_csv
from ..claims import COLUMNS as CLAIMS_TABLE_COLUMNS
from ..paper.registry import COMPARISONS, EXPERIMENTS
from .format import TEMPLATES, render
from .inputs import read_input

# --- REPORT.md's opening ----------------------------------------------------------------------

HEADER_TEMPLATE = "header.md.j2"
HEADER = (TEMPLATES / HEADER_TEMPLATE).read_text(encoding="utf-8")  # its prose, counts as names


def header_section(metrics: pd.DataFrame) -> str:
    """The fixed header and the counts of what was run, read from ``metrics``."""
    shown = [n for n in EXPERIMENTS if n in metrics.index]
    paper = [n for n in shown if EXPERIMENTS[n].figure is not None]
    return render(HEADER_TEMPLATE, shown=len(shown), paper=len(paper))


# --- Section "Measured times" -----------------------------------------------------------------


def timing_section(results_dir: Path) -> str:
    df = read_input(Path(results_dir) / "timing.csv")
    return "" if df is None else render("timing.md.j2", df=df)


# --- Section "The paper's claims, in detail" --------------------------------------------------

CLAIM_COLUMNS = tuple(CLAIMS_TABLE_COLUMNS)  # the columns of results/claims.csv


def claims_section(results_dir: Path) -> str:
    """The claim verdicts from ``results/claims.csv``, or a note that they were not run."""
    df = read_input(Path(results_dir) / "claims.csv")
    if df is None:
        return render("claims.md.j2", df=None)
    cols = [c for c in CLAIM_COLUMNS if c in df.columns] + [
        c for c in df.columns if c not in CLAIM_COLUMNS
    ]
    return render("claims.md.j2", df=df, columns=cols)


# --- Section "NLGPC and GPC on the same axes" -------------------------------------------------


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


# --- Section "Constraints beyond the paper" ---------------------------------------------------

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


# --- Each claims row's evidence figure --------------------------------------------------------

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
    return render("claim_figures.md.j2", by_claim=by_claim)
