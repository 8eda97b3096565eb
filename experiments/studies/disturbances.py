"""Disturbances beyond model error (claim C5): does NLGPC remove the offset after an
unmeasured load and recover after a drift of the plant? GPC compared.

The scenarios (:data:`experiments.claims.scenarios.SCENARIOS`, one definition with the
claims': an output step, a drift of the nonlinear gain B_2 up and down on models 2–4, a
feed-temperature step on the CSTR), each on the usual setpoint schedule, :data:`N_SEEDS`
seeds, the batched engine. Per run the *offset after* is the largest |steady-state offset|
of the setpoint segments that start once the disturbance has reached its final value
(method §13 windows, :func:`offsets_after`); the same run without the disturbance gives
the reference. ``results/disturbances.csv``: docs/data.md, section (o).

This study gives no verdict: each (scenario, model, controller) is judged once, by the
claims table, over the claims' seeds (``C5-load-model2`` …,
:mod:`experiments.claims.disturbance`). Its rows (:func:`scenario_rows`) are the medians
behind the figure. GPC runs at the tuning of
:data:`experiments.claims.scenarios.GPC_SETTINGS`: Table 1's where that is stable (the
CSTR) and the heavily penalised λ = 1 on models 2–4, where Table 1's λ = 1e-4 leaves the
envelope within a few samples (results/yardsticks.csv).

The figure ``figures/disturbances.{png,pdf}`` (:func:`draw`) is drawn from the same
batches as the table (:func:`run_all`: each configuration is run once).

    python -m experiments.studies.disturbances  # results/disturbances.csv, figures/disturbances.*

Time: measured 13 s wall in ``make studies`` (2 cores at load ~3): 20 batches of 20
seeds and the figure. ``make studies`` as a whole: 91 s wall.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
import yaml

from nlgpc import BatchResult
from nlgpc.metrics import OffsetWindow, segment_offsets

from ..app.batch import run_experiment_batch
from ..app.build import build, run_offset_threshold
from ..app.compose import compose_config
from ..app.entry import command
from ..app.io import FIGURES, RESULTS, write_csv
from ..app.post import finite_median, t_post
from ..app.progress import progress
from ..app.steady import reachable
from ..claims.disturbance import floor_of
from ..claims.scenarios import CONTROLLERS, SCENARIOS, Scenario, base_key
from ..paper.style import bottom_legend, save, styled

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

N_SEEDS = 20


def offsets_after(res: BatchResult, first: int) -> np.ndarray:
    """Per member: the largest |offset| of the segments starting at or after ``first``
    (``inf`` for a member stopped early, NaN if none has a steady window)."""
    window = OffsetWindow.for_loop(res.horizon[1], res.d, res.preview)
    out = np.full(res.size, np.inf)
    for i in range(res.size):
        if res.stop[i] < res.samples:
            continue
        e = res.w - res.y[:, i]
        offs = [abs(o) for _, o in segment_offsets(e, res.w, res.samples, window, first=first)]
        out[i] = max(offs) if offs else np.nan
    return out


def _run(overrides: list[str], seeds: Sequence[int]) -> tuple[BatchResult, float]:
    """The batch of one configuration over ``seeds`` and its offset threshold τ."""
    cfg = compose_config(overrides)
    return run_experiment_batch(build(cfg), list(seeds)), run_offset_threshold(cfg)


@dataclass(frozen=True)
class ScenarioRuns:
    """One scenario, model and controller: the batch with the disturbance, the same
    seeds without it, the run's offset threshold τ and the floor after the disturbance."""

    dist: BatchResult
    ref: BatchResult
    tau: float
    floor: float = 0.0


def base_overrides(model: str, ctl: str, samples: int) -> list[str]:
    """The undisturbed configuration of ``ctl`` on ``model``
    (:func:`experiments.claims.scenarios.base_key`, the claims' own)."""
    return list(base_key(model, ctl, samples).overrides())


def scenario_runs(sc: Scenario, seeds: Sequence[int]) -> dict[tuple[str, str], ScenarioRuns]:
    """Every batch of scenario ``sc``, keyed by ``(model, controller)``, each run once."""
    out = {}
    for model in sc.models:
        for ctl in CONTROLLERS:
            base = base_overrides(model, ctl, sc.samples)
            dist, tau = _run([*base, *sc.overrides], seeds)
            ref, _ = _run(base, seeds)
            out[model, ctl] = ScenarioRuns(dist, ref, tau, floor_after(sc, [*base, *sc.overrides]))
    return out


def floor_after(sc: Scenario, overrides: list[str]) -> float:
    """The largest, over the setpoint levels of the segments after the disturbance, of the
    smallest offset any constant input within the bounds reaches (the claims' floor)."""
    cfg = compose_config(overrides)
    exp = build(cfg)
    floor = floor_of(reachable(exp, sc.samples - 1))
    levels = {float(v) for t, v in enumerate(exp.w) if t >= sc.after}
    return max(floor(v) for v in levels)


def scenario_rows(
    sc: Scenario, seeds: Sequence[int], runs: dict[tuple[str, str], ScenarioRuns] | None = None
) -> list[dict[str, object]]:
    """The rows of one scenario: per model, NLGPC (the sub-claim) and GPC.

    How many seeds the disturbance made unstable that are stable without it
    (``new_unstable``), the median offset after (an unstable seed counting ``inf``) with
    and without the disturbance, the floor (``floor_after``, :func:`floor_after`) and the
    run's offset threshold τ (:func:`experiments.app.build.run_offset_threshold`).
    ``runs`` are the batches of :func:`scenario_runs` (run here when not given).
    """
    runs = scenario_runs(sc, seeds) if runs is None else runs
    rows = []
    for (model, ctl), r in runs.items():
        off = offsets_after(r.dist, sc.after)
        off_ref = offsets_after(r.ref, sc.after)
        new_unstable = int(np.sum(r.dist.unstable & ~r.ref.unstable))
        med = finite_median(off)
        rows.append(
            {
                "scenario": sc.name,
                "model": model,
                "controller": ctl,
                "disturbance": " ".join(sc.overrides),
                "after": sc.after,
                "seeds": len(seeds),
                "unstable_frac": float(np.mean(r.dist.unstable)),
                "new_unstable": new_unstable,
                "median_offset_after": med,
                "median_offset_after_undisturbed": finite_median(off_ref),
                "undisturbed_unstable_frac": float(np.mean(r.ref.unstable)),
                "floor_after": r.floor,
                "threshold": r.tau,
            }
        )
    return rows


def output_bands(res: BatchResult) -> pd.DataFrame:
    """Per sample: the setpoint, the 10/50/90 % quantiles of y over the members still
    running (NaN once none is) and how many are running."""
    y = res.y
    running = np.isfinite(y).sum(axis=1)
    q = np.full((res.samples, 3), np.nan)
    some = running > 0
    if some.any():
        q[some] = np.nanquantile(y[some], [0.1, 0.5, 0.9], axis=1).T
    return pd.DataFrame(
        {"t": np.arange(res.samples), "w": res.w, "y_q10": q[:, 0], "y_q50": q[:, 1],
         "y_q90": q[:, 2], "running": running}
    )  # fmt: skip


def band_frame(sc: Scenario, runs: dict[tuple[str, str], ScenarioRuns]) -> pd.DataFrame:
    """The figure's data of scenario ``sc``: :func:`output_bands` of every disturbed batch,
    labelled by scenario, model and controller, with the run's τ."""
    parts = []
    for (model, ctl), r in runs.items():
        b = output_bands(r.dist)
        b.insert(0, "controller", ctl)
        b.insert(0, "model", model)
        b.insert(0, "scenario", sc.name)
        b["threshold"] = r.tau
        parts.append(b)
    return pd.concat(parts, ignore_index=True)


def disturbance_span(sc: Scenario) -> tuple[int, int]:
    """When the disturbance acts: ``(t, t)`` for a step, ``(t0, t1)`` for a drift's ramp."""
    for item in sc.overrides:
        key, value = item.split("=", 1)
        v = yaml.safe_load(value)
        if key == "plant.drift":
            return int(v[0]), int(v[1])
        if key in ("plant.load_step", "plant.Ti_step"):
            return int(v[0]), int(v[0])
    raise ValueError(f"{sc.name}: no disturbance among {sc.overrides}")


def run_all(
    seeds: Sequence[int] = range(N_SEEDS), scenarios: Sequence[Scenario] = SCENARIOS
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(rows, bands)``: the table and the figure's data, from one run of each batch."""
    seeds = list(seeds)
    rows, bands = [], []
    for sc in progress(scenarios, desc="disturbances: scenarios"):
        runs = scenario_runs(sc, seeds)
        rows += scenario_rows(sc, seeds, runs)
        bands.append(band_frame(sc, runs))
    return pd.DataFrame(rows), pd.concat(bands, ignore_index=True)


COLORS = {"nlgpc": "#1f4e9c", "gpc": "#b2182b"}
LABELS = {"nlgpc": "NLGPC (Table 1)", "gpc": "GPC (λ = 1 on models 2–4, Table 1 on the CSTR)"}


def _panel(ax: Axes, sc: Scenario, model: str, bands: pd.DataFrame, rows: pd.DataFrame) -> None:
    """One scenario on one model: bands, setpoint, disturbance and the after region."""
    t0, t1 = disturbance_span(sc)
    if t1 > t0:
        ax.axvspan(t0, t1, color="#f4a582", alpha=0.25, lw=0, label="drift ramp")
    else:
        ax.axvline(t0, color="#d6604d", lw=1.0, ls="-.", label="step")
    first = bands[(bands["scenario"] == sc.name) & (bands["model"] == model)]
    ref = first[first["controller"] == CONTROLLERS[0]]
    t, w = ref["t"].to_numpy(), ref["w"].to_numpy()
    tau = float(ref["threshold"].iloc[0])
    after = t >= sc.after
    ax.fill_between(t[after], w[after] - tau, w[after] + tau, step="post", color="#5aae61",
                    alpha=0.3, lw=0, label="after: w ± τ")  # fmt: skip
    ax.step(t, w, where="post", color="0.2", lw=0.8, ls="--", label="setpoint w")
    lows, highs = [w.min() - tau, w.max() + tau], [w.min() - tau, w.max() + tau]
    for ctl in CONTROLLERS:
        b = first[first["controller"] == ctl]
        c = COLORS[ctl]
        ax.fill_between(b["t"], b["y_q10"], b["y_q90"], color=c, alpha=0.2, lw=0)
        ax.plot(b["t"], b["y_q50"], color=c, lw=0.9, label=LABELS[ctl])
        post = b[b["t"] >= t_post(w)]  # the axis spans the tracking, not the start-up
        lows.append(float(np.nanmin(post["y_q10"])))
        highs.append(float(np.nanmax(post["y_q90"])))
    lo, hi = min(lows), max(highs)
    pad = 0.05 * (hi - lo)
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_xlim(0, int(t[-1]) + 1)
    r = rows[(rows["scenario"] == sc.name) & (rows["model"] == model)].set_index("controller")
    medians = ", ".join(
        f"{n} {r.loc[c, 'median_offset_after']:.3g}"
        for c, n in (("nlgpc", "NLGPC"), ("gpc", "GPC"))
        if c in r.index
    )
    floor = float(r["floor_after"].max()) if "floor_after" in r else 0.0
    ax.set_title(
        f"{sc.name}, {model}\nmedian offset after: {medians}; floor {floor:.3g}, τ = {tau:.3g}",
        fontsize=7.5,
    )


def draw(
    bands: pd.DataFrame, rows: pd.DataFrame, scenarios: Sequence[Scenario] = SCENARIOS
) -> Figure:
    """Rows = scenario, columns = model (:func:`_panel` each); empty cells hold the legend."""
    import matplotlib.pyplot as plt

    ncols = max(len(sc.models) for sc in scenarios)
    seeds = int(rows["seeds"].max())
    with styled():
        fig, axes = plt.subplots(len(scenarios), ncols, figsize=(3.3 * ncols, 2.3 * len(scenarios)),
                                 squeeze=False)  # fmt: skip
        spare = []
        for i, sc in enumerate(scenarios):
            for j in range(ncols):
                ax = axes[i, j]
                if j >= len(sc.models):
                    ax.set_axis_off()
                    spare.append(ax)
                    continue
                _panel(ax, sc, sc.models[j], bands, rows)
                if i == len(scenarios) - 1 or j >= len(scenarios[i + 1].models):
                    ax.set_xlabel("t (samples)")
                if j == 0:
                    ax.set_ylabel("y")
        legend: dict[str, object] = {}
        for ax in axes.flat:
            for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
                legend.setdefault(lab, h)
        handles, labels = list(legend.values()), list(legend)
        note = (
            f"Lines: median of {seeds} seeds, band 10–90 %. Title: median offset after the "
            "disturbance, the floor no input in bounds goes below, τ (the verdicts: "
            "claims.csv). The y axis spans the tracking from the first setpoint change; the "
            "start-up from rest can leave it."
        )
        if spare:
            spare[0].legend(handles, labels, loc="center left", fontsize=7)
            spare[-1].text(0.0, 0.5, note, wrap=True, fontsize=7, va="center",
                           transform=spare[-1].transAxes)  # fmt: skip
        else:
            bottom_legend(fig, handles, labels)
        fig.suptitle("Unmeasured disturbances: output with the disturbance (C5 beyond model error)")
        fig.subplots_adjust(left=0.07, right=0.985, top=0.92, bottom=0.06, hspace=0.75, wspace=0.18)
    return fig


def main(
    seeds: Sequence[int] = range(N_SEEDS),
    results: Path = RESULTS,
    figures: Path = FIGURES,
    scenarios: Sequence[Scenario] = SCENARIOS,
) -> pd.DataFrame:
    """Write ``results/disturbances.csv`` and ``figures/disturbances.{png,pdf}``; return it."""
    t0 = time.perf_counter()
    df, bands = run_all(seeds, scenarios)
    write_csv(df, Path(results) / "disturbances.csv")
    save(draw(bands, df, scenarios), "disturbances", Path(figures))
    print(df.drop(columns=["disturbance"]).to_string(index=False))
    print(f"disturbances: {len(df)} rows and the figure in {time.perf_counter() - t0:.1f} s wall")
    return df


if __name__ == "__main__":
    command(main)
