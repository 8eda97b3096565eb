"""GPC "after much tuning": a stability / performance map of adaptive GPC on models 2–4.

The paper says GPC keeps a persistent offset on models 2 and 3 "after much tuning".
This module maps adaptive GPC over a grid of tunings (:data:`GRID`) on models 2, 3
and 4, :data:`N_SEEDS` seeds each, with the batched engine (one batch per model and
structural tuning, λ and the forgetting factor varying per member; for Nu = 2, whose
bounded QP the engine runs seed by seed, one batch per λ), and compares the
best tuning per model with NLGPC at Table 1's tuning on the same seeds.

    python -m experiments.studies.tuning_map      # writes the files below

Time: 418 tunings × 20 seeds per model; measured 52 s wall on 2 cores at load ~3 (the
test suite running beside it), about half of it the Nu = 2 sub-grid (:data:`GRID_NU2`).

Writes ``results/gpc_tuning_map.csv``, ``results/gpc_best_vs_nlgpc.csv``,
``results/gpc_tuning_frontier.csv`` (:func:`frontier`; their columns: docs/data.md) and
``figures/gpc_tuning_map.{png,pdf}``.
The best tuning is the one with the lowest median post-start-up IAE among the tunings
that kept every seed stable (:func:`best_tunings`); ties go to the first in grid order.
"""

from __future__ import annotations

import functools
import itertools
import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml
from omegaconf import DictConfig

from ..app.batch import run_experiment_batch
from ..app.build import build
from ..app.compose import compose_config
from ..app.entry import command, worker_pool
from ..app.io import FIGURES, RESULTS, write_csv
from ..app.post import finite_median, post_metrics
from ..app.progress import progress, stage
from ..app.settings import with_values
from ..paper.style import save, styled

log = logging.getLogger("nlgpc")

MODELS = ("model2", "model3", "model4")
NLGPC_PRESET = {"model2": "fig3", "model3": "fig5", "model4": "fig7"}  # Table 1 tuning
JOBS = 2  # worker processes (one model each); the map does not depend on it
N_SEEDS = 20  # seeds 0 … 19 for every tuning (and for NLGPC)

# λ from 1e-4 to 10, log-spaced (two per decade plus the ends).
LAMBDAS = tuple(float(v) for v in np.logspace(-4, 1, 11))


@dataclass(frozen=True)
class Structural:
    """The tunings that change the controller's structure (one batch each)."""

    N2: int
    Nu: int
    T: tuple[float, ...]
    orders: str  # "selected" (§8 order selection), "plant" (the plant's linear part), or "nA,nB"

    def overrides(self) -> list[str]:
        """The config overrides of this tuning."""
        out = [
            f"controller.N2={self.N2}",
            f"controller.Nu={self.Nu}",
            f"controller.T=[{','.join(repr(v) for v in self.T)}]",
        ]
        if self.orders in ("selected", "plant"):
            out.append(f"controller.orders={self.orders}")
        else:
            nA, nB = self.orders.split(",")
            out += [f"controller.model.nA={nA}", f"controller.model.nB=[{nB}]"]
        return out

    def apply(self, base: DictConfig) -> DictConfig:
        """``base`` (a composed GPC config) with this tuning set (a copy; composing is slow)."""
        pairs = (item.split("=", 1) for item in self.overrides())
        return with_values(base, {k: yaml.safe_load(v) for k, v in pairs})


GRID = {
    "N2": (3, 6, 10),
    "Nu": (1,),
    "T": ((1.0,), (1.0, -0.8)),  # no observer, and Clarke's usual T = 1 − 0.8 q^-1
    "orders": ("selected", "plant", "3,2"),
    "forgetting": (1.0, 0.98),  # the paper's "0.98 to unity" (A9)
    "lam": LAMBDAS,
}
"""The Nu = 1 grid: 3 × 2 × 3 × 2 × 11 = 396 tunings per model (vectorised batches)."""

GRID_NU2 = {
    "N2": (6, 10),
    "Nu": (2,),
    "T": ((1.0,),),
    "orders": ("selected",),
    "forgetting": (1.0,),
    "lam": LAMBDAS,
}
"""The Nu = 2 sub-grid: 2 × 11 = 22 tunings per model. GPC with Nu > 1 solves a bounded
QP each sample (method §6.1), which the batched engine runs seed by seed (~0.03 s per
run), so this axis is sampled more coarsely to keep the map near a minute."""


def structurals() -> list[Structural]:
    """Every structural tuning, in grid order (:data:`GRID`, then :data:`GRID_NU2`)."""
    return [
        Structural(*t)
        for g in (GRID, GRID_NU2)
        for t in itertools.product(g["N2"], g["Nu"], g["T"], g["orders"])
    ]


def grid_of(st: Structural) -> dict[str, tuple]:  # type: ignore[type-arg]
    """The grid a structural tuning belongs to (its forgetting factors and λ)."""
    return GRID if st.Nu == 1 else GRID_NU2


def n_tunings() -> int:
    """Tunings per model."""
    return sum(len(grid_of(st)["forgetting"]) * len(grid_of(st)["lam"]) for st in structurals())


@functools.cache
def _base(model: str) -> DictConfig:
    """The composed GPC config of ``model`` (composed once per process: composing is slow)."""
    return compose_config([f"plant={model}", "controller=gpc"])


def run_tuning(model: str, st: Structural, seeds: Sequence[int]) -> list[dict[str, Any]]:
    """The map's rows of one model and structural tuning: every forgetting factor and λ."""
    grid = grid_of(st)
    ff_lam = list(itertools.product(grid["forgetting"], grid["lam"]))
    n = len(seeds)
    cfg = st.apply(_base(model))
    exp = build(cfg)
    if st.Nu == 1:  # one vectorised batch, λ and λ_f per member
        all_seeds = [s for _ in ff_lam for s in seeds]
        ff = np.repeat([f for f, _ in ff_lam], n)
        lam = np.repeat([v for _, v in ff_lam], n)
        pm = post_metrics(run_experiment_batch(exp, all_seeds, lam=lam, forgetting=ff))
    else:  # the QP controller: one batch (seed by seed) per λ and λ_f
        parts = []
        for f, v in ff_lam:
            c = with_values(cfg, {"controller.lam": float(v), "estimator.forgetting": float(f)})
            parts.append(post_metrics(run_experiment_batch(build(c), list(seeds))))
        pm = pd.concat(parts, ignore_index=True)
    rows = []
    for j, (f, v) in enumerate(ff_lam):
        part = pm.iloc[j * n : (j + 1) * n]
        rows.append(
            {
                "model": model,
                "N2": st.N2,
                "Nu": st.Nu,
                "T": " ".join(f"{c:g}" for c in st.T),
                "orders": st.orders,
                "nA": exp.controller.structure.nA,
                "nB": exp.controller.structure.nB[0],
                "forgetting": f,
                "lam": v,
                "seeds": n,
                "unstable_frac": float(part["unstable"].mean()),
                "median_iae_post": finite_median(part["iae_post"]),
                "median_offset_post": finite_median(part["offset_post"]),
            }
        )
    return rows


def _task(args: tuple[str, Structural, list[int]]) -> list[dict[str, Any]]:
    return run_tuning(*args)


def tuning_map(seeds: Sequence[int] = range(N_SEEDS), jobs: int = JOBS) -> pd.DataFrame:
    """The whole map: :func:`run_tuning` for each of :data:`MODELS` and tuning, ``jobs`` processes.

    Each model's numbers depend only on its seeds, so the map is the same for any ``jobs``.
    """
    tasks = [(m, st, list(seeds)) for m in MODELS for st in structurals()]
    desc = "tuning map: tunings"
    if jobs <= 1:
        parts = [_task(t) for t in progress(tasks, desc=desc)]
    else:
        with worker_pool(jobs) as pool:
            parts = list(progress(pool.map(_task, tasks), total=len(tasks), desc=desc))
    return pd.DataFrame([r for p in parts for r in p])


TUNING_COLUMNS = ["N2", "Nu", "T", "orders", "forgetting", "lam"]


def best_tunings(df: pd.DataFrame) -> pd.DataFrame:
    """Per model, the best tuning: the lowest median post-start-up IAE among the tunings
    with no unstable seed (first in grid order on a tie).

    A tuning that loses some seeds can have a lower *median* IAE, but a controller that
    goes unstable on a fifth of its runs is not a good tuning; if no tuning keeps every
    seed stable, the lowest median over all tunings is taken (``best_rule`` says which).
    """
    out = []
    for _, g in df.groupby("model", sort=True):
        stable = g[g["unstable_frac"] == 0]
        rule = "lowest median IAE_post, no unstable seed"
        if stable.empty:
            stable, rule = g, "lowest median IAE_post (no tuning kept every seed stable)"
        iae = stable["median_iae_post"].to_numpy(dtype=float)
        row = stable.iloc[int(np.argmin(np.where(np.isnan(iae), np.inf, iae)))].copy()
        row["best_rule"] = rule
        out.append(row)
    return pd.DataFrame(out).reset_index(drop=True)


UNSTABLE_CAPS = (0.0, 0.05, 0.1, 0.25, 0.5)  # the frontier's allowed unstable fractions


def frontier(df: pd.DataFrame, caps: Sequence[float] = UNSTABLE_CAPS) -> pd.DataFrame:
    """Per model and cap: the tuning with the lowest median IAE_post among those whose
    unstable fraction is at most the cap (the price in lost seeds of a lower IAE).

    :func:`best_tunings` is the cap 0 row. A median over seeds ignores up to half of
    them going unstable, so a lower median bought with lost seeds shows here, not there.
    Columns: ``model``, ``max_unstable_frac`` (the cap), the tuning columns,
    ``unstable_frac``, ``median_iae_post``, ``median_offset_post``, ``n_tunings`` (how
    many tunings meet the cap).
    """
    rows = []
    for model, g in df.groupby("model", sort=True):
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


def best_vs_nlgpc(best: pd.DataFrame, seeds: Sequence[int] = range(N_SEEDS)) -> pd.DataFrame:
    """The best GPC tuning per model against NLGPC at Table 1's tuning, same seeds."""
    rows = []
    for _, b in progress(list(best.iterrows()), desc="tuning map: best GPC against NLGPC"):
        model = b["model"]
        st = Structural(int(b["N2"]), int(b["Nu"]), tuple(float(c) for c in b["T"].split()),
                        str(b["orders"]))  # fmt: skip
        lam, ff = float(b["lam"]), float(b["forgetting"])
        over = [f"controller.lam={lam!r}", f"estimator.forgetting={ff!r}"]
        gp_cfg = compose_config([f"plant={model}", "controller=gpc", *st.overrides(), *over])
        gp = post_metrics(run_experiment_batch(build(gp_cfg), list(seeds)))
        nl_exp = build(compose_config([f"experiment={NLGPC_PRESET[model]}"]))
        nl = post_metrics(run_experiment_batch(nl_exp, list(seeds)))
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = nl["iae_post"].to_numpy() / gp["iae_post"].to_numpy()
        rows.append(
            {
                "model": model,
                **{f"gpc_{c}": b[c] for c in TUNING_COLUMNS},
                "best_rule": b["best_rule"],
                "seeds": len(seeds),
                "gpc_unstable_frac": float(gp["unstable"].mean()),
                "gpc_median_iae_post": finite_median(gp["iae_post"]),
                "gpc_median_offset_post": finite_median(gp["offset_post"]),
                "nlgpc_unstable_frac": float(nl["unstable"].mean()),
                "nlgpc_median_iae_post": finite_median(nl["iae_post"]),
                "nlgpc_median_offset_post": finite_median(nl["offset_post"]),
                "median_iae_ratio_nlgpc_gpc": finite_median(ratio),
            }
        )
    return pd.DataFrame(rows)


def draw(df: pd.DataFrame):  # type: ignore[no-untyped-def]  # matplotlib Figure
    """One panel per model: rows = structural tunings × forgetting, columns = λ.

    Colour: log10 of the median post-start-up IAE; a cell where more than half the
    seeds went unstable is black (its median is infinite); a white dot marks a cell
    with some (but at most half) unstable seeds.
    """
    import matplotlib.pyplot as plt

    keys = ["N2", "Nu", "T", "orders", "forgetting"]
    with styled():
        fig, axes = plt.subplots(1, len(MODELS), figsize=(11, 9), sharey=True)
        finite = df["median_iae_post"].replace(math.inf, np.nan)
        vmin, vmax = np.log10(finite.min()), np.log10(finite.max())
        cmap = plt.get_cmap("viridis").copy()
        cmap.set_bad("black")
        im = None
        labels: list[str] = []
        for ax, model in zip(axes, MODELS, strict=True):
            g = df[df["model"] == model]
            piv = g.pivot_table(index=keys, columns="lam", values="median_iae_post", sort=False)
            unst = g.pivot_table(index=keys, columns="lam", values="unstable_frac", sort=False)
            z = np.log10(piv.to_numpy(dtype=float))
            z[~np.isfinite(z)] = np.nan
            im = ax.imshow(z, aspect="auto", cmap=cmap, vmin=vmin, vmax=vmax,
                           interpolation="nearest")  # fmt: skip
            some = (unst.to_numpy() > 0) & (unst.to_numpy() <= 0.5)
            r, c = np.nonzero(some)
            ax.plot(c, r, "o", ms=2, color="white", mew=0)
            ax.set_xticks(range(len(piv.columns)))
            ax.set_xticklabels([f"{v:.0e}" for v in piv.columns], rotation=90, fontsize=6)
            ax.grid(False)
            ax.set_title(model)
            ax.set_xlabel("λ (weight on Δu)")
            labels = [
                f"N2={a} Nu={b} T={t} ord={o} ff={f:g}" for a, b, t, o, f in piv.index.tolist()
            ]
        axes[0].set_yticks(range(len(labels)))
        axes[0].set_yticklabels(labels, fontsize=4)
        fig.subplots_adjust(left=0.2)
        fig.colorbar(im, ax=axes, shrink=0.6, label="log10 median post-start-up IAE")
        fig.suptitle(
            f"Adaptive GPC tuning map ({N_SEEDS} seeds per cell; black: > half unstable, "
            "dot: some unstable)"
        )
    return fig


def main(
    seeds: Sequence[int] = range(N_SEEDS),
    results: Path = RESULTS,
    figures: Path = FIGURES,
    jobs: int = JOBS,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Run the map, write its CSVs and figure; return ``(map, best vs NLGPC)``."""
    t0 = time.perf_counter()
    df = tuning_map(seeds, jobs)
    cmp = best_vs_nlgpc(best_tunings(df), seeds)
    write_csv(df, Path(results) / "gpc_tuning_map.csv")
    write_csv(cmp, Path(results) / "gpc_best_vs_nlgpc.csv")
    write_csv(frontier(df), Path(results) / "gpc_tuning_frontier.csv")
    with stage("tuning map: drawing the figure"):
        save(draw(df), "gpc_tuning_map", Path(figures))
    log.info("tuning map: %d rows in %.1f s", len(df), time.perf_counter() - t0)
    print(f"tuning map: {len(df)} rows in {time.perf_counter() - t0:.1f} s")
    print(cmp.to_string(index=False))
    return df, cmp


if __name__ == "__main__":
    command(main)
