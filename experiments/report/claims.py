"""Section "The paper's claims, in detail": the whole of ``results/claims.csv``
(``templates/claims.md.j2``)."""

from __future__ import annotations

from pathlib import Path

from ..claims import COLUMNS as CLAIMS_TABLE_COLUMNS
from .format import render
from .inputs import read_input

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
