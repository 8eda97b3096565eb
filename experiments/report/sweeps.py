"""Section "Sweeps": the files of ``results/sweeps/`` and the GPC λ sweep summarised
(``templates/sweeps.md.j2``)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .format import markdown_table, render
from .inputs import read_input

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
