"""Section "Causes, computed": ``results/causes.csv``, and its bullets other sections cite
(``templates/causes.md.j2``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from .format import render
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
    return render(
        "causes.md.j2",
        shown=shown,
        causes=len(df),
        by_status=by_status,
        df=df,
        columns=[c for c in df.columns if c not in LONG_PROSE],
        lines=cause_lines(results_dir, list(df["cause"])),
        tests=list(zip(df["cause"], df["test"], strict=True)),
    )
