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
from experiments.figures import load_run as load_figure_run
from experiments.figures import output_stem, read_metrics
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
Complex Processes”, *Ind. Eng. Chem. Res.* 1996, 35, 3539–3546: the adaptive nonlinear
GPC (NLGPC) for Hammerstein and bilinear processes, compared with Clarke's adaptive GPC on
the paper's four difference-equation models (Figures 1–7), one extra run (GPC on the
bilinear model 4, which the paper does not show) and the adiabatic CSTR of Agarwal and
Seborg (Figure 8). What was built, and every place where the paper had to be read, is in
`SPEC.md`; the ambiguities and their switches are tabulated at the end of this report.

**Regenerate.** `make figures` runs the nine paper experiments (Figures 1–8 and GPC on
model 4) and two heavily penalised GPC runs, the GPC order selection, the claim checks
and their sweeps (`python -m experiments.reproduce`), draws `figures/` from the stored
trajectories and writes this file (`python -m experiments.report`). `make report`
rewrites only this file from `results/`; `python -m experiments.figures` redraws only
the figures from the stored CSVs, without simulating.

**What does not depend on the machine's state.** Every run draws its noise from a numpy
`Generator` seeded from the config (`seed` below): the same configuration gives the same
numbers bit for bit. The figures are byte-identical when redrawn from the same CSVs (no
timestamps or version strings in the PNG/PDF metadata), and this report has no
timestamp: from unchanged `results/` it is the same file. Every number in the tables below
is read from `results/`; none is typed.
"""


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


def setup_table() -> pd.DataFrame:
    """The composed config of each paper experiment (the tuning actually run)."""
    from experiments.compose import compose_config

    rows = []
    for name in EXPERIMENTS:
        cfg = compose_config([f"experiment={name}"])
        c, e, p = cfg.controller, cfg.estimator, cfg.plant
        rows.append(
            {
                "run": name,
                "plant": p.name,
                "controller": c.kind,
                "N1": c.N1,
                "N2": c.N2,
                "Nu": c.Nu,
                "λ": c.lam,
                "P": _value(list(c.P)),
                "T": _value(list(c.T)),
                "forgetting": e.forgetting,
                "dead zone": e.dead_zone,
                "P0": e.P0,
                "u bounds": _value(list(p.u_bounds)),
                "samples": cfg.samples,
                "seed": cfg.seed,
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
    cols = [c for c in METRIC_COLUMNS if c in metrics.columns]
    parts += [markdown_table(metrics.loc[[name]], cols), ""]
    notes = figure_notes(name, results_dir, metrics)
    parts += [f"- {n}" for n in notes] + [""]
    return "\n".join(parts)


def claims_section(results_dir: Path) -> str:
    """The claim verdicts from ``results/claims.csv``, or a note that they were not run."""
    df = _read_csv(Path(results_dir) / "claims.csv")
    parts = ["## The paper's claims", ""]
    if df is None:
        return "\n".join([*parts, "Claims not evaluated (run `make figures`).", ""])
    cols = [c for c in CLAIM_COLUMNS if c in df.columns] + [
        c for c in df.columns if c not in CLAIM_COLUMNS
    ]
    parts += [
        "Each claim of SPEC §11 is tested on a metric over seeded runs (median and the "
        "10–90 % range over n runs) against a threshold; `results/claims.csv`.",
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
    """SPEC §8 / A15: the selected GPC orders per plant and the whole table."""
    df = _read_csv(Path(results_dir) / "gpc_order_selection.csv")
    parts = ["## GPC order selection (SPEC §8, A15)", ""]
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
        "free-run error on validation data, and the fewest parameters within 2 % of the best "
        "score are kept. The GPC runs use these selected orders (A15: "
        "`controller.orders=selected`, the default, with the identification data seeded by "
        "`controller.order_seed`); `controller.orders=plant` gives GPC the plant's own linear "
        "orders instead. For models 2–4 every candidate with nA >= 2 scores within a few per "
        "cent of the others: no linear order can fit a curved gain, so which one is kept "
        "is close to arbitrary.",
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
            "## Ambiguity ledger (SPEC §12)",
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


def summary_section(metrics: pd.DataFrame) -> str:
    cols = ["figure", "run", "controller", "plant", "iae", "max_abs_offset", "unstable_at"]
    df = metrics.reset_index().rename(columns={"name": "run"})
    df = df[df["run"].isin(list(EXPERIMENTS))]
    df.insert(0, "figure", [EXPERIMENTS[n].figure or "extra" for n in df["run"]])
    df["reason"] = df["reason"].fillna("")
    return "\n".join(
        [
            "## The runs at a glance",
            "",
            "From `results/metrics.csv` (SPEC §13: IAE of w − y over the run, the largest "
            "segment offset; a stopped run has infinite error metrics and `unstable_at` ≥ 0).",
            "",
            markdown_table(df, [*cols, "reason"]),
            "",
            "The tuning each run used (the composed config):",
            "",
            markdown_table(setup_table()),
            "",
        ]
    )


FINDINGS = """\
## Findings beyond the verdicts

- **NLGPC weights x itself, not Δx (eq. 33).** With λ > 0 the optimum keeps a
  steady-state error even with a perfect model, w·κ/(1 + κ) with κ = λ·A(1)/Σ s_i
  (s_i the step response of 1/A over the cost horizon). At the paper's λ = 1e-4 it is
  invisible; it grows linearly with λ (table below: model 1, true parameters, no noise).
  The integral action the paper derives in §3.1.2 holds for λ → 0.
- **The start-up is identification.** Every loop starts from b_0j = 1, other estimates
  1e-3 (A10), so the first 10–20 samples are large excursions while RLS converges. GPC on
  models 2–4 at Table 1's λ = 1e-4 leaves the |y| ≤ 100 envelope during the start-up in
  every seed (C2b, C3b: the sample is in their reasons): an early blow-up rather than the
  slow, offset-ridden response the paper describes; heavily penalised (λ = 1, the extra
  runs) GPC does show that response. NLGPC also blows up in the start-up in a few seeds
  (the unstable counts in the C2a, C4a and C7 reasons).
- **At the lower setpoint the quadratic's vertex binds.** For models 2–4 at w = 0 the
  optimal x often lies below the minimum of the estimated x(u) on the right-gain branch,
  so x is clipped and u sits at −b̂_01/(2 b̂_02) (`x_clips` in the figure tables); y then
  sits slightly above 0. The offset this leaves is within the noise threshold of the size
  tests (C2a, C3a, C4a) but it is systematic: the sign-test rows (C2f, C3f, C4b) show it
  has the same sign in almost every seed.
- **Verdicts near the boundary.** The rule calls a sub-claim reproduced when at least
  90 % of the seeds pass; several NLGPC rows pass with 18 or 19 of 20 (the pass count is
  in each reason), the seeds that fail being start-up blow-ups. With 20 seeds a pass
  fraction is uncertain by about ±0.15, so those verdicts are not sharp.
- **Exact tracking needs N1 = N2 = d + 1.** The paper's remark after eq. 57 (the output
  tracks the reference exactly at the sampling instants) holds in our tests for
  N1 = N2 = d + 1 and λ = 0; with Table 1's N1 = 2, N2 = 3, Nu = 1 the output converges
  to the setpoint geometrically instead.
- **NLGPC's input rings.** On model 1, u = x/B_1 and B_1 has a zero at −0.928, so the
  weight on x leaves u lightly damped: NLGPC is "more active" all the time, not only at
  setpoint changes (C1b, and `act_between_ratio` in `sweeps/c1_model1.csv`).
- **The CSTR's 473 K setpoint sits next to the Fi lower bound.** At Fi = 1e4 kg/h the
  stable steady state is 473.6 K, so Fi rests on the bound for part of every 473 K
  segment, and the dead zone then freezes the estimator (C6e; `skips_at_bound` in
  `sweeps/cstr_ts_dead_zone.csv`).
"""

DEPARTURES = """\
## Where this replication departs from, or corrects, the spec

- **C5 / SPEC §5:** "no steady-state error whatever the modelling error" is stated for
  any λ; with the weight on x it holds only as λ → 0 (see Findings).
- **SPEC §13 offset window:** read as the 10 samples ending at the sample where the
  controller first sees the next change, i.e. N2 − d − 1 samples before the segment's
  last sample.
- **SPEC §7:** a zero of dφ/du that does not change sign (an inflection of a cubic) does
  not split a monotone interval; the two pieces are merged.
- **A15:** SPEC gives no default; the GPC runs use the §8 selection, as the paper says it
  did, run once per plant with its own seed (`controller.order_seed`).
- **CSTR RK4:** SPEC asks for one sample of RK4 within 1e-6 K of a tight reference; with
  10 sub-steps that holds only for Fi ≤ 1e4 kg/h, so the default is 20 sub-steps
  (error < 1e-4 K up to the upper Fi bound) and the test checks 1e-6 K at 60 sub-steps.
- **Model 2's reachable range:** its steady-state output has a minimum of −0.146 at
  u ≈ −1.16; under the §7 rule with the estimated vertex the lowest reachable output is
  about −0.12, well below the setpoint range used.
"""


def findings_section(results_dir: Path) -> str:
    """Observations of this replication, with the λ-bias table from the sweeps."""
    parts = [FINDINGS]
    df = _read_csv(Path(results_dir) / "sweeps" / "nlgpc_lambda_bias.csv")
    if df is not None:
        cols = [c for c in ("lam", "offset_post", "predicted_bias", "iae") if c in df.columns]
        parts += [
            "NLGPC's steady-state error against λ (`sweeps/nlgpc_lambda_bias.csv`; "
            "predicted = w·κ/(1 + κ)):",
            "",
            markdown_table(df, cols),
            "",
        ]
    return "\n".join(parts)


def build_report(
    results_dir: Path = RESULTS, figures_dir: Path = FIGURES, report_path: Path = REPORT
) -> str:
    """The text of REPORT.md from ``results_dir`` (figures linked relative to ``report_path``)."""
    results_dir, figures_dir = Path(results_dir), Path(figures_dir)
    report_dir = Path(report_path).resolve().parent
    metrics = read_metrics(results_dir)
    sections = [HEADER, summary_section(metrics), "## The figures\n"]
    for name in EXPERIMENTS:
        if name in metrics.index:
            sections.append(
                figure_section(name, results_dir, metrics, figures_dir.resolve(), report_dir)
            )
    sections += [
        claims_section(results_dir),
        findings_section(results_dir),
        DEPARTURES,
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
