"""Section "The runs at a glance": ``metrics.csv`` and each run's stored config
(``templates/runs.md.j2``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from ..app.io import RESULTS
from ..app.settings import settings
from ..paper.ledger import config_value
from ..paper.registry import EXPERIMENTS
from ..paper.stored import read_config
from .format import render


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
