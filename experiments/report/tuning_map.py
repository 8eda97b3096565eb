"""Section "GPC tuning map": ``gpc_tuning_map.csv``, ``gpc_best_vs_nlgpc.csv`` and the
frontier of lost seeds against IAE (``gpc_tuning_frontier.csv``, written by the map);
the text is ``templates/tuning_map.md.j2``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .format import figure_lines, render, span
from .inputs import read_input

BEST_COLUMNS = (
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
)  # gpc_best_vs_nlgpc.csv's columns shown
FRONTIER_COLUMNS = (
    "model",
    "max_unstable_frac",
    "tuning",
    "unstable_frac",
    "median_iae_post",
    "nlgpc_median_iae_post",
    "nlgpc_unstable_frac",
    "n_tunings",
)  # gpc_tuning_frontier.csv's, with NLGPC beside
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
    fr = read_input(rd / "gpc_tuning_frontier.csv")
    frontier = None if fr is None else _frontier(fr, best)
    return render(
        "tuning_map.md.j2",
        counts=counts,
        ratio=span(ratio),
        below=below,
        models=len(best),
        best=best,
        best_columns=BEST_COLUMNS,
        frontier=None if frontier is None else frontier[0],
        first=None if frontier is None else frontier[1],
        frontier_columns=FRONTIER_COLUMNS,
        figure=figure_lines(figures_dir, report_dir, "gpc_tuning_map", TUNING_MAP_CAPTION),
    )


def _frontier(fr: pd.DataFrame, best: pd.DataFrame) -> tuple[pd.DataFrame, str] | None:
    """The price of a lower GPC IAE in lost seeds, from the frontier's CSV ``fr``
    (``results/gpc_tuning_frontier.csv``, written by the tuning map): the frontier with
    NLGPC beside it, and where GPC first reaches NLGPC (None: an empty frontier)."""
    if fr.empty:
        return None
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
    return fr, first
