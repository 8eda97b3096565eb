"""Yardsticks: how close adaptive NLGPC (and GPC) come to the best achievable.

Two floors per difference-equation model (models 1–4), both with the plant's true
parameters and Table 1's horizons (N1 = 2, N2 = 3, Nu = 1):

- ``nlgpc_fixed``: NLGPC with ``estimator=fixed`` (no estimation error);
- ``nmpc``: the nonlinear MPC of :mod:`nlgpc.controllers.nmpc` (``controller=nmpc``),
  which optimises u itself inside the bounds, Δu weight λ = 1e-4 as GPC's.

Adaptive NLGPC (Table 1, ``experiment=fig1/3/5/7``) and adaptive GPC (Table 1's
λ = 1e-4, ``fig2/4/6`` and ``model4_gpc``) are run on the same seeds, with the paper's
equation noise (σ² = 1e-3, :data:`N_SEEDS` seeds) and without (``plant.noise_var=0``:
every seed gives the same run, so one seed). The measure is the post-start-up IAE
(:mod:`experiments.post`); a ratio is the median over seeds of the paired ratio
``IAE(controller) / IAE(floor)`` (inf when the controller went unstable, so a median
ratio is inf when more than half the seeds did).

    python -m experiments.yardsticks      # writes results/yardsticks.csv

Time: about 37 s of CPU time (the NMPC runs one seed at a time, ~0.2 s per run).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.batch import run_experiment_batch
from experiments.build import build
from experiments.compose import compose_config
from experiments.io import RESULTS, write_csv
from experiments.post import finite_median, post_metrics

N_SEEDS = 20  # noisy runs: seeds 0 … 19
NOISE_VAR = 1e-3  # A1: the paper's equation-noise variance (the plants' default)

PRESETS = {  # model → (adaptive NLGPC preset, adaptive GPC preset), Table 1's tuning
    "model1": ("fig1", "fig2"),
    "model2": ("fig3", "fig4"),
    "model3": ("fig5", "fig6"),
    "model4": ("fig7", "model4_gpc"),
}


def _iae(overrides: Sequence[str], seeds: Sequence[int]) -> pd.DataFrame:
    """Post-start-up metrics per seed of one configuration (one batch)."""
    return post_metrics(run_experiment_batch(build(compose_config(list(overrides))), seeds))


def model_rows(model: str, noise: bool, seeds: Sequence[int]) -> list[dict[str, object]]:
    """The rows of one model and noise setting: one per controller, ratios to both floors."""
    nl, gp = PRESETS[model]
    nv = NOISE_VAR if noise else 0.0
    noise_ov = [f"plant.noise_var={nv!r}"]
    runs = {
        "nlgpc_adaptive": _iae([f"experiment={nl}", *noise_ov], seeds),
        "gpc_adaptive": _iae([f"experiment={gp}", *noise_ov], seeds),
        "nlgpc_fixed": _iae([f"experiment={nl}", "estimator=fixed", *noise_ov], seeds),
        "nmpc": _iae([f"plant={model}", "controller=nmpc", "estimator=fixed", *noise_ov], seeds),
    }
    rows = []
    for name, m in runs.items():
        iae = m["iae_post"].to_numpy(dtype=float)
        row: dict[str, object] = {
            "model": model,
            "noise": noise,
            "noise_var": nv,
            "controller": name,
            "seeds": len(seeds),
            "unstable_frac": float(m["unstable"].mean()),
            "median_iae_post": finite_median(iae),
            "median_offset_post": finite_median(m["offset_post"]),
        }
        for floor in ("nlgpc_fixed", "nmpc"):
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio = iae / runs[floor]["iae_post"].to_numpy(dtype=float)
            row[f"ratio_to_{floor}"] = finite_median(ratio)
        rows.append(row)
    return rows


def yardsticks(seeds: Sequence[int] = range(N_SEEDS)) -> pd.DataFrame:
    """Every model, with noise (``seeds``) and without (the first seed)."""
    seeds = list(seeds)
    rows = []
    for model in PRESETS:
        rows += model_rows(model, True, seeds)
        rows += model_rows(model, False, seeds[:1])
    return pd.DataFrame(rows)


def main(seeds: Sequence[int] = range(N_SEEDS), results: Path = RESULTS) -> pd.DataFrame:
    """Write ``results/yardsticks.csv``; return it."""
    t0 = time.perf_counter()
    df = yardsticks(seeds)
    write_csv(df, Path(results) / "yardsticks.csv")
    print(f"yardsticks: {len(df)} rows in {time.perf_counter() - t0:.1f} s")
    print(df.to_string(index=False))
    return df


if __name__ == "__main__":
    main()
