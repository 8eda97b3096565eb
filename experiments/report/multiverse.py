"""REPORT.md's section on the claims under every reading (``make multiverse``).

Written from ``results/multiverse.csv`` alone (:mod:`experiments.studies.multiverse`
writes it); which readings move which verdicts is
:func:`experiments.claims.robust.flips`, the same function that labels ``claims.csv``.
"""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

from ..claims.robust import JOINT, flips, one_at_a_time
from ..claims.table import HEADLINE
from ..claims.verdict import true_cells

TITLE = "## The claims under every reading (multiverse)"


def _relpath(target: Path, start: Path) -> str:
    return os.path.relpath(target.resolve(), start.resolve())


def multiverse_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """The section from ``results_dir/multiverse.csv``; empty if the multiverse has not
    been run. Figure links are relative to ``report_dir``."""
    csv = Path(results_dir) / "multiverse.csv"
    if not csv.exists():
        return ""
    everything = pd.read_csv(csv)
    df = one_at_a_time(everything)  # the joint primary readings are the headline's
    n_joint = everything.loc[everything["ledger"] == JOINT, "option"].nunique()
    grid = _relpath(Path(figures_dir) / "multiverse.png", Path(report_dir))
    curve = _relpath(Path(figures_dir) / "multiverse_spec_curve.png", Path(report_dir))
    alt = df[~true_cells(df["default"])]
    readings = alt[["ledger", "option"]].drop_duplicates()
    analysis = readings[readings["ledger"].astype(str).str.startswith("X")]
    ledger = readings[~readings["ledger"].astype(str).str.startswith("X")]
    seeds_default = int(df.loc[df["default"].astype(bool), "seeds"].iloc[0])
    seeds_alt = sorted({int(s) for s in alt["seeds"]})
    seed_text = (
        f"{seeds_default} noise seeds per stochastic run in every reading, the claims' own"
        if seeds_alt == [seeds_default]
        else f"the default reading is `claims.csv`'s ({seeds_default} seeds), the other "
        f"readings had {', '.join(map(str, seeds_alt))} seeds per stochastic run"
    )
    lines = [
        TITLE,
        "",
        f"Every row of the claims table re-evaluated with one reading switched at a time: "
        f"{len(ledger)} readings of {ledger['ledger'].nunique()} ledger items (runs again; "
        f"a run a switch does not reach is the default's) and {len(analysis)} options of "
        f"the analysis's own choices X1–X4 (method §11.1: re-judging the default's runs); "
        f"{seed_text}. The option table with a reason per reading is "
        "`experiments/studies/readings.py` and `experiments/claims/analysis.py`; data: "
        "`results/multiverse.csv`. Each row's label in `claims.csv` (`robust`) is this "
        "table's row."
        + (
            f" The {n_joint} joint primary readings (every entry at a primary value at once, "
            "`ledger` `joint`) are not in this section or its figures: they are the claims' "
            "headline (method §12.1, the verdict table above)."
            if n_joint
            else ""
        ),
        "",
        f"![verdicts under each reading]({grid})",
        "",
        f"![specification curve of the headline comparison]({curve})",
        "",
        "| row | default verdict | readings that change it (→ the verdict they give) |",
        "|---|---|---|",
    ]
    base = df[df["default"].astype(bool)].set_index("claim")["verdict"]
    f = flips(df)
    for claim in dict.fromkeys(df["claim"]):
        moved = f[f["claim"] == claim]
        cells = [f"{r.ledger} {r.option} → {r.verdict}" for r in moved.itertuples()]
        lines.append(f"| {claim} | {base[claim]} | {'; '.join(cells) or '—'} |")
    by_choice = [
        f"{led}: {len(f[f['ledger'] == led])} verdicts move"
        for led in sorted(analysis["ledger"].unique())
    ]
    if by_choice:
        lines += [
            "",
            "Verdicts that move with the analysis's choices: " + "; ".join(by_choice) + ".",
        ]
    h = df[df["claim"].isin(list(HEADLINE))]
    if len(h):
        lo, hi = h["median"].astype(float).min(), h["median"].astype(float).max()
        lines += [
            "",
            f"Headline ratio GPC(best λ)/NLGPC of post-start-up IAE (C2d, C3d): median "
            f"between {lo:.3g} and {hi:.3g} over all specifications.",
        ]
    return "\n".join(lines) + "\n"
