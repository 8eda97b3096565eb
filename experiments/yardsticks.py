"""Yardsticks: how close adaptive NLGPC (and GPC) come to the best achievable.

Two floors per difference-equation model (models 1–4), both with the plant's true
parameters and Table 1's horizons (N1 = 2, N2 = 3, Nu = 1):

- ``nlgpc_fixed``: NLGPC with ``estimator=fixed`` (no estimation error);
- ``nmpc``: the nonlinear MPC of :mod:`nlgpc.controllers.nmpc` (``controller=nmpc``),
  which optimises u itself inside the bounds, Δu weight λ = 1e-4 as GPC's.

Adaptive NLGPC (Table 1, ``experiment=fig1/3/5/7``) and adaptive GPC are run on the
same seeds: GPC at Table 1's λ = 1e-4 (``fig2/4/6`` and ``model4_gpc``; it leaves the
envelope on models 2–4, so its ratios there are inf) and, as ``gpc_adaptive_lam1``,
the same presets at the heavily penalised λ = 1, the best λ of the claims' λ sweep on
models 2–4 (the ``model<k>_gpc_lam1`` presets and
:data:`experiments.disturbances.GPC_OVERRIDES` make the same choice; model 1 gets the
row too so that every model has the same rows). Each is run with the paper's equation
noise (σ² = 1e-3, :data:`N_SEEDS` seeds) and without (``plant.noise_var=0``: every
seed gives the same run, so one seed). The measure is the post-start-up IAE
(:mod:`experiments.post`). Per seed the *paired ratio* is
``IAE(controller) / IAE(floor)`` on that seed (inf when the controller went unstable,
NaN, left out, when the floor did); ``ratio_to_<floor>`` is its median over seeds and
``ratio_to_<floor>_q10`` / ``_q90`` its 10 % and 90 % quantiles
(:func:`experiments.claims.rows.quantile`, which keeps inf: a q90 is inf when more than
10 % of the seeds went unstable, a median when more than half did).

    python -m experiments.yardsticks      # results/yardsticks.csv, figures/yardsticks.{png,pdf}

Time: measured 26 s and 31 s wall in two runs on 2 cores at load ~3 (the NMPC runs one
seed at a time, ~0.2 s per run; the GPC and NLGPC runs are batches). ``make studies``
as a whole: 91 s wall.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.batch import run_experiment_batch
from experiments.build import build
from experiments.claims.rows import quantile
from experiments.compose import compose_config
from experiments.io import FIGURES, RESULTS, write_csv
from experiments.post import finite_median, post_metrics

N_SEEDS = 20  # noisy runs: seeds 0 … 19
NOISE_VAR = 1e-3  # A1: the paper's equation-noise variance (the plants' default)
GPC_LAM1 = 1.0  # the heavily penalised GPC of the claims' λ sweep (module docstring)

PRESETS = {  # model → (adaptive NLGPC preset, adaptive GPC preset), Table 1's tuning
    "model1": ("fig1", "fig2"),
    "model2": ("fig3", "fig4"),
    "model3": ("fig5", "fig6"),
    "model4": ("fig7", "model4_gpc"),
}
FLOORS = ("nmpc", "nlgpc_fixed")
ADAPTIVE = {  # the controllers measured against the floors, and their figure labels
    "nlgpc_adaptive": "NLGPC",
    "gpc_adaptive": "GPC λ=1e-4",
    "gpc_adaptive_lam1": "GPC λ=1",
}
UNSTABLE = "unstable"  # the figure's label of an entry whose median ratio is inf


def _iae(overrides: Sequence[str], seeds: Sequence[int]) -> pd.DataFrame:
    """Post-start-up metrics per seed of one configuration (one batch); ``attrs["lam"]``
    is the run's ``controller.lam``."""
    cfg = compose_config(list(overrides))
    df = post_metrics(run_experiment_batch(build(cfg), seeds))
    df.attrs["lam"] = float(cfg.controller.lam)
    return df


def paired_ratio(iae: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """Per seed ``iae / floor``: inf where the controller was unstable (``iae`` inf),
    NaN where the floor was (no yardstick on that seed)."""
    iae, floor = np.asarray(iae, dtype=float), np.asarray(floor, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = iae / floor
    return np.where(np.isfinite(floor), r, np.nan)


def model_rows(model: str, noise: bool, seeds: Sequence[int]) -> list[dict[str, object]]:
    """The rows of one model and noise setting: one per controller, ratios to both floors."""
    nl, gp = PRESETS[model]
    nv = NOISE_VAR if noise else 0.0
    noise_ov = [f"plant.noise_var={nv!r}"]
    runs = {
        "nlgpc_adaptive": _iae([f"experiment={nl}", *noise_ov], seeds),
        "gpc_adaptive": _iae([f"experiment={gp}", *noise_ov], seeds),
        "gpc_adaptive_lam1": _iae(
            [f"experiment={gp}", f"controller.lam={GPC_LAM1!r}", *noise_ov], seeds
        ),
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
            "lam": m.attrs["lam"],  # controller.lam as run (λ on x for NLGPC, on Δu else)
            "seeds": len(seeds),
            "unstable_frac": float(m["unstable"].mean()),
            "median_iae_post": finite_median(iae),
            "median_offset_post": finite_median(m["offset_post"]),
        }
        for floor in ("nlgpc_fixed", "nmpc"):
            ratio = paired_ratio(iae, runs[floor]["iae_post"].to_numpy(dtype=float))
            row[f"ratio_to_{floor}"] = finite_median(ratio)
            row[f"ratio_to_{floor}_q10"] = quantile(list(ratio), 0.1)
            row[f"ratio_to_{floor}_q90"] = quantile(list(ratio), 0.9)
        rows.append(row)
    return rows


def yardsticks(
    seeds: Sequence[int] = range(N_SEEDS), models: Sequence[str] = tuple(PRESETS)
) -> pd.DataFrame:
    """Every model of ``models``, with noise (``seeds``) and without (the first seed)."""
    seeds = list(seeds)
    rows = []
    for model in models:
        rows += model_rows(model, True, seeds)
        rows += model_rows(model, False, seeds[:1])
    return pd.DataFrame(rows)


def plot_data(df: pd.DataFrame) -> pd.DataFrame:
    """What the figure draws: one row per model, floor, adaptive controller and noise
    setting with the median ratio, its 10–90 % whiskers and a ``label`` that is
    ``"unstable"`` where the median is inf (more than half the seeds unstable)."""
    rows = []
    for _, r in df[df["controller"].isin(list(ADAPTIVE))].iterrows():
        for floor in FLOORS:
            med = float(r[f"ratio_to_{floor}"])
            rows.append(
                {
                    "model": r["model"],
                    "floor": floor,
                    "controller": r["controller"],
                    "noise": bool(r["noise"]),
                    "seeds": int(r["seeds"]),
                    "unstable_frac": float(r["unstable_frac"]),
                    "median": med,
                    "q10": float(r[f"ratio_to_{floor}_q10"]),
                    "q90": float(r[f"ratio_to_{floor}_q90"]),
                    "label": UNSTABLE if math.isinf(med) else "",
                }
            )
    return pd.DataFrame(rows)


def draw(df: pd.DataFrame):  # type: ignore[no-untyped-def]  # matplotlib Figure
    """Rows = floor (NMPC, NLGPC with the true parameters), columns = model: per adaptive
    controller the median paired ratio with noise (filled, 10–90 % whiskers) and without
    (open); log y, a line at 1. An inf median is drawn at the top edge as a triangle and
    labelled "unstable" with its unstable fraction; an inf q90 whisker runs to the top."""
    import matplotlib.pyplot as plt

    from experiments.figures import STYLE

    data = plot_data(df)
    models = list(dict.fromkeys(data["model"]))
    finite = data[["median", "q10", "q90"]].to_numpy(dtype=float)
    finite = finite[np.isfinite(finite) & (finite > 0)]
    lo = min(0.5, float(finite.min()) / 1.15) if finite.size else 0.5
    hi = max(2.0, float(finite.max()) * 1.15) if finite.size else 2.0
    top = hi * 1.6  # where an unstable entry is drawn, above every finite one
    ctl = list(ADAPTIVE)
    colors = {
        "nlgpc_adaptive": "#1f4e9c",
        "gpc_adaptive": "#b2182b",
        "gpc_adaptive_lam1": "#e08214",
    }
    titles = {"nmpc": "IAE / IAE(NMPC, true model)", "nlgpc_fixed": "IAE / IAE(NLGPC, true θ)"}
    with plt.style.context(STYLE):
        fig, axes = plt.subplots(
            len(FLOORS), len(models), figsize=(2.6 * len(models) + 0.6, 5.8), sharey=True,
            squeeze=False,
        )  # fmt: skip
        for i, floor in enumerate(FLOORS):
            for j, model in enumerate(models):
                ax = axes[i, j]
                ax.set_yscale("log")
                ax.axhline(1.0, color="0.3", lw=0.8, ls="--", zorder=1)
                for k, name in enumerate(ctl):
                    for noise, dx, fill in ((True, -0.14, True), (False, 0.14, False)):
                        sel = data[
                            (data["model"] == model)
                            & (data["floor"] == floor)
                            & (data["controller"] == name)
                            & (data["noise"] == noise)
                        ]
                        if sel.empty:
                            continue
                        r = sel.iloc[0]
                        x, c = k + dx, colors[name]
                        face = c if fill else "white"
                        if r["label"] == UNSTABLE:
                            ax.plot(x, top, "^", ms=6, color=c, mfc=face, clip_on=False, zorder=3)
                            ax.text(
                                x, top / 1.12, f"{UNSTABLE}\n{r['unstable_frac']:.0%}",
                                ha="center", va="top", fontsize=5.5, color=c, rotation=90,
                                gid="unstable",
                            )  # fmt: skip
                            continue
                        q10, q90 = r["q10"], min(r["q90"], top)
                        if noise and r["seeds"] > 1:
                            ax.plot([x, x], [q10, q90], color=c, lw=1.0, zorder=2)
                            if math.isinf(r["q90"]):
                                ax.plot(x, top, "^", ms=3, color=c, clip_on=False)
                        ax.plot(x, r["median"], "o", ms=5, color=c, mfc=face, zorder=3)
                ax.set_ylim(lo, top * 1.25)
                ax.set_xlim(-0.6, len(ctl) - 0.4)
                ax.set_xticks(range(len(ctl)))
                ax.set_xticklabels([ADAPTIVE[n] for n in ctl], fontsize=7, rotation=20)
                ax.grid(axis="x", visible=False)
                if i == 0:
                    ax.set_title(model)
                if j == 0:
                    ax.set_ylabel(titles[floor], fontsize=8)
        grey = {"color": "0.3", "ls": ""}
        handles = [
            plt.Line2D([], [], marker="o", label="noise σ²=1e-3: median, 10–90 % of seeds", **grey),
            plt.Line2D([], [], marker="o", mfc="white", label="no noise (one run)", **grey),
            plt.Line2D([], [], marker="^", label="unstable: median inf (% of seeds)", **grey),
            plt.Line2D([], [], ls="--", color="0.3", label="ratio 1: as good as the floor"),
        ]
        fig.legend(handles=handles, loc="lower center", ncols=4, fontsize=7)
        n = int(data.loc[data["noise"], "seeds"].max()) if data["noise"].any() else 1
        fig.suptitle(
            "Yardsticks: adaptive controllers' post-start-up IAE over a floor "
            f"(paired per seed, {n} seeds)"
        )
        fig.subplots_adjust(left=0.09, right=0.985, top=0.9, bottom=0.15, wspace=0.08, hspace=0.35)
    return fig


def main(
    seeds: Sequence[int] = range(N_SEEDS),
    results: Path = RESULTS,
    figures: Path = FIGURES,
    models: Sequence[str] = tuple(PRESETS),
) -> pd.DataFrame:
    """Write ``results/yardsticks.csv`` and ``figures/yardsticks.{png,pdf}``; return the table."""
    from experiments.figures import save

    t0 = time.perf_counter()
    df = yardsticks(seeds, models)
    write_csv(df, Path(results) / "yardsticks.csv")
    save(draw(df), "yardsticks", Path(figures))
    print(df.to_string(index=False))
    print(f"yardsticks: {len(df)} rows and the figure in {time.perf_counter() - t0:.1f} s wall")
    return df


if __name__ == "__main__":
    from experiments.entry import command

    command(main)
