"""REPORT.md, the replication report, generated from ``results/`` (no typed numbers).

    python -m experiments.report        # or: make report (tables), make figures (all)

Every table is read from the CSVs the experiments wrote: ``results/metrics.csv``,
``results/trajectories/``, ``results/claims.csv``, ``results/sweeps/*.csv``,
``results/gpc_order_selection.csv`` and, if present, ``results/timing.csv``. The
prose quoting the paper is fixed text. The ambiguity ledger comes from
:mod:`experiments.ledger`. The report carries no timestamp: the same results give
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

from experiments.claims import COLUMNS as CLAIMS_TABLE_COLUMNS
from experiments.figures import band_facts, output_stem, read_bands, read_metrics
from experiments.figures import load_run as load_figure_run
from experiments.io import FIGURES, RESULTS, ROOT, write_text
from experiments.ledger import LEDGER, Ambiguity
from experiments.paper import EXPERIMENTS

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
`results/` by `experiments/report.py`; none is typed.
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
            "(`python -m experiments.reproduce`), draws `figures/` from the stored "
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
    from experiments.figures import read_config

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
        f"the run above drawn over it. {facts.sentence()}{width}",
        "",
    ]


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


def we_find(df: pd.DataFrame, claim: str) -> str:
    """The verdict table's short "we find" cell of ``claim``, from claims.csv."""
    subs = _counted(df, claim)
    missed = subs[subs["verdict"] != "reproduced"]
    if subs.empty:
        return "no counted sub-claim"
    if missed.empty:
        return (
            "the counted sub-claim reproduced"
            if len(subs) == 1
            else (f"all {len(subs)} counted sub-claims reproduced")
        )
    parts = [f"{r['claim']} {r['verdict']} ({_passes(r)})" for _, r in missed.iterrows()]
    return f"{len(subs) - len(missed)} of {len(subs)} reproduced; " + ", ".join(parts)


def key_number(df: pd.DataFrame, claim: str) -> str:
    """The counted sub-claim with the lowest pass fraction, as ``C2e: 1/20 pass``."""
    subs = _counted(df, claim)
    if subs.empty:
        return ""
    frac = subs["n_pass"] / subs["n"].where(subs["n"] > 0)
    r = subs.loc[frac.fillna(-1).idxmin()]
    return f"{r['claim']}: {_passes(r)} pass"


def verdict_section(results_dir: Path) -> str:
    """The one-screen verdict table (one line per claim), then the findings' lines."""
    from experiments.claims.table import BEYOND, CLAIMS_TABLE
    from experiments.claims.verdict import PASS_REPRODUCED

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
                "verdict": top["verdict"].iloc[0],
                "key number": key_number(df, c.id),
            }
        )
    findings = df[df["kind"] == "finding"]
    parts += [
        f"The paper's claims (verdict rule in the README: a sub-claim is reproduced when at "
        f"least {PASS_REPRODUCED:.0%} of its runs pass, a claim when all its counted "
        "sub-claims are):",
        "",
        markdown_table(pd.DataFrame(rows)),
        "",
    ]
    if not findings.empty:
        frows = [
            {
                "id": r["claim"],
                "finding": r["statement"],
                "we find": r["verdict"],
                "numbers": f"{_passes(r)}, threshold {fmt(r['threshold_value'])}",
            }
            for _, r in findings.iterrows()
        ]
        parts += [
            "Findings of this replication (not claims of the paper; not counted):",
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
                "verdict": r["verdict"],
                "numbers": f"{_passes(r)} pass, median {fmt(r['median'])}, threshold "
                f"{r['threshold']}",
            }
            for _, r in beyond.iterrows()
        ]
        parts += [
            "The claims beyond what the paper tested (the GPC tuning map's best tuning, "
            "disturbances; not counted, same verdict rule):",
            "",
            markdown_table(pd.DataFrame(brows)),
            "",
        ]
    return "\n".join(parts)


def comparison_section(figures_dir: Path, report_dir: Path) -> str:
    """The comparison figures, NLGPC and GPC on the same axes, model by model."""
    from experiments.paper import COMPARISONS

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
        "`python -m experiments.constraints`).",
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


def multiverse_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """The claims under each ledger reading (``make multiverse``), if it has been run."""
    if not (Path(results_dir) / "multiverse.csv").exists():
        return ""
    from experiments.multiverse import multiverse_section as section

    return section(results_dir, figures_dir, report_dir)


def studies_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """Beyond the paper (method §10.1, ``make studies``): tuning map, yardsticks, disturbances."""
    rd = Path(results_dir)
    best = _read_csv(rd / "gpc_best_vs_nlgpc.csv")
    yard = _read_csv(rd / "yardsticks.csv")
    dist = _read_csv(rd / "disturbances.csv")
    tmap = _read_csv(rd / "gpc_tuning_map.csv")
    if best is None and yard is None and dist is None:
        return ""
    parts = ["## Studies beyond the paper", "", "Written by `make studies` (method §10.1).", ""]
    if best is not None and tmap is not None:
        per_model = tmap.groupby("model").size()
        stable = tmap[tmap["unstable_frac"] == 0].groupby("model").size()
        counts = ", ".join(
            f"{m}: {int(stable.get(m, 0))} of {int(n)}" for m, n in per_model.items()
        )
        parts += [
            "**GPC tuning map** (`results/gpc_tuning_map.csv`): tunings with every seed "
            f"stable, per model: {counts}. The best of them against NLGPC at Table 1's "
            "tuning on the same seeds (`results/gpc_best_vs_nlgpc.csv`):",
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
        png = Path(figures_dir) / "gpc_tuning_map.png"
        if png.exists():
            parts += [f"![gpc_tuning_map]({Path(os.path.relpath(png, report_dir)).as_posix()})", ""]
    if yard is not None:
        parts += [
            "**Yardsticks** (`results/yardsticks.csv`): median post-start-up IAE as a ratio "
            "to NLGPC with the true parameters and to `controller=nmpc` on the true model:",
            "",
            markdown_table(
                yard,
                [
                    "model",
                    "noise_var",
                    "controller",
                    "seeds",
                    "unstable_frac",
                    "median_iae_post",
                    "ratio_to_nlgpc_fixed",
                    "ratio_to_nmpc",
                ],
            ),
            "",
        ]
    if dist is not None:
        parts += [
            "**Disturbances** (`results/disturbances.csv`; pass: no seed newly unstable and "
            "the median offset after the disturbance within the threshold):",
            "",
            markdown_table(
                dist,
                [
                    "scenario",
                    "model",
                    "controller",
                    "disturbance",
                    "seeds",
                    "new_unstable",
                    "median_offset_after",
                    "threshold",
                    "verdict",
                ],
            ),
            "",
        ]
    return "\n".join(parts)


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
        "where it comes from, rule) is `experiments/claims/table.py`.",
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
    from experiments.compose import compose_config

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
    main()
