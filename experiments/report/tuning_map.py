"""Section "GPC tuning map": ``gpc_tuning_map.csv``, ``gpc_best_vs_nlgpc.csv`` and the
frontier of lost seeds against IAE, computed here from the map."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from .format import figure_lines, markdown_table, span
from .inputs import read_input

TUNING_MAP_CAPTION = (
    "Per model, rows = structural tuning × forgetting, columns = λ; colour: median "
    "post-start-up IAE; black: more than half the seeds unstable."
)


def tuning_map_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """GPC over a grid of tunings (``experiments.studies.tuning_map``), the best against NLGPC."""
    rd = Path(results_dir)
    best = read_input(rd / "gpc_best_vs_nlgpc.csv")
    tmap = read_input(rd / "gpc_tuning_map.csv")
    if best is None or tmap is None:
        return ""
    per_model = tmap.groupby("model").size()
    stable = tmap[tmap["unstable_frac"] == 0].groupby("model").size()
    counts = ", ".join(f"{m}: {int(stable.get(m, 0))} of {int(n)}" for m, n in per_model.items())
    ratio = best["median_iae_ratio_nlgpc_gpc"].astype(float)
    below = best.loc[ratio < 1, "model"].tolist()
    parts = [
        '## GPC tuning map: "after much tuning"',
        "",
        "The paper: “Even after much tuning of the GPC a persistent offset (due to the "
        "second-order input nonlinearity) was experienced”. Adaptive GPC over a grid of "
        "tunings (λ, N2, Nu, the T filter, forgetting, the model orders) on models 2–4 "
        "(method §10.1, `make studies`; `results/gpc_tuning_map.csv`). Tunings with every "
        f"seed stable, per model: {counts}. The best of them (lowest median post-start-up "
        "IAE) against NLGPC at Table 1's tuning on the same seeds "
        "(`results/gpc_best_vs_nlgpc.csv`): NLGPC's median IAE over the best GPC's is "
        f"{span(ratio)} (below 1, NLGPC better, on {len(below)} of {len(best)} models"
        f"{': ' + ', '.join(below) if below else ''}).",
        "",
        markdown_table(
            best,
            [
                "model",
                "gpc_lam",
                "gpc_N2",
                "gpc_Nu",
                "gpc_T",
                "gpc_orders",
                "gpc_forgetting",
                "seeds",
                "gpc_median_iae_post",
                "gpc_median_offset_post",
                "nlgpc_median_iae_post",
                "median_iae_ratio_nlgpc_gpc",
            ],
        ),
        "",
    ]
    parts += _frontier_lines(tmap, best)
    return "\n".join(
        parts + figure_lines(figures_dir, report_dir, "gpc_tuning_map", TUNING_MAP_CAPTION)
    )


UNSTABLE_CAPS = (0.0, 0.05, 0.1, 0.25, 0.5)  # the frontier's allowed unstable fractions
TUNING_COLUMNS = ("N2", "Nu", "T", "orders", "forgetting", "lam")  # a tuning's columns in the map


def frontier(tmap: pd.DataFrame, caps: Sequence[float] = UNSTABLE_CAPS) -> pd.DataFrame:
    """Per model and cap: the tuning of ``gpc_tuning_map.csv`` with the lowest median
    IAE_post among those whose unstable fraction is at most the cap (the price in lost
    seeds of a lower IAE). The cap 0 row is the map's best tuning (``gpc_best_vs_nlgpc.csv``).

    Columns: ``model``, ``max_unstable_frac`` (the cap), the tuning columns,
    ``unstable_frac``, ``median_iae_post``, ``median_offset_post``, ``n_tunings`` (how many
    tunings meet the cap).
    """
    rows = []
    for model, g in tmap.groupby("model", sort=True):
        for cap in caps:
            ok = g[g["unstable_frac"] <= cap + 1e-12]
            iae = ok["median_iae_post"].to_numpy(dtype=float)
            if ok.empty or not np.isfinite(iae).any():
                continue
            r = ok.iloc[int(np.argmin(np.where(np.isfinite(iae), iae, np.inf)))]
            rows.append(
                {
                    "model": model,
                    "max_unstable_frac": cap,
                    **{c: r[c] for c in TUNING_COLUMNS},
                    "unstable_frac": float(r["unstable_frac"]),
                    "median_iae_post": float(r["median_iae_post"]),
                    "median_offset_post": float(r["median_offset_post"]),
                    "n_tunings": len(ok),
                }
            )
    return pd.DataFrame(rows)


def _frontier_lines(tmap: pd.DataFrame, best: pd.DataFrame) -> list[str]:
    """The price of a lower GPC IAE in lost seeds (:func:`frontier` of the map)."""
    fr = frontier(tmap)
    if fr.empty:
        return []
    nl = dict(zip(best["model"], best["nlgpc_median_iae_post"].astype(float), strict=True))
    nl_unst = dict(zip(best["model"], best["nlgpc_unstable_frac"].astype(float), strict=True))
    fr = fr.assign(
        tuning=[
            f"λ={r['lam']:.3g}, N2={int(r['N2'])}, Nu={int(r['Nu'])}, T={r['T']}, "
            f"{r['orders']}, ff={r['forgetting']:g}"
            for _, r in fr.iterrows()
        ],
        nlgpc_median_iae_post=[nl.get(m, np.nan) for m in fr["model"]],
        nlgpc_unstable_frac=[nl_unst.get(m, np.nan) for m in fr["model"]],
    )
    beats = fr[fr["median_iae_post"] <= fr["nlgpc_median_iae_post"]]
    if beats.empty:
        first = "at no allowed unstable fraction does the best GPC reach NLGPC's median IAE"
    else:
        at = beats.groupby("model")["unstable_frac"].min()  # the fewest seeds lost to get there
        first = (
            "the smallest unstable fraction at which GPC's median IAE reaches NLGPC's: "
            + ", ".join(
                f"{m} {u:.0%} of the seeds (NLGPC at Table 1: {nl_unst.get(m, np.nan):.0%})"
                for m, u in at.items()
            )
        )
    return [
        "A median over seeds hides up to half of them going unstable. The best tuning per "
        "allowed unstable fraction (`experiments/studies/tuning_map.py::frontier`) shows what a "
        f"lower median costs in lost seeds; {first}:",
        "",
        markdown_table(
            fr,
            [
                "model",
                "max_unstable_frac",
                "tuning",
                "unstable_frac",
                "median_iae_post",
                "nlgpc_median_iae_post",
                "nlgpc_unstable_frac",
                "n_tunings",
            ],
        ),
        "",
    ]
