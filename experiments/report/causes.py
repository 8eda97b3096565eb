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


_STATUS_LABEL = {
    "supported": "Supported",
    "partly": "Partly supported",
    "refuted": "Refuted (as stated)",
    "open": "Open (a conjecture)",
}


def _cause_label(r: pd.Series) -> str:
    shown = "shown" if r["verdict"] == "shown" else "not shown, a conjecture as stated"
    return f"{_STATUS_LABEL.get(str(r['status']), str(r['status']))} ({shown})"


# causes.csv's columns the table leaves to the lines below
LONG_PROSE = ("statement", "citation", "test", "others")


def causes_section(results_dir: Path) -> str:
    """Every cause the report and the discussion name, as a counterfactual (results/causes.csv)."""
    df = read_input(Path(results_dir) / "causes.csv")
    if df is None:
        return ""
    shown = int((df["verdict"] == "shown").sum())
    counts = df["status"].value_counts()
    by_status = ", ".join(
        f"{int(counts.get(k, 0))} {k}" for k in ("supported", "partly", "refuted", "open")
    )
    return "\n".join(
        [
            "## Causes, computed",
            "",
            "Each sentence of this report or of `docs/discussion.md` that names a cause is a "
            "row here (`experiments/studies/causes.py`, `make studies`; `results/causes.csv`): the "
            "same seeds run with the mechanism and with the one setting that removes it, the "
            "effect with and without, and the mechanism's events in the window where it acts. "
            f"{shown} of {len(df)} causes are shown (the counterfactual removes the effect); "
            "the others are conjectures, and are called so where they are stated. Each row's "
            "`test` names the counterfactual's overrides and the statistical test of its "
            "`p_value` (Fisher's exact test of a count against the count without the cause, "
            "the Wilcoxon signed-rank test paired by seed, or a sign test of the mechanism's "
            "event against chance), `others` the settings run in the counterfactual's place; "
            f"`status`: {by_status} (supported: removed, significant, and no other setting "
            "removes it too; partly: removed but not significant or not alone, or moved "
            "significantly without being removed; refuted: neither).",
            "",
            markdown_table(df, [c for c in df.columns if c not in LONG_PROSE]),
            "",
            *cause_lines(results_dir, list(df["cause"])),
            *[f"- **{r['cause']}** test: {r['test']}." for _, r in df.iterrows()],
            "",
        ]
    )
