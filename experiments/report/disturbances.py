"""Section "Disturbances": the C5 rows of ``claims.csv``, their root-rule reading in
``multiverse.csv``, the floors and medians of ``disturbances.csv``."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from ..claims.disturbance import row_id
from ..claims.scenarios import SCENARIOS
from ..claims.table import BEYOND
from .causes import cause_lines
from .format import figure_lines, markdown_table
from .inputs import read_input
from .verdicts import passes, robust_cell, verdict_cell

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
    parts = [
        "## Disturbances (C5 beyond model error)",
        "",
        "An unmeasured output step, a slow drift of the nonlinear gain B₂ up and down, and "
        "a feed-temperature step on the CSTR (method §10.1). The verdicts are the claims "
        "table's (`results/claims.csv`, over the claims' seeds, one run for the noise-free "
        "CSTR): per seed, stable with the disturbance and the largest |offset| of the "
        "segments after it, beyond the *floor*, within τ. The floor is the smallest offset "
        "any constant input within the bounds can reach after the disturbance, from the "
        "plant's steady-state map (X4 of method §11.1; the multiverse also judges against "
        "zero). NLGPC and GPC get the same test; the column `root rule nearest (A14)` is the "
        "same row under the multiverse's A14 reading.",
        "",
    ]
    if table is not None:
        parts += [markdown_table(table), ""]
    parts += cause_lines(results_dir, ("cstr_ti_root_rule", "load_root_rule_model2",
                                        "load_estimates_model2"))  # fmt: skip
    if dist is not None:
        parts += [
            f"The study's own runs ({int(dist['seeds'].max())} seeds; `results/disturbances.csv`, "
            "`make studies`) draw the figure; its medians, without a verdict:",
            "",
            markdown_table(
                dist,
                [
                    c
                    for c in (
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
                    )
                    if c in dist.columns
                ],
            ),
            "",
        ]
    return "\n".join(
        parts + figure_lines(figures_dir, report_dir, "disturbances", DISTURBANCES_CAPTION)
    )
