"""Section "The figures": per run the paper's words, our figure, its metrics row and the
facts read off its stored trajectory, bands and ``run_statuses.csv``
(``templates/figure.md.j2``, once per run)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..paper.registry import EXPERIMENTS
from ..paper.stored import band_facts, output_stem
from ..paper.stored import load_run as load_figure_run
from .format import fmt, link, render
from .inputs import check_trajectory, read_bands_input, read_input

METRIC_COLUMNS = (
    "iae",
    "ise",
    "max_abs_offset",
    "tv_u",
    "max_abs_u",
    "sat_frac",
    "unstable",
    "unstable_at",
    "x_clips",
    "dead_zone_skips",
)


STARTUP = 20  # samples counted as the start-up transient in the figure notes


def _range(v: pd.Series) -> str:
    return f"{fmt(v.min())} to {fmt(v.max())}"


def _longest_run(mask: np.ndarray) -> tuple[int, int]:
    """``(start, length)`` of the longest stretch of True in ``mask`` (``(0, 0)`` if none)."""
    best, start, i = (0, 0), 0, 0
    for i, m in enumerate([*mask.tolist(), False]):
        if not m:
            if i - start > best[1]:
                best = (start, i - start)
            start = i + 1
    return best


def figure_notes(name: str, results_dir: Path, metrics: pd.DataFrame) -> list[str]:
    """Facts read off the stored trajectory and metrics, for the text under a figure."""
    check_trajectory(name, results_dir)
    run = load_figure_run(name, results_dir, metrics)
    row = metrics.loc[name]
    df = run.data
    y_name = "To" if run.kind == "cstr" else "y"
    u_name = "Fi" if run.kind == "cstr" else "u"
    notes = []
    if run.stopped_at is not None:
        why = f": {run.reason}" if run.reason else ""
        notes.append(
            f"The run stopped at t = {run.stopped_at} of {run.samples}{why}; the stored "
            f"trajectory holds the {len(df)} samples before."
        )
    if len(df):
        head = df[df["t"] < STARTUP]
        notes.append(
            f"Start-up (first {min(STARTUP, len(df))} samples): {y_name} from "
            f"{_range(head['y'])}, {u_name} from {_range(head['u'])}."
        )
    if len(df) > STARTUP + 2:
        tail = df[df["t"] >= STARTUP]
        du = np.diff(tail["u"].to_numpy())
        du = du[du != 0]
        text = f"After sample {STARTUP}: {u_name} from {_range(tail['u'])}"
        if du.size > 1:
            flips = float(np.mean(np.sign(du[1:]) != np.sign(du[:-1])))
            text += (
                f"; it reverses direction on {fmt(100 * flips)} % of its moves "
                "(100 % would be a sample-to-sample oscillation)"
            )
        notes.append(text + ".")
    if run.kind == "cstr" and len(df):
        lo, hi = run.u_bounds
        u = df["u"].to_numpy()
        start, length = _longest_run(u <= lo)
        text = (
            f"Fi on its lower bound ({fmt(lo)} kg/h) in {int(np.sum(u <= lo))} samples "
            f"(on its upper bound in {int(np.sum(u >= hi))})"
        )
        if length:
            t = df["t"].to_numpy()
            text += f"; the longest stretch is t = {int(t[start])}–{int(t[start + length - 1])}"
        notes.append(text + f"; To from {_range(df['y'])} K.")
    if "updates" in row and "dead_zone_skips" in row:
        text = (
            f"Estimator: {fmt(row['updates'])} updates, {fmt(row['dead_zone_skips'])} "
            "skipped by the dead zone"
        )
        if run.controller == "nlgpc" and "x_clips" in row:
            text += (
                f"; x clipped into the admissible range {fmt(row['x_clips'])} times (the "
                "optimal x was out of reach of the gain-sign branch, so u was set at the end "
                "of that branch: a bound or the vertex of the estimated polynomial)"
            )
        notes.append(text + ".")
    if run.stopped_at is None and row["reason"]:
        notes.append(f"Loop note: {row['reason']}.")
    return notes


def band_paragraph(
    name: str, stem: str, results_dir: Path, figures_dir: Path, report_dir: Path
) -> list[str]:
    """The link to the run's band companion and what its bands CSV says (none if absent)."""
    q = read_bands_input(name, results_dir)
    png = Path(figures_dir) / f"{stem}_bands.png"
    if q is None or not png.exists():
        return []
    facts = band_facts(q)
    rel = link(png, report_dir)
    pdf = rel[: -len(".png")] + ".pdf"
    spread = q["y_q90"] - q["y_q10"]
    post = spread[(q["t"] >= STARTUP) & (q["n_running"] > 1)].dropna()
    if spread.abs().max() == 0:
        width = " Every seed gives the same run (the run has no noise)."
    elif post.empty:
        width = f" After sample {STARTUP} fewer than two seeds are still running."
    else:
        width = (
            f" After sample {STARTUP} the band's median width in the output is "
            f"{fmt(post.median())}."
        )
    return [
        f"**Over {facts.n_seeds} seeds** ([figure]({rel}), [PDF]({pdf}); "
        f"`results/bands/{name}.csv`): median and 10–90 % band of the output and the input, "
        f"the run above drawn over it. {facts.sentence()}{width}"
        f"{status_sentence(name, results_dir)}",
        "",
    ]


def status_sentence(name: str, results_dir: Path) -> str:
    """' Run status over the seeds: ok 180, saturated 5 (seeds …), …' from
    ``results/run_statuses.csv`` (method §13; empty if the file is absent)."""
    df = read_input(Path(results_dir) / "run_statuses.csv")
    if df is None:
        return ""
    d = df[df["run"] == name]
    if d.empty:
        return ""
    parts = []
    for r in d.itertuples():
        which = str(r.which) if isinstance(r.which, str) and r.which else ""
        seeds = f" (seeds {', '.join(which.split())})" if which and r.status != "ok" else ""
        parts.append(f"{r.status} {int(r.seeds)}{seeds}")
    locked = d[d["status"] == "saturated"]
    note = ""
    if not locked.empty:
        note = (
            f" {int(locked['seeds'].iloc[0])} seeds ended locked on an input bound (status "
            "`saturated`: the input unmoved on one bound through the last setpoint change); "
            "why is in the section on causes."
        )
    return f" Run status over the seeds (`results/run_statuses.csv`): {', '.join(parts)}.{note}"


def figure_section(
    name: str, results_dir: Path, metrics: pd.DataFrame, figures_dir: Path, report_dir: Path
) -> str:
    """The paper's words, our figure and its one-row metrics table."""
    row = metrics.loc[name]
    stem = output_stem(name, row["controller"], row["plant"])
    heading = EXPERIMENTS[name].heading
    png = Path(figures_dir) / f"{stem}.png"
    rel = link(png, report_dir)
    return render(
        "figure.md.j2",
        heading=heading,
        quote=EXPERIMENTS[name].quote,
        name=name,
        png=rel,
        pdf=rel[: -len(".png")] + ".pdf" if png.exists() else None,
        band=band_paragraph(name, stem, results_dir, figures_dir, report_dir),
        metrics=metrics.loc[[name]],
        columns=[c for c in METRIC_COLUMNS if c in metrics.columns],
        notes=figure_notes(name, results_dir, metrics),
    )
