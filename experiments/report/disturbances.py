"""Section "Disturbances": the C5 rows of ``claims.csv``, their root-rule reading in
``multiverse.csv``, the floors and medians of ``disturbances.csv``
(``templates/disturbances.md.j2``)."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from ..claims.disturbance import row_id
from ..claims.scenarios import SCENARIOS
from ..claims.table import BEYOND
from .causes import cause_lines
from .format import figure_lines, render
from .inputs import read_input
from .verdicts import passes, robust_cell, verdict_cell

DIST_COLUMNS = (
    "scenario",
    "model",
    "controller",
    "disturbance",
    "after",
    "seeds",
    "new_unstable",
    "median_offset_after",
    "median_offset_after_undisturbed",
    "floor_after",
    "threshold",
)  # disturbances.csv's columns shown
DISTURBANCE_CAUSES = ("cstr_ti_root_rule", "load_root_rule_model2", "load_estimates_model2")
DISTURBANCES_CAPTION = (
    "Rows = scenario, columns = model: median output over the seeds and its 10–90 % band "
    "with the disturbance, NLGPC and GPC; the step (dash-dot line) or the drift's ramp "
    "(shaded), and the after region's band w ± τ (green)."
)


def _multiverse_cell(mv: pd.DataFrame | None, claim: str, label: str) -> str:
    """``verdict (n_pass/n)`` of ``claim`` under the multiverse reading ``label``."""
    if mv is None:
        return ""
    m = mv[(mv["claim"] == claim) & ((mv["ledger"] + " " + mv["option"]) == label)]
    if m.empty:
        return ""
    r = m.iloc[0]
    return f"{r['verdict']} ({int(r['n_pass'])}/{int(r['n'])})"


ROOT_RULE_READING = "A14 root_rule=nearest"


def _disturbance_floors(results_dir: Path) -> dict[str, float]:
    """Row id → the floor after the disturbance (``disturbances.csv``'s ``floor_after``: the
    plant's steady-state map, the same for every seed)."""
    dist = read_input(Path(results_dir) / "disturbances.csv")
    if dist is None or "floor_after" not in dist.columns:
        return {}
    by_name = {sc.name: sc for sc in SCENARIOS}
    return {
        row_id(by_name[r["scenario"]], r["model"], r["controller"]): float(r["floor_after"])
        for _, r in dist.iterrows()
        if r["scenario"] in by_name
    }


def disturbance_claims_table(results_dir: Path) -> pd.DataFrame | None:
    """The disturbance rows of claims.csv, both controllers, with their root-rule
    counterfactual (the multiverse's A14 reading) and floor."""
    claims = read_input(Path(results_dir) / "claims.csv")
    if claims is None:
        return None
    rows = claims[claims["claim"].astype(str).str.startswith("C5-")]
    if rows.empty:
        return None
    mv = read_input(Path(results_dir) / "multiverse.csv")
    floors = _disturbance_floors(results_dir)
    out = []
    for _, r in rows.iterrows():
        out.append(
            {
                "row": r["claim"],
                "tests": str(r["statement"]).removeprefix(BEYOND).strip(),
                "n": int(r["n"]),
                "pass": passes(r),
                "median |offset| beyond the floor": r["median"],
                "floor": floors.get(str(r["claim"]), math.nan),
                "verdict (gain_sign)": verdict_cell(r),
                "root rule nearest (A14)": _multiverse_cell(mv, r["claim"], ROOT_RULE_READING),
                "robustness": robust_cell(r),
            }
        )
    return pd.DataFrame(out)


def disturbances_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """Unmeasured disturbances: the claims rows (one verdict per row, claims.csv's), their
    root-rule counterfactual and floor, the study's medians and its figure."""
    dist = read_input(Path(results_dir) / "disturbances.csv")
    table = disturbance_claims_table(results_dir)
    if dist is None and table is None:
        return ""
    return render(
        "disturbances.md.j2",
        table=table,
        causes=cause_lines(results_dir, DISTURBANCE_CAUSES),
        dist=dist,
        seeds=None if dist is None else int(dist["seeds"].max()),
        columns=None if dist is None else [c for c in DIST_COLUMNS if c in dist.columns],
        figure=figure_lines(figures_dir, report_dir, "disturbances", DISTURBANCES_CAPTION),
    )
