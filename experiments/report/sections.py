"""REPORT.md's shorter sections, each a template (``templates/``) filled from one input:
fixed prose, a table or a few figure links, and small summaries of the table.

- REPORT.md's opening (``templates/header.md.j2``): the fixed header and the counts of
  what was run (``metrics.csv``);
- "Each claim's evidence": a link per claims row to ``figures/claims/<claim>.png`` (drawn
  by :mod:`experiments.studies.claim_figures` under ``make report``);
- "NLGPC and GPC on the same axes": the comparison figures, model by model;
- "The paper's claims, in detail": the whole of ``results/claims.csv``;
- "Constraints beyond the paper": ``results/constraints.csv`` and its figures;
- "Measured times": ``results/timing.csv`` when present;
- "The runs at a glance": ``metrics.csv`` and each run's stored config;
- "Sweeps": the files of ``results/sweeps/`` and the GPC λ sweep summarised;
- "GPC order selection": ``results/gpc_order_selection.csv``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from ..app.compose import compose_config
from ..app.csvfile import read_csv
from ..app.io import RESULTS
from ..app.settings import settings
from ..claims import COLUMNS as CLAIMS_TABLE_COLUMNS
from ..paper.ledger import config_value
from ..paper.registry import COMPARISONS, EXPERIMENTS
from ..paper.stored import read_config
from .format import TEMPLATES, fmt, link, markdown_table, render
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
            figures.append((plant, ", ".join(f"`{e.name}`" for e in runs), link(png, report_dir)))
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
            figures.append((stem, link(png, report_dir)))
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
            by_claim.setdefault(c[:2], []).append(f"[{c}]({link(fig, report_dir)})")
    if not by_claim:
        return ""
    return render("claim_figures.md.j2", by_claim=by_claim)


# --- Section "The runs at a glance" -----------------------------------------------------------


def summary_section(metrics: pd.DataFrame, results_dir: Path = RESULTS) -> str:
    cols = ["figure", "run", "controller", "plant", "iae", "max_abs_offset", "status"]
    df = metrics.reset_index().rename(columns={"name": "run"})
    df = df[df["run"].isin(list(EXPERIMENTS))]
    df.insert(0, "figure", [EXPERIMENTS[n].figure or "extra" for n in df["run"]])
    df["reason"] = df["reason"].fillna("")
    return render(
        "runs.md.j2",
        runs=df,
        columns=[*cols, "reason"],
        setup=setup_table(results_dir, list(df["run"])),
    )


def setup_table(results_dir: Path = RESULTS, names: Sequence[str] | None = None) -> pd.DataFrame:
    """The stored config of each run (the tuning actually run)."""
    rows = []
    for name in EXPERIMENTS if names is None else names:
        s = settings(read_config(name, results_dir))
        rows.append(
            {
                "run": name,
                "plant": s.plant,
                "controller": s.controller,
                "N1": s.N1,
                "N2": s.N2,
                "Nu": s.Nu,
                "λ": s.lam,
                "P": config_value(list(s.P)),
                "T": config_value(list(s.T)),
                "preview": s.preview,
                "forgetting": s.forgetting,
                "dead zone": s.dead_zone,
                "P0": s.P0,
                "u bounds": config_value(list(s.u_bounds)),
                "samples": s.samples,
                "seed": s.seed,
            }
        )
    return pd.DataFrame(rows)


# --- Section "Sweeps" -------------------------------------------------------------------------

SWEEP_KEYS = ("plant", "controller", "forgetting", "orders")  # grouped beside the λ column


SWEEP_METRICS = ("iae", "iae_post", "max_abs_offset", "offset_post", "unstable")


def _sweep_summary(df: pd.DataFrame) -> str:
    """A λ sweep summarised: runs per grid point, medians of the metrics, unstable fraction.

    Grouped by whichever of plant, controller, forgetting, orders exist, and the
    λ column; a file without a λ column or known metrics shows its first rows.
    """
    lam = next((c for c in df.columns if "lam" in c.lower()), None)
    metrics = [c for c in SWEEP_METRICS if c in df.columns]
    if lam is None or not metrics:
        return markdown_table(df.head(10))
    keys = [c for c in SWEEP_KEYS if c in df.columns and c != lam] + [lam]
    numeric = df[metrics].apply(pd.to_numeric, errors="coerce")
    grouped = pd.concat([df[keys], numeric], axis=1).groupby(keys, sort=True)
    out = grouped.size().rename("runs").to_frame()
    for m in metrics:
        out[f"{m} (median)" if m != "unstable" else "unstable (fraction)"] = (
            grouped[m].mean() if m == "unstable" else grouped[m].median()
        )
    return markdown_table(out.reset_index())


def sweeps_section(results_dir: Path) -> str:
    """The sweep files that exist, their sizes, and the GPC λ sweep summarised."""
    folder = Path(results_dir) / "sweeps"
    files = sorted(folder.glob("*.csv")) if folder.is_dir() else []
    if not files:
        return render("sweeps.md.j2", listing=None)
    listing = pd.DataFrame(
        [
            {"file": f"`sweeps/{f.name}`", "rows": len(d), "columns": ", ".join(d.columns)}
            for f in files
            for d in [read_input(f)]
        ]
    )
    lam = folder / "gpc_lambda.csv"
    summary = _sweep_summary(read_input(lam)) if lam.exists() else None
    return render("sweeps.md.j2", listing=listing, summary=summary)


# --- Section "GPC order selection" ------------------------------------------------------------


def _plant_linear_orders(plant: str) -> tuple[int, int] | None:
    """The plant's own linear orders (nA, degree of B_1), or None for the CSTR."""
    p = compose_config([f"plant={plant}"]).plant
    if p.kind != "hammerstein":
        return None
    return len(p.A) - 1, len(p.B[0]) - 1


def order_selection_section(results_dir: Path) -> str:
    """Method §8 / A15: the selected GPC orders per plant and the whole table."""
    df = read_input(Path(results_dir) / "gpc_order_selection.csv")
    if df is None:
        return render("order_selection.md.j2", df=None)
    sel = df[df["selected"].astype(str).str.lower() == "true"].copy()
    own = {p: _plant_linear_orders(p) for p in sel["plant"].unique()}
    sel["plant's own linear (nA, nB)"] = [
        config_value(list(own[p])) if own[p] else "" for p in sel["plant"]
    ]
    sel["same"] = [
        own[p] is not None and (int(a), int(b)) == own[p]
        for p, a, b in zip(sel["plant"], sel["nA"], sel["nB"], strict=True)
    ]
    spreads = [
        f"{p} {fmt(100 * (g['score'].max() - g['score'].min()) / g['score'].min())} %"
        for p, g in df[df["nA"] >= 2].groupby("plant", sort=True)
    ]
    return render(
        "order_selection.md.j2", df=df, selected=sel.drop(columns=["selected"]), spreads=spreads
    )
