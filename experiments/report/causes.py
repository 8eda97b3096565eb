"""Section "Causes, computed": ``results/causes.csv``, and its bullets other sections cite."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from .format import markdown_table
from .inputs import read_input


def cause_lines(results_dir: Path, ids: Sequence[str]) -> list[str]:
    """One bullet per cause of ``results/causes.csv`` among ``ids``: statement, citation."""
    df = read_input(Path(results_dir) / "causes.csv")
    if df is None:
        return []
    rows = df[df["cause"].isin(list(ids))]
    lines = [
        f"- **{r['cause']}** ({r['explains']}). {r['statement']} {_cause_label(r)}: "
        f"{r['citation']}."
        for _, r in rows.iterrows()
    ]
    return [*lines, ""] if lines else []


def _cause_label(r: pd.Series) -> str:
    return "Shown" if r["verdict"] == "shown" else "Not shown (a conjecture)"


LONG_PROSE = ("statement", "citation")  # causes.csv's columns the table leaves to the lines below


def causes_section(results_dir: Path) -> str:
    """Every cause the report and the discussion name, as a counterfactual (results/causes.csv)."""
    df = read_input(Path(results_dir) / "causes.csv")
    if df is None:
        return ""
    shown = int((df["verdict"] == "shown").sum())
    return "\n".join(
        [
            "## Causes, computed",
            "",
            "Each sentence of this report or of `docs/discussion.md` that names a cause is a "
            "row here (`experiments/studies/causes.py`, `make studies`; `results/causes.csv`): the "
            "same seeds run with the mechanism and with the one setting that removes it, the "
            "effect with and without, and the mechanism's events in the window where it acts. "
            f"{shown} of {len(df)} causes are shown (the counterfactual removes the effect); "
            "the others are conjectures, and are called so where they are stated.",
            "",
            markdown_table(df, [c for c in df.columns if c not in LONG_PROSE]),
            "",
            *cause_lines(results_dir, list(df["cause"])),
        ]
    )
