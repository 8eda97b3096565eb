"""Constraints beyond the paper (method §6.1): rate limit on model 2, Nu = 1, 2, 3 on 2 and 4,
and Nu = 2, 3 with the rate limit on model 2.

    python -m experiments.studies.constraints [--results results] [--figures figures]

Writes ``results/constraints.csv`` (one metrics row per run, with the case's
``study``, ``du_max`` and ``Nu`` and the largest applied move) and
``figures/constraints_rate.png``, ``figures/constraints_nu.png``. Every run is
one seed-0 run of a preset with command-line overrides, so any row can be
rerun from the CLI (its ``overrides`` column).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from ..app import cache
from ..app.build import build, measure
from ..app.compose import compose_config
from ..app.entry import parse_command
from ..app.io import FIGURES, RESULTS, write_csv
from ..app.progress import progress
from ..app.settings import settings
from ..paper.style import save, styled

DU_MAX = 0.5  # plant units per sample, model 2
NU_N2 = 5  # N2 of the Nu comparison (Nu = 3 needs N2 − N1 + 1 >= 3)
RATE = f"controller.du_max={DU_MAX}"
# (study, label, preset, overrides); fig4: Table 1's λ, unstable without the limit
RATE_CASES = [
    ("rate", label, preset, extra)
    for label, preset in (("NLGPC", "fig3"), ("GPC λ=1", "model2_gpc_lam1"), ("GPC λ=1e-4", "fig4"))
    for extra in ([], [RATE])
]
NU_CASES = [
    ("nu", label, preset, [f"controller.N2={NU_N2}", f"controller.Nu={nu}"])
    for label, preset in (
        ("NLGPC model 2", "fig3"),
        ("NLGPC model 4", "fig7"),
        ("GPC λ=1 model 2", "model2_gpc_lam1"),
        ("GPC model 4", "model4_gpc"),
    )
    for nu in (1, 2, 3)
]
# Nu > 1 together with the rate limit: the accumulated limit of the later moves (method §6.1)
NU_RATE_CASES = [
    ("nu_rate", label, preset, [f"controller.N2={NU_N2}", f"controller.Nu={nu}", RATE])
    for label, preset in (("NLGPC model 2", "fig3"), ("GPC λ=1 model 2", "model2_gpc_lam1"))
    for nu in (2, 3)
]


def _run(cfg: Any) -> tuple[Any, dict[str, Any]]:
    """``(result, metrics row)`` of one seed-0 run."""
    exp = build(cfg)
    res = exp.run()
    row = measure(exp, res)
    u0 = exp.u_init
    row["max_move"] = float(np.abs(np.diff(np.concatenate([[u0], res.u]))).max())
    return res, row


def constraints_study(
    results_dir: Path = RESULTS, figures_dir: Path | None = FIGURES
) -> pd.DataFrame:
    """Run every case, write ``constraints.csv`` and the two figures; return the table.

    ``figures_dir = None`` writes the table only.
    """
    rows, runs, configs = [], {}, []
    cases = RATE_CASES + NU_CASES + NU_RATE_CASES
    for study, label, preset, ov in progress(cases, desc="constraints: cases"):
        cfg = compose_config([f"experiment={preset}", *ov])
        configs.append(OmegaConf.to_yaml(cfg, resolve=True))  # kept by the cache when it is on
        res, row = cache.cached("constraints-case", configs[-1], lambda c=cfg: _run(c))
        s = settings(cfg)
        row = {
            "study": study,
            "case": label,
            "preset": preset,
            "overrides": " ".join(ov),
            "du_max": "" if s.du_max is None else s.du_max,
            "Nu": s.Nu,
            "N2": s.N2,
            **row,
        }
        rows.append(row)
        runs[(study, label, row["du_max"], row["Nu"])] = res
    table = pd.DataFrame(rows)
    write_csv(table, Path(results_dir) / "constraints.csv")
    if figures_dir is None:
        return table
    # the figures follow from the runs, so from their configs (and the code: the cache's key)
    cache.cached_files(
        "constraints-figures", configs, Path(figures_dir), lambda: _draw(runs, figures_dir)
    )
    return table


def _draw(runs: dict, figures_dir: Path) -> list[Path]:
    with styled():
        paths = save(_rate_figure(runs), "constraints_rate", Path(figures_dir))
        paths += save(_nu_figure(runs), "constraints_nu", Path(figures_dir))
    plt.close("all")
    return paths


def _rate_figure(runs: dict) -> plt.Figure:
    labels = list(dict.fromkeys(c[1] for c in RATE_CASES))
    fig, axes = plt.subplots(3, len(labels), sharex=True, figsize=(4.5 * len(labels), 7))
    axes = axes.reshape(3, len(labels))
    for col, label in enumerate(labels):
        res = None
        for du, style in (("", "-"), (DU_MAX, "--")):
            res = runs.get(("rate", label, du, 1), res)
            if ("rate", label, du, 1) not in runs:
                continue
            t = np.arange(res.y.size)
            name = "no rate limit" if du == "" else f"du_max = {du}"
            axes[0, col].plot(t, res.y, style, label=name)
            axes[1, col].step(t, res.u, style, where="post", label=name)
            axes[2, col].step(t, np.diff(np.concatenate([[0.0], res.u])), style, where="post")
        if res is not None:
            axes[0, col].plot(np.arange(res.w.size), res.w, ":", color="0.3", lw=0.8)
        axes[0, col].set_title(f"{label} on model 2")
        axes[2, col].axhline(DU_MAX, color="0.5", lw=0.6)
        axes[2, col].axhline(-DU_MAX, color="0.5", lw=0.6)
        axes[2, col].set_xlabel("sample t")
    axes[0, 0].set_ylabel("y")
    axes[1, 0].set_ylabel("u")
    axes[2, 0].set_ylabel("Δu")
    axes[0, 0].legend()
    fig.tight_layout()
    return fig


def _nu_figure(runs: dict) -> plt.Figure:
    labels = list(dict.fromkeys(c[1] for c in NU_CASES))
    fig, axes = plt.subplots(2, 2, sharex=True, figsize=(9, 6))
    for ax, label in zip(axes.ravel(), labels, strict=False):  # fewer cases: empty panels
        for nu in (1, 2, 3):
            res = runs.get(("nu", label, "", nu))
            if res is not None:
                ax.plot(np.arange(res.y.size), res.y, label=f"Nu = {nu}")
        ax.set_title(f"{label}, N2 = {NU_N2}")
        ax.set_ylabel("y")
    axes[0, 0].legend()
    for ax in axes[1]:
        ax.set_xlabel("sample t")
    fig.tight_layout()
    return fig


def main(argv: Sequence[str] | None = None) -> None:
    """Command-line entry: run the study and print the table's key columns."""
    a = parse_command(__doc__, argv, results="", figures=True)
    table = constraints_study(a.results, a.figures)
    cols = [c for c in ("case", "du_max", "Nu", "iae", "status", "max_move") if c in table]
    print(table[cols].to_string(index=False))


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
