"""REPORT.md, the replication report, generated from ``results/`` (no typed numbers).

    python -m experiments.report        # or: make report (tables), make figures (all)

Every table is read from the CSVs the experiments wrote: ``results/metrics.csv``,
``results/trajectories/``, ``results/claims.csv``, ``results/sweeps/*.csv``,
``results/gpc_order_selection.csv`` and, if present, ``results/timing.csv``. The
prose quoting the paper is fixed text. The ambiguity ledger comes from
:mod:`experiments.paper.ledger`. The report carries no timestamp: the same results give
the same file.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..app.io import FIGURES, RESULTS, ROOT, write_text
from ..claims import COLUMNS as CLAIMS_TABLE_COLUMNS
from ..paper.ledger import LEDGER, Ambiguity
from ..paper.registry import EXPERIMENTS
from ..paper.stored import band_facts, output_stem, read_bands, read_metrics
from ..paper.stored import load_run as load_figure_run
from .multiverse import multiverse_section

REPORT = ROOT / "REPORT.md"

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
CLAIM_COLUMNS = tuple(CLAIMS_TABLE_COLUMNS)  # the columns of results/claims.csv
STARTUP = 20  # samples counted as the start-up transient in the figure notes
SWEEP_KEYS = ("plant", "controller", "forgetting", "orders")  # grouped beside the λ column
SWEEP_METRICS = ("iae", "iae_post", "max_abs_offset", "offset_post", "unstable")

HEADER = """\
# Replication report: Katende & Jutan (1996), adaptive NLGPC vs adaptive GPC

This is the replication of E. Katende and A. Jutan, “Nonlinear Predictive Control of
Complex Processes”, *Ind. Eng. Chem. Res.* 1996: the adaptive nonlinear GPC (NLGPC) for
Hammerstein and bilinear processes, compared with Clarke's adaptive GPC on the paper's
difference-equation models and the adiabatic CSTR of Agarwal and Seborg. What was built,
and every place where the paper had to be read, is in `docs/method.md`; explanations
that the code cannot compute from `results/` are in `docs/discussion.md`, kept apart from
the findings here. Every number and every factual sentence below is computed from
`results/` by `experiments/report/build.py`; none is typed.
"""


def header_section(metrics: pd.DataFrame) -> str:
    """The fixed header and the counts of what was run, read from ``metrics``."""
    shown = [n for n in EXPERIMENTS if n in metrics.index]
    paper = [n for n in shown if EXPERIMENTS[n].figure is not None]
    return "\n".join(
        [
            HEADER,
            f"**Regenerate.** `make figures` runs the {len(shown)} registered experiments "
            f"({len(paper)} with a figure of the paper, {len(shown) - len(paper)} beside it), "
            "the GPC order selection, the claim checks and their sweeps "
            "(`python -m experiments.paper.reproduce`), draws `figures/` from the stored "
            "trajectories and configs and writes this file (`python -m experiments.report`). "
            "`make report` rewrites only this file from `results/`.",
            "",
            "**What does not depend on the machine's state.** Every run draws its noise from a "
            "numpy `Generator` seeded from the config: the same configuration gives the same "
            "numbers bit for bit. The figures are byte-identical when redrawn from the same "
            "CSVs, and this report has no timestamp: from unchanged `results/` it is the same "
            "file.",
            "",
        ]
    )


# --------------------------------------------------------------------------- formatting


def fmt(v: Any) -> str:
    """One table cell: 4 significant digits, integers as integers, ±inf and NaN spelled out."""
    if v is None:
        return ""
    if isinstance(v, bool | np.bool_):
        return "yes" if v else "no"
    if isinstance(v, int | np.integer):
        return str(int(v))
    if isinstance(v, float | np.floating):
        f = float(v)
        if math.isnan(f):
            return ""
        if math.isinf(f):
            return "inf" if f > 0 else "−inf"
        if f.is_integer() and abs(f) < 1e9:
            return str(int(f))
        if 1e3 <= abs(f) < 1e9:
            return f"{f:.0f}"
        return f"{f:.4g}"
    return str(v).replace("\n", " ")


def markdown_table(df: pd.DataFrame, columns: Sequence[str] | None = None) -> str:
    """``df`` as a GitHub markdown table (``columns`` in that order, if given)."""
    cols = list(df.columns if columns is None else columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for _, row in df.iterrows():
        lines.append("| " + " | ".join(fmt(row[c]).replace("|", "\\|") for c in cols) + " |")
    return "\n".join(lines)


def table_rows(table: str) -> list[list[str]]:
    """The body cells of a table written by :func:`markdown_table` (for tests)."""
    rows = []
    for line in table.splitlines()[2:]:
        cells = [c.strip() for c in line.strip()[1:-1].split(" | ")]
        rows.append([c.replace("\\|", "|") for c in cells])
    return rows


def _value(v: Any) -> str:
    """A config value as it would be written on the command line."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(v) if isinstance(v, str) else f"{v:g}" if isinstance(v, float) else str(v)


def _read_csv(path: Path) -> pd.DataFrame | None:
    return pd.read_csv(path) if path.exists() else None


# --------------------------------------------------------------------------- sections


def setup_table(results_dir: Path = RESULTS, names: Sequence[str] | None = None) -> pd.DataFrame:
    """The stored config of each run (the tuning actually run)."""
    from ..paper.stored import read_config

    rows = []
    for name in EXPERIMENTS if names is None else names:
        cfg = read_config(name, results_dir)
        c, e, p = cfg["controller"], cfg["estimator"], cfg["plant"]
        rows.append(
            {
                "run": name,
                "plant": p["name"],
                "controller": c["kind"],
                "N1": c["N1"],
                "N2": c["N2"],
                "Nu": c["Nu"],
                "λ": c["lam"],
                "P": _value(list(c["P"])),
                "T": _value(list(c["T"])),
                "preview": c["preview"],
                "forgetting": e["forgetting"],
                "dead zone": e["dead_zone"],
                "P0": e["P0"],
                "u bounds": _value(list(p["u_bounds"])),
                "samples": cfg["samples"],
                "seed": cfg["seed"],
            }
        )
    return pd.DataFrame(rows)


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
    q = read_bands(name, results_dir)
    png = Path(figures_dir) / f"{stem}_bands.png"
    if q is None or not png.exists():
        return []
    facts = band_facts(q)
    rel = Path(os.path.relpath(png, report_dir)).as_posix()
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
    df = _read_csv(Path(results_dir) / "run_statuses.csv")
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
    rel = Path(os.path.relpath(png, report_dir)).as_posix()
    parts = [f"### {heading}", "", f"**The paper.** {EXPERIMENTS[name].quote}", ""]
    if png.exists():
        pdf = rel[: -len(".png")] + ".pdf"
        parts += [f"**Ours** (`{name}`, [PDF]({pdf})):", "", f"![{heading}]({rel})", ""]
    else:
        parts += [f"**Ours** (`{name}`): figure `{rel}` not drawn yet (run `make figures`).", ""]
    parts += band_paragraph(name, stem, results_dir, figures_dir, report_dir)
    cols = [c for c in METRIC_COLUMNS if c in metrics.columns]
    parts += [markdown_table(metrics.loc[[name]], cols), ""]
    notes = figure_notes(name, results_dir, metrics)
    parts += [f"- {n}" for n in notes] + [""]
    return "\n".join(parts)


def _counted(df: pd.DataFrame, claim: str) -> pd.DataFrame:
    """The counted sub-claim rows of ``claim``."""
    subs = df[df["claim"].str.startswith(claim) & (df["claim"].str.len() == len(claim) + 1)]
    return subs[subs["counted"].astype(str).str.lower().isin(("true", "1"))]


def _passes(r: pd.Series) -> str:
    return f"{int(r['n_pass'])}/{int(r['n'])}"


def _is_true(v: Any) -> bool:
    return str(v).strip().lower() in ("true", "1", "1.0")


def verdict_cell(r: pd.Series, df: pd.DataFrame | None = None) -> str:
    """A row's verdict as every table shows it: the verdict, ``borderline`` when its Wilson
    interval holds a cut-off (a summary: which borderline row it rests on)."""
    v = str(r["verdict"])
    if not _is_true(r.get("borderline", False)):
        return v
    if r.get("rule") == "counted sub-claims" and df is not None:
        reason = str(r["reason"])
        rests = (
            reason.split("rests on borderline ", 1)[-1].rstrip(".") if "rests on" in reason else ""
        )
        return f"{v} (borderline: rests on {rests})" if rests else f"{v} (borderline)"
    return f"{v} (borderline)"


def robust_cell(r: pd.Series) -> str:
    """A row's robustness label (``claims.csv``'s ``robust``), '' when absent."""
    v = r.get("robust", "")
    return "" if not isinstance(v, str) else v


def we_find(df: pd.DataFrame, claim: str) -> str:
    """The verdict table's short "we find" cell of ``claim``, from claims.csv."""
    from ..claims.verdict import NOT_TESTABLE

    subs = _counted(df, claim)
    if subs.empty:
        return "no counted sub-claim"
    untestable = subs[subs["verdict"] == NOT_TESTABLE]
    testable = subs[subs["verdict"] != NOT_TESTABLE]
    missed = testable[testable["verdict"] != "reproduced"]
    tail = (
        f"; not testable: {', '.join(untestable['claim'])} (no run meets the premise)"
        if len(untestable)
        else ""
    )
    if testable.empty:
        return "no counted sub-claim testable" + tail
    if missed.empty:
        head = (
            "the counted sub-claim reproduced"
            if len(testable) == 1
            else f"all {len(testable)} testable counted sub-claims reproduced"
        )
        return head + tail
    parts = [f"{r['claim']} {verdict_cell(r)} ({_passes(r)})" for _, r in missed.iterrows()]
    return (
        f"{len(testable) - len(missed)} of {len(testable)} testable reproduced; "
        + ", ".join(parts)
        + tail
    )


def key_number(df: pd.DataFrame, claim: str) -> str:
    """The testable counted sub-claim with the lowest pass fraction, as ``C2e: 1/20 pass``."""
    subs = _counted(df, claim)
    subs = subs[subs["n"] > 0]
    if subs.empty:
        return ""
    frac = subs["n_pass"] / subs["n"]
    r = subs.loc[frac.idxmin()]
    return f"{r['claim']}: {_passes(r)} pass"


def verdict_section(results_dir: Path) -> str:
    """The one-screen verdict table (one line per claim), then the findings' lines."""
    from ..claims.table import BEYOND, CLAIMS_TABLE
    from ..claims.verdict import NOT_TESTABLE, PASS_REPRODUCED

    df = _read_csv(Path(results_dir) / "claims.csv")
    parts = ["## Verdicts at a glance", ""]
    if df is None or "counted" not in df.columns:
        return "\n".join([*parts, "Claims not evaluated (run `make figures`).", ""])
    rows = []
    for c in CLAIMS_TABLE:
        top = df[df["claim"] == c.id]
        if top.empty:
            continue
        rows.append(
            {
                "claim": c.id,
                "paper says": c.short,
                "we find": we_find(df, c.id),
                "verdict": verdict_cell(top.iloc[0], df),
                "robustness (multiverse)": robust_cell(top.iloc[0]),
                "key number": key_number(df, c.id),
            }
        )
    findings = df[df["kind"] == "finding"]
    untestable = df[(df["verdict"] == NOT_TESTABLE) & (df["rule"] != "counted sub-claims")]
    border = df[df["borderline"].map(_is_true)] if "borderline" in df.columns else df.iloc[:0]
    parts += [
        f"The paper's claims (verdict rule in the README: a sub-claim is reproduced when at "
        f"least {PASS_REPRODUCED:.0%} of its runs pass, a claim when all its testable counted "
        "sub-claims are; a row with no run that meets its premise is not testable). The "
        "robustness column is the multiverse's (`results/multiverse.csv`, the section "
        "below): `robust`, or every reading of the paper or of the analysis that changes "
        "the verdict and what it gives.",
        "",
        markdown_table(pd.DataFrame(rows)),
        "",
        f"{len(untestable)} rows of `claims.csv` are not testable "
        f"({', '.join(untestable['claim']) or 'none'}); {len(border)} are borderline, their "
        "Wilson interval holding a cut-off "
        f"({', '.join(border['claim']) or 'none'}).",
        "",
    ]
    parts += _headline_readings(df)
    if not findings.empty:
        frows = [
            {
                "id": r["claim"],
                "finding": r["statement"],
                "we find": r["verdict"],
                "robustness": robust_cell(r),
                "numbers": f"{_passes(r)}, threshold {fmt(r['threshold_value'])}",
            }
            for _, r in findings.iterrows()
        ]
        parts += [
            "Findings of this replication (not claims of the paper; not counted; the sign "
            "test is applied to both controllers' offsets):",
            "",
            markdown_table(pd.DataFrame(frows)),
            "",
        ]
    beyond = df[df["statement"].astype(str).str.startswith(BEYOND)]
    if not beyond.empty:
        brows = [
            {
                "id": r["claim"],
                "tests": r["statement"].removeprefix(BEYOND).strip(),
                "verdict": verdict_cell(r),
                "robustness": robust_cell(r),
                "numbers": f"{_passes(r)} pass, median {fmt(r['median'])}, threshold "
                f"{r['threshold']}",
            }
            for _, r in beyond.iterrows()
        ]
        parts += [
            "The claims beyond what the paper tested (the GPC tuning map's best tuning, "
            "disturbances for both controllers; not counted, same verdict rule):",
            "",
            markdown_table(pd.DataFrame(brows)),
            "",
        ]
    return "\n".join(parts)


def _headline_readings(df: pd.DataFrame) -> list[str]:
    """One line per reading that changes a claim's summary verdict (from the labels)."""
    from ..claims.robust import flips_of
    from ..claims.table import CLAIM_IDS

    by_reading: dict[str, list[str]] = {}
    for _, r in df[df["claim"].isin(list(CLAIM_IDS))].iterrows():
        for reading, verdict in flips_of(robust_cell(r)):
            by_reading.setdefault(reading, []).append(f"{r['claim']} → {verdict}")
    if not by_reading:
        return []
    lines = ["Readings that change a claim's verdict:", ""]
    lines += [f"- {reading}: {', '.join(v)}" for reading, v in by_reading.items()]
    return [*lines, ""]


def comparison_section(figures_dir: Path, report_dir: Path) -> str:
    """The comparison figures, NLGPC and GPC on the same axes, model by model."""
    from ..paper.registry import COMPARISONS

    parts = ["## NLGPC and GPC on the same axes", ""]
    for plant, runs in COMPARISONS.items():
        png = Path(figures_dir) / f"compare_{plant}.png"
        if not png.exists():
            continue
        rel = Path(os.path.relpath(png, report_dir)).as_posix()
        names = ", ".join(f"`{e.name}`" for e in runs)
        parts += [
            f"**{plant}** ({names}; [PDF]({rel[: -len('.png')]}.pdf)):",
            "",
            f"![{plant}]({rel})",
            "",
        ]
    return "\n".join(parts) if len(parts) > 2 else ""


CONSTRAINT_COLUMNS = ("study", "case", "du_max", "Nu", "N2", "iae", "max_abs_offset", "status")


def constraints_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """Beyond the paper: rate limits and Nu > 1 (method §6.1), from results/constraints.csv."""
    df = _read_csv(Path(results_dir) / "constraints.csv")
    if df is None or df.empty:
        return ""
    df = df.copy()
    if "max_move" in df:
        df["max |Δu|"] = df["max_move"]
    cols = [c for c in (*CONSTRAINT_COLUMNS, "max |Δu|") if c in df]
    parts = [
        "## Constraints beyond the paper",
        "",
        "Rate limits (`controller.du_max`, plant units per sample) and control horizons "
        "Nu > 1, solved as bounded problems in x (NLGPC) or Δu (GPC); method §6.1. "
        f"{len(df)} runs, seed {int(df['seed'].iloc[0])} (`results/constraints.csv`, "
        "`python -m experiments.studies.constraints`).",
        "",
        markdown_table(df, cols),
        "",
    ]
    for stem in ("constraints_rate", "constraints_nu"):
        png = Path(figures_dir) / f"{stem}.png"
        if png.exists():
            rel = Path(os.path.relpath(png, report_dir)).as_posix()
            parts += [f"![{stem}]({rel})", ""]
    return "\n".join(parts)


def _figure_lines(figures_dir: Path, report_dir: Path, stem: str, caption: str) -> list[str]:
    """The markdown image of ``figures/<stem>.png`` with its caption and PDF link; none if
    the figure has not been drawn."""
    png = Path(figures_dir) / f"{stem}.png"
    if not png.exists():
        return []
    rel = Path(os.path.relpath(png, report_dir)).as_posix()
    return [f"![{stem}]({rel})", "", f"{caption} ([PDF]({rel[: -len('.png')]}.pdf))", ""]


def _span(values: Sequence[float]) -> str:
    """``a–b`` (3 significant digits) of the finite values, ``a`` if they agree."""
    v = [float(x) for x in values if math.isfinite(float(x))]
    if not v:
        return "none finite"
    lo, hi = f"{min(v):.3g}", f"{max(v):.3g}"
    return lo if lo == hi else f"{lo}–{hi}"


def _truthy(col: pd.Series) -> pd.Series:
    return col.astype(str).str.lower().isin(("true", "1", "1.0"))


TUNING_MAP_CAPTION = (
    "Per model, rows = structural tuning × forgetting, columns = λ; colour: median "
    "post-start-up IAE; black: more than half the seeds unstable."
)
YARDSTICKS_CAPTION = (
    "Rows = floor, columns = model: the median paired ratio per adaptive controller, with "
    "noise (filled, whiskers 10–90 % of the seeds) and without (open); a triangle at the "
    "top marks an unstable entry."
)
LIMIT_CAPTION = (
    "Top, per model: the noise-free post-start-up IAE of NMPC against its horizon N2 "
    "(N1 = 1, Nu = N2), the limit (black, dotted: +10 %), the whole-run limit's "
    "post-start-up IAE (grey dash-dot) and the other controllers as lines (right axis: the "
    "ratio to the limit); the CSTR by segment. Bottom: with noise, the paired ratio to the "
    "limit, median and 10–90 % of the seeds."
)
DISTURBANCES_CAPTION = (
    "Rows = scenario, columns = model: median output over the seeds and its 10–90 % band "
    "with the disturbance, NLGPC and GPC; the step (dash-dot line) or the drift's ramp "
    "(shaded), and the after region's band w ± τ (green)."
)


def tuning_map_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """GPC over a grid of tunings (``experiments.studies.tuning_map``), the best against NLGPC."""
    rd = Path(results_dir)
    best = _read_csv(rd / "gpc_best_vs_nlgpc.csv")
    tmap = _read_csv(rd / "gpc_tuning_map.csv")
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
        f"{_span(ratio)} (below 1, NLGPC better, on {len(below)} of {len(best)} models"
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
    fr = _read_csv(rd / "gpc_tuning_frontier.csv")
    parts += [] if fr is None else _frontier_lines(fr, best)
    return "\n".join(
        parts + _figure_lines(figures_dir, report_dir, "gpc_tuning_map", TUNING_MAP_CAPTION)
    )


def _frontier_lines(fr: pd.DataFrame, best: pd.DataFrame) -> list[str]:
    """The price of a lower GPC IAE in lost seeds, from the frontier's CSV ``fr``
    (``results/gpc_tuning_frontier.csv``)."""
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
        "allowed unstable fraction (`results/gpc_tuning_frontier.csv`) shows what a "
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


YARDSTICK_FLOORS = {"nmpc": "NMPC on the true model", "nlgpc_fixed": "NLGPC with the true θ"}
YARDSTICK_ADAPTIVE = {
    "nlgpc_adaptive": "adaptive NLGPC",
    "gpc_adaptive": "adaptive GPC at Table 1's λ = 1e-4",
    "gpc_adaptive_lam1": "adaptive GPC at λ = 1",
}


def _ratio_cell(r: pd.Series, floor: str) -> str:
    """``median (q10–q90)`` of a yardstick ratio (the median alone for one seed)."""
    med = fmt(r[f"ratio_to_{floor}"])
    q10, q90 = r.get(f"ratio_to_{floor}_q10"), r.get(f"ratio_to_{floor}_q90")
    if q10 is None or q90 is None or int(r["seeds"]) < 2:
        return med
    return f"{med} ({fmt(q10)}–{fmt(q90)})"


def yardstick_findings(yard: pd.DataFrame) -> list[str]:
    """One line per noise setting and adaptive controller: its ratios over the models
    (the spread of the per-model medians) and the models where it is unstable. Models
    without the floors (the CSTR) are left out."""
    lines = []
    yard = yard[yard["ratio_to_nmpc"].notna()]
    noise = _truthy(yard["noise"])
    for noisy in (True, False):
        sub = yard[noise == noisy]
        if sub.empty:
            continue
        if noisy:
            where = (
                f"With noise (σ² = {sub['noise_var'].iloc[0]:g}, {int(sub['seeds'].max())} seeds)"
            )
        else:
            where = "Without noise (one run)"
        for ctl, name in YARDSTICK_ADAPTIVE.items():
            s = sub[sub["controller"] == ctl]
            if s.empty:
                continue
            inf = s.loc[np.isinf(s["ratio_to_nmpc"].astype(float)), "model"].tolist()
            fin = s[~s["model"].isin(inf)]
            text = f"- {where}, {name}: "
            if not fin.empty:
                text += (
                    f"{_span(fin['ratio_to_nmpc'])} × the IAE of NMPC on the true model and "
                    f"{_span(fin['ratio_to_nlgpc_fixed'])} × that of NLGPC with the true "
                    f"parameters ({', '.join(fin['model'])})"
                )
            if inf:
                text += "; " if not fin.empty else ""
                who = "more than half the seeds unstable" if noisy else "unstable"
                text += f"{who} on {', '.join(inf)} (ratio inf)"
            lines.append(text + ".")
    return lines


LIMIT_NAMES = {"optimal": "the limit", "optimal_whole": "the whole-run limit"}
LIMIT_MEASURE = {"optimal": "median_iae_post", "optimal_whole": "median_iae_whole"}  # what each
# limit minimises: the post-start-up IAE, the whole run's from the first output an input moves
LIMIT_ZERO = 1e-6  # experiments.studies.yardsticks.ZERO_IAE: a limit below it is zero (deadbeat)


def _ratio(v: float, lim: float) -> float:
    """``v / lim`` with a limit below :data:`LIMIT_ZERO` read as zero (1 for 0/0)."""
    if not (math.isfinite(lim) and math.isfinite(v)):
        return math.inf if math.isinf(v) else math.nan
    if lim < LIMIT_ZERO:
        return 1.0 if v < LIMIT_ZERO else math.inf
    return v / lim


def _solver_line(sol: pd.DataFrame, model: str, name: str) -> str:
    """How the solver fared on one limit: its best start, the spread of the starts and
    the stages' exit statuses (``results/yardsticks_limit.csv``)."""
    s = sol[(sol["model"] == model) & (sol["controller"] == name)]
    stages = s[s["stage"] > 0]
    final = s[s["stage"] == s.groupby("start")["stage"].transform("max")]
    best = s.loc[s["best"].astype(bool), "start"].iloc[0]
    vals = final.groupby("start")["iae"].min()
    lo, hi = float(vals.min()), float(vals.max())
    gap = 0.0 if hi == lo else ((hi - lo) / lo if lo > 0 else math.inf)
    codes = stages["status"].astype(int).value_counts()
    words = {0: "converged", 1: "at the iteration limit", 2: "stopped in the line search"}
    parts = [f"{int(n)} {words.get(int(c), f'status {int(c)}')}" for c, n in codes.items()]
    spread = (
        f"all below {fmt(LIMIT_ZERO)} (zero)"
        if hi < LIMIT_ZERO
        else f"within {fmt(gap)} of each other (relative; {fmt(lo)}–{fmt(hi)})"
    )
    return (
        f"best start `{best}`, the {len(vals)} starts' final IAEs {spread}; of the "
        f"{len(stages)} stages {', '.join(parts)}"
    )


def limit_lines(yard: pd.DataFrame, sol: pd.DataFrame | None) -> list[str]:
    """The limit paragraph: per model its value, how far the whole-run limit is, the
    solver's outcome and at which NMPC horizon the sweep comes within 10 %."""
    free = yard[~_truthy(yard["noise"])]
    lines = []
    for model in dict.fromkeys(free["model"]):
        m = free[free["model"] == model].set_index("controller")
        if "optimal" not in m.index:
            continue
        lim = float(m.loc["optimal", "median_iae_post"])
        text = f"- {model}: the limit's post-start-up IAE is {fmt(lim)}"
        if lim < LIMIT_ZERO:
            text += " (zero to the solver's precision: deadbeat; every ratio to it is inf)"
        if "optimal_whole" in m.index:
            whole = float(m.loc["optimal_whole", "median_iae_post"])
            text += f"; the whole-run limit's is {fmt(whole)} ({fmt(_ratio(whole, lim))} ×)"
            if "median_iae_whole" in m.columns:
                text += (
                    f", its whole-run IAE {fmt(float(m.loc['optimal_whole', 'median_iae_whole']))}"
                    f" (the limit's {fmt(float(m.loc['optimal', 'median_iae_whole']))})"
                )
        nl = float(m.loc["nlgpc_adaptive", "median_iae_post"])
        text += f"; noise-free adaptive NLGPC {fmt(nl)} ({fmt(_ratio(nl, lim))} ×)"
        sweep = m[m.index.str.startswith("nmpc_N")].sort_values("N2")
        if not sweep.empty:
            for name, col in LIMIT_MEASURE.items():
                if name not in m.index or col not in m.columns:
                    continue
                ref = float(m.loc[name, col])
                r = [_ratio(float(v), ref) for v in sweep[col]]
                ok = [int(n) for n, x in zip(sweep["N2"], r, strict=True) if x <= 1.1]
                text += (
                    f"; NMPC within 10 % of {LIMIT_NAMES[name]} from N2 = {ok[0]}"
                    if ok
                    else f"; NMPC within 10 % of {LIMIT_NAMES[name]} at no horizon up to "
                    f"N2 = {int(sweep['N2'].max())} (best {fmt(min(r))} ×)"
                )
        if sol is not None:
            text += f". Solver: {_solver_line(sol, model, 'optimal')}"
        lines.append(text + ".")
    return lines


def horizon_table(yard: pd.DataFrame) -> pd.DataFrame:
    """Per model, NMPC's noise-free post-start-up IAE at each horizon of the sweep over
    the limit's, and its whole-run IAE over the whole-run limit's."""
    free = yard[~_truthy(yard["noise"])]
    rows = []
    for model in dict.fromkeys(free["model"]):
        m = free[free["model"] == model].set_index("controller")
        sweep = m[m.index.str.startswith("nmpc_N")].sort_values("N2")
        if sweep.empty or "optimal" not in m.index:
            continue
        lim = float(m.loc["optimal", "median_iae_post"])
        has_whole = "optimal_whole" in m.index and "median_iae_whole" in m.columns
        whole = float(m.loc["optimal_whole", "median_iae_whole"]) if has_whole else math.nan
        for _, r in sweep.iterrows():
            v = float(r["median_iae_post"])
            vw = float(r["median_iae_whole"]) if has_whole else math.nan
            rows.append(
                {
                    "model": model,
                    "N2 = Nu": int(r["N2"]),
                    "IAE_post": v,
                    "/ limit": _ratio(v, lim),
                    "whole-run IAE": vw,
                    "/ whole-run limit": _ratio(vw, whole),
                }
            )
    return pd.DataFrame(rows)


def segment_table(yard: pd.DataFrame, model: str = "cstr") -> pd.DataFrame:
    """The CSTR's post-start-up IAE over all, the low (463 K) and the high (473 K)
    segments per controller, and each as a ratio to the limit's."""
    m = yard[(yard["model"] == model) & ~_truthy(yard["noise"])].set_index("controller")
    if "optimal" not in m.index:
        return pd.DataFrame()
    lim = m.loc["optimal"]
    rows = []
    for name, r in m.iterrows():
        row = {"controller": name}
        for col, label in (("median_iae_post", "all"), ("median_iae_post_low", "463 K"),
                           ("median_iae_post_high", "473 K")):  # fmt: skip
            row[f"IAE {label}"] = float(r[col])
            row[f"/ limit {label}"] = _ratio(float(r[col]), float(lim[col]))
        rows.append(row)
    return pd.DataFrame(rows)


def yardsticks_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """Adaptive NLGPC and GPC against two floors and the limit (``studies.yardsticks``)."""
    yard = _read_csv(Path(results_dir) / "yardsticks.csv")
    if yard is None:
        return ""
    sol = _read_csv(Path(results_dir) / "yardsticks_limit.csv")
    table = yard.copy()
    for floor in YARDSTICK_FLOORS:
        table[f"IAE / {floor} (10–90 %)"] = [_ratio_cell(r, floor) for _, r in yard.iterrows()]
    has_limit = "ratio_to_optimal" in yard.columns
    if has_limit:
        table["IAE / limit (10–90 %)"] = [_ratio_cell(r, "optimal") for _, r in yard.iterrows()]
    parts = [
        "## Yardsticks: how close to the best achievable",
        "",
        "Two floors per model, both with the plant's true parameters and Table 1's horizons: "
        "NLGPC with `estimator=fixed`, and `controller=nmpc`, a nonlinear MPC on the true "
        "model that optimises u directly (method §10.1, `make studies`; "
        "`results/yardsticks.csv`). A ratio is the controller's post-start-up IAE over the "
        "floor's on the same seed; the table gives its median over seeds and the 10–90 % "
        "range, inf when the controller left the envelope.",
        "",
        *yardstick_findings(yard),
        "",
    ]
    if has_limit:
        parts += [
            "### The limit: full-horizon optimal control",
            "",
            "*The limit* (`optimal`, method §10.2) is the input sequence of the whole run "
            "that minimises the post-start-up IAE of the known, noise-free plant with the "
            "whole setpoint schedule known, inside the input bounds: one NLP over every "
            "input, |e| smoothed to sqrt(e² + ε²) − ε with ε tightened in six decades "
            "(0.1 … 1e-6 of the setpoint span), bounded L-BFGS-B with the exact adjoint "
            "gradient, from four starts on models 1–4 and three on the CSTR (the "
            "noise-free adaptive NLGPC run's inputs, the steady-state inverse of the "
            "schedule, the rest input and, models 1–4, the noise-free NMPC's at N2 = 50); "
            "the best exact IAE "
            "found, an upper bound of the true minimum (`results/yardsticks_limit.csv`). "
            "Its start-up inputs are free, and on models 1–4 it uses them: the output "
            "stays at rest through the first segment, so the first post-start-up segment "
            "(w = 0) costs nothing. *The whole-run limit* (`optimal_whole`) minimises the "
            "IAE from the first sample an input moves instead, as a controller that "
            "follows the first setpoint must (its row holds its post-start-up IAE, and "
            "`median_iae_whole` the whole-run IAE it minimises, to be compared with a "
            "controller's). Every ratio to the limit is paired with the one noise-free "
            "limit (`IAE / limit` in the table; with noise, the median and 10–90 % over "
            "the seeds).",
            "",
            *limit_lines(yard, sol),
            "",
        ]
        ht = horizon_table(yard)
        if not ht.empty:
            parts += [
                "How much the horizon is worth: NMPC on the true model without noise, "
                "N1 = 1, Nu = N2 (`nmpc_N<N2>`).",
                "",
                markdown_table(ht),
                "",
            ]
        st = segment_table(yard)
        if not st.empty:
            parts += [
                "The CSTR by segment: on the way up to 473 K the feed rests on its lower "
                "bound (heating is slow), on the way down to 463 K it does not. A segment's "
                "ratio is not a limit of that segment alone: the limit trades one segment "
                "against the other (it starts heating before the change to 473 K, at the "
                "cost of the 463 K segment).",
                "",
                markdown_table(st),
                "",
            ]
    parts += [
        markdown_table(
            table,
            [
                "model",
                "noise_var",
                "controller",
                "seeds",
                "unstable_frac",
                "median_iae_post",
                *(f"IAE / {floor} (10–90 %)" for floor in YARDSTICK_FLOORS),
                *(["IAE / limit (10–90 %)"] if has_limit else []),
            ],
        ),
        "",
    ]
    return "\n".join(
        parts
        + _figure_lines(figures_dir, report_dir, "yardsticks", YARDSTICKS_CAPTION)
        + _figure_lines(figures_dir, report_dir, "yardsticks_limit", LIMIT_CAPTION)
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
    from ..claims.disturbance import row_id
    from ..claims.scenarios import SCENARIOS

    dist = _read_csv(Path(results_dir) / "disturbances.csv")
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
    from ..claims.table import BEYOND

    claims = _read_csv(Path(results_dir) / "claims.csv")
    if claims is None:
        return None
    rows = claims[claims["claim"].astype(str).str.startswith("C5-")]
    if rows.empty:
        return None
    mv = _read_csv(Path(results_dir) / "multiverse.csv")
    floors = _disturbance_floors(results_dir)
    out = []
    for _, r in rows.iterrows():
        out.append(
            {
                "row": r["claim"],
                "tests": str(r["statement"]).removeprefix(BEYOND).strip(),
                "n": int(r["n"]),
                "pass": _passes(r),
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
    dist = _read_csv(Path(results_dir) / "disturbances.csv")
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
    parts += _cause_lines(results_dir, ("cstr_ti_root_rule", "load_root_rule_model2",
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
        parts + _figure_lines(figures_dir, report_dir, "disturbances", DISTURBANCES_CAPTION)
    )


def _cause_lines(results_dir: Path, ids: Sequence[str]) -> list[str]:
    """One bullet per cause of ``results/causes.csv`` among ``ids``: statement, citation."""
    df = _read_csv(Path(results_dir) / "causes.csv")
    if df is None:
        return []
    rows = df[df["cause"].isin(list(ids))]
    lines = [
        f"- **{r['cause']}** ({r['explains']}). {r['statement']} {_cause_label(r)}: "
        f"{r['citation']}."
        for _, r in rows.iterrows()
    ]
    return [*lines, ""] if lines else []


def _cause_label(r: pd.Series) -> str:
    return "Shown" if r["verdict"] == "shown" else "Not shown (a conjecture)"


def causes_section(results_dir: Path) -> str:
    """Every cause the report and the discussion name, as a counterfactual (results/causes.csv)."""
    df = _read_csv(Path(results_dir) / "causes.csv")
    if df is None:
        return ""
    shown = int((df["verdict"] == "shown").sum())
    return "\n".join(
        [
            "## Causes, computed",
            "",
            "Each sentence of this report or of `docs/discussion.md` that names a cause is a "
            "row here (`experiments/studies/causes.py`, `make studies`; `results/causes.csv`): the "
            "same seeds run with the mechanism and with the one setting that removes it, the "
            "effect with and without, and the mechanism's events in the window where it acts. "
            f"{shown} of {len(df)} causes are shown (the counterfactual removes the effect); "
            "the others are conjectures, and are called so where they are stated.",
            "",
            markdown_table(
                df,
                [
                    "cause",
                    "explains",
                    "counterfactual",
                    "seeds",
                    "effect",
                    "with_cause",
                    "without_cause",
                    "threshold",
                    "event",
                    "events_with",
                    "events_without",
                    "verdict",
                ],
            ),
            "",
            *_cause_lines(results_dir, list(df["cause"])),
        ]
    )


def studies_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """Beyond the paper (method §10.1, ``make studies``): one section per study, each
    present only when its CSV is."""
    sections = (tuning_map_section, yardsticks_section, disturbances_section)
    return "\n".join(s for f in sections if (s := f(results_dir, figures_dir, report_dir)))


def claims_section(results_dir: Path) -> str:
    """The claim verdicts from ``results/claims.csv``, or a note that they were not run."""
    df = _read_csv(Path(results_dir) / "claims.csv")
    parts = ["## The paper's claims, in detail", ""]
    if df is None:
        return "\n".join([*parts, "Claims not evaluated (run `make figures`).", ""])
    cols = [c for c in CLAIM_COLUMNS if c in df.columns] + [
        c for c in df.columns if c not in CLAIM_COLUMNS
    ]
    parts += [
        "Each claim of method §11 is tested on a metric over seeded runs (median and the "
        "10–90 % range over n runs) against a threshold; `results/claims.csv`. `ci_low`, "
        "`ci_high`: the 95 % Wilson score interval of the pass fraction n_pass / n "
        "(`experiments/claims/verdict.py`; it takes no part in the verdict). The table of "
        "claims as data (statement, the paper's words, metric, comparison, threshold and "
        "where it comes from, rule) is `experiments/claims/table/`.",
        "",
        markdown_table(df, cols),
        "",
    ]
    return "\n".join(parts)


def _sweep_summary(df: pd.DataFrame) -> str:
    """A λ sweep summarised: runs per grid point, medians of the metrics, unstable fraction.

    Grouped by whichever of plant, controller, forgetting, orders exist, and the
    λ column; a file without a λ column or known metrics shows its first rows.
    """
    lam = next((c for c in df.columns if "lam" in c.lower()), None)
    metrics = [c for c in SWEEP_METRICS if c in df.columns]
    if lam is None or not metrics:
        return markdown_table(df.head(10))
    keys = [c for c in SWEEP_KEYS if c in df.columns and c != lam] + [lam]
    numeric = df[metrics].apply(pd.to_numeric, errors="coerce")
    grouped = pd.concat([df[keys], numeric], axis=1).groupby(keys, sort=True)
    out = grouped.size().rename("runs").to_frame()
    for m in metrics:
        out[f"{m} (median)" if m != "unstable" else "unstable (fraction)"] = (
            grouped[m].mean() if m == "unstable" else grouped[m].median()
        )
    return markdown_table(out.reset_index())


def sweeps_section(results_dir: Path) -> str:
    """The sweep files that exist, their sizes, and the GPC λ sweep summarised."""
    folder = Path(results_dir) / "sweeps"
    files = sorted(folder.glob("*.csv")) if folder.is_dir() else []
    parts = ["## Sweeps", ""]
    if not files:
        return "\n".join([*parts, "No sweeps in `results/sweeps/` (run `make figures`).", ""])
    listing = pd.DataFrame(
        [
            {"file": f"`sweeps/{f.name}`", "rows": len(d), "columns": ", ".join(d.columns)}
            for f in files
            for d in [pd.read_csv(f)]
        ]
    )
    parts += [markdown_table(listing), ""]
    lam = folder / "gpc_lambda.csv"
    if lam.exists():
        parts += [
            "GPC λ sweep (`sweeps/gpc_lambda.csv`):",
            "",
            _sweep_summary(pd.read_csv(lam)),
            "",
        ]
    return "\n".join(parts)


def _plant_linear_orders(plant: str) -> tuple[int, int] | None:
    """The plant's own linear orders (nA, degree of B_1), or None for the CSTR."""
    from ..app.compose import compose_config

    p = compose_config([f"plant={plant}"]).plant
    if p.kind != "hammerstein":
        return None
    return len(p.A) - 1, len(p.B[0]) - 1


def order_selection_section(results_dir: Path) -> str:
    """Method §8 / A15: the selected GPC orders per plant and the whole table."""
    df = _read_csv(Path(results_dir) / "gpc_order_selection.csv")
    parts = ["## GPC order selection (method §8, A15)", ""]
    if df is None:
        return "\n".join([*parts, "Not run (`results/gpc_order_selection.csv` missing).", ""])
    sel = df[df["selected"].astype(str).str.lower() == "true"].copy()
    own = {p: _plant_linear_orders(p) for p in sel["plant"].unique()}
    sel["plant's own linear (nA, nB)"] = [
        _value(list(own[p])) if own[p] else "" for p in sel["plant"]
    ]
    sel["same"] = [
        own[p] is not None and (int(a), int(b)) == own[p]
        for p, a, b in zip(sel["plant"], sel["nA"], sel["nB"], strict=True)
    ]
    parts += [
        "Linear ARX models A y = B u(t−1) of every candidate order were fitted to "
        "identification data from each plant over its operating range; the score is the "
        "free-run error on validation data, and the fewest parameters close to the best "
        "score are kept (method §8). The GPC runs use these selected orders (A15: "
        "`controller.orders=selected`, the default, with the identification data seeded by "
        "`controller.order_seed`); `controller.orders=plant` gives GPC the plant's own linear "
        "orders instead. Spread of the scores of the candidates with nA ≥ 2, relative to the "
        "best of them: "
        + "; ".join(
            f"{p} {fmt(100 * (g['score'].max() - g['score'].min()) / g['score'].min())} %"
            for p, g in df[df["nA"] >= 2].groupby("plant", sort=True)
        )
        + ".",
        "",
        "Selected orders:",
        "",
        markdown_table(sel.drop(columns=["selected"])),
        "",
        "<details><summary>All candidates</summary>",
        "",
        markdown_table(df),
        "",
        "</details>",
        "",
    ]
    return "\n".join(parts)


def ledger_table(ledger: Sequence[Ambiguity] = LEDGER) -> str:
    """The ambiguity ledger as one markdown table."""
    rows = []
    for a in ledger:
        keys = "<br>".join(
            f"`{s.key}` = `{_value(s.default)}`"
            + (f" ({', '.join(s.overrides)})" if s.overrides else "")
            for s in a.settings
        )
        rows.append(
            {
                "id": a.id,
                "topic": a.topic,
                "the paper": a.paper,
                "switch = default": keys,
                "default": a.default,
                "options": a.options,
                "why": a.why,
            }
        )
    return markdown_table(pd.DataFrame(rows))


def ledger_section() -> str:
    return "\n".join(
        [
            "## Ambiguity ledger (method §12)",
            "",
            "Every place where the paper is silent or contradicts itself is a config switch. "
            "The key and its default below are checked against the composed config by "
            "`tests/test_report.py`; set any of them on the command line, e.g. "
            "`python -m experiments.run experiment=fig3 estimator.dead_zone=0`.",
            "",
            ledger_table(),
            "",
        ]
    )


def timing_section(results_dir: Path) -> str:
    df = _read_csv(Path(results_dir) / "timing.csv")
    if df is None:
        return ""
    return "\n".join(["## Measured times", "", markdown_table(df), ""])


def summary_section(metrics: pd.DataFrame, results_dir: Path = RESULTS) -> str:
    cols = ["figure", "run", "controller", "plant", "iae", "max_abs_offset", "status"]
    df = metrics.reset_index().rename(columns={"name": "run"})
    df = df[df["run"].isin(list(EXPERIMENTS))]
    df.insert(0, "figure", [EXPERIMENTS[n].figure or "extra" for n in df["run"]])
    df["reason"] = df["reason"].fillna("")
    return "\n".join(
        [
            "## The runs at a glance",
            "",
            "From `results/metrics.csv` (method §13: IAE of w − y over the run, the largest "
            "steady-state segment offset, the run's status; a stopped run has infinite error "
            "metrics).",
            "",
            markdown_table(df, [*cols, "reason"]),
            "",
            "The tuning each run used (its stored config, `results/configs/<run>.yaml`):",
            "",
            markdown_table(setup_table(results_dir, list(df["run"]))),
            "",
        ]
    )


def findings_section(results_dir: Path) -> str:
    """NLGPC's steady-state error against λ, measured and predicted (sweeps/nlgpc_lambda_bias)."""
    df = _read_csv(Path(results_dir) / "sweeps" / "nlgpc_lambda_bias.csv")
    if df is None:
        return ""
    cols = [c for c in ("lam", "offset_post", "predicted_bias", "iae") if c in df.columns]
    rel = (df["offset_post"] - df["predicted_bias"]).abs() / df["predicted_bias"].abs()
    return "\n".join(
        [
            "## NLGPC's weight on x: measured and predicted steady-state error",
            "",
            f"Model 1 with its true parameters (fixed estimator), no noise, λ from "
            f"{fmt(df['lam'].min())} to {fmt(df['lam'].max())} "
            "(`sweeps/nlgpc_lambda_bias.csv`; predicted = w·κ/(1 + κ), "
            "`nlgpc.noise.lambda_bias`): the measured offset differs from the prediction by "
            f"at most {fmt(100 * float(rel.max()))} % of it.",
            "",
            markdown_table(df, cols),
            "",
        ]
    )


def build_report(
    results_dir: Path = RESULTS, figures_dir: Path = FIGURES, report_path: Path = REPORT
) -> str:
    """The text of REPORT.md from ``results_dir`` (figures linked relative to ``report_path``)."""
    results_dir, figures_dir = Path(results_dir), Path(figures_dir)
    report_dir = Path(report_path).resolve().parent
    metrics = read_metrics(results_dir)
    sections = [
        header_section(metrics),
        verdict_section(results_dir),
        summary_section(metrics, results_dir),
        "## The figures\n",
    ]
    for name in EXPERIMENTS:
        if name in metrics.index:
            sections.append(
                figure_section(name, results_dir, metrics, figures_dir.resolve(), report_dir)
            )
    sections += [
        comparison_section(figures_dir.resolve(), report_dir),
        claims_section(results_dir),
        constraints_section(results_dir, figures_dir.resolve(), report_dir),
        studies_section(results_dir, figures_dir.resolve(), report_dir),
        causes_section(results_dir),
        multiverse_section(results_dir, figures_dir.resolve(), report_dir),
        findings_section(results_dir),
        sweeps_section(results_dir),
        order_selection_section(results_dir),
        ledger_section(),
        timing_section(results_dir),
    ]
    return "\n".join(s for s in sections if s).rstrip() + "\n"


def write_report(
    results_dir: Path = RESULTS, figures_dir: Path = FIGURES, report_path: Path = REPORT
) -> Path:
    """Write REPORT.md atomically; its path."""
    write_text(build_report(results_dir, figures_dir, report_path), Path(report_path))
    return Path(report_path)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=RESULTS, help="results folder to read")
    parser.add_argument("--figures", type=Path, default=FIGURES, help="figures folder to link")
    parser.add_argument("--out", type=Path, default=REPORT, help="report file to write")
    args = parser.parse_args(argv)
    path = write_report(args.results, args.figures, args.out)
    print(f"report -> {path}")


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
