"""Section "The paper's claims, in detail": the whole of ``results/claims.csv``."""

from __future__ import annotations

from pathlib import Path

from ..claims import COLUMNS as CLAIMS_TABLE_COLUMNS
from .format import markdown_table
from .inputs import read_input

CLAIM_COLUMNS = tuple(CLAIMS_TABLE_COLUMNS)  # the columns of results/claims.csv


def claims_section(results_dir: Path) -> str:
    """The claim verdicts from ``results/claims.csv``, or a note that they were not run."""
    df = read_input(Path(results_dir) / "claims.csv")
    parts = ["## The paper's claims, in detail", ""]
    if df is None:
        return "\n".join([*parts, "Claims not evaluated (run `make figures`).", ""])
    cols = [c for c in CLAIM_COLUMNS if c in df.columns] + [
        c for c in df.columns if c not in CLAIM_COLUMNS
    ]
    parts += [
        "Each claim of method §11 is tested on a metric over seeded runs (median and the "
        "10–90 % range over n runs) against a threshold; `results/claims.csv`. `ci_low`, "
        "`ci_high`: the 95 % Wilson score interval of the pass fraction n_pass / n "
        "(`experiments/claims/verdict.py`; it takes no part in the verdict). `detectable`: "
        "the smallest effect the row's verdict reports with 80 % power at its n and noise "
        "(`experiments/claims/power.py`, method §11.2); a row whose `detectable` lies beyond "
        "its cut-off says so in its reason. Each offset and IAE row by setpoint level: "
        "`results/claims_by_level.csv`. The table of "
        "claims as data (statement, the paper's words, metric, comparison, threshold and "
        "where it comes from, rule) is `experiments/claims/table/`.",
        "",
        markdown_table(df, cols),
        "",
    ]
    return "\n".join(parts)
