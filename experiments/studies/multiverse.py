"""The claims under every reading of the paper and of the analysis: a multiverse.

For every ledger item (method §12) with an alternative reading, every row of the
claims table (method §11: C1–C7 and the rows beyond the paper, the tuning-map
re-reads and the disturbance rows) is evaluated again with that one item switched
and every other at its default. The analysis's own choices (method §11.1: the
offset threshold, the offset window, the verdict rule's cut-offs, the disturbance
floor; :data:`experiments.claims.analysis.ANALYSIS_SWITCHES`) are switches too:
they re-judge the default reading's stored per-seed records, with no new runs.

A switch is a set of config settings plus the plants and controllers it applies
to (:data:`SWITCHES`, with a reason per option): the configs refuse unknown keys,
and some readings only exist for some plants (A11 Ts is a CSTR key, A15 GPC's
orders a GPC key, A3 is model 1's A). A run
gets a switch's settings only if its composed config holds every key, its plant
and controller are among the switch's, and the run does not set one of the keys
itself (a claim that sweeps a key, e.g. C6's Ts × dead-zone grid, keeps its
sweep). The run is then filed under its own key, so the claim code is the same;
a run the switch does not reach is the default reading's run, reused (same key,
same seeds: the same numbers), not run again. Every switch of :data:`SWITCHES`
is run, so a reading added there reaches the CSV, the robustness labels and the
report with no other edit.

    python -m experiments.studies.multiverse [--seeds N] [--workers 2]
    # writes results/multiverse.csv, figures/multiverse.{png,pdf},
    #        figures/multiverse_spec_curve.{png,pdf}, and relabels results/claims.csv

The seeds are the claims' (``results/claims_seeds.json``) unless ``--seeds`` says
otherwise; with fewer, the default reading's rows are taken from ``claims.csv`` (one
verdict per row) and the other readings' ``seeds`` column says how many they had.

``results/multiverse.csv``: one row per (reading, claims-table row) with the
verdict, ``n``, ``n_pass``, the median and q10/q90 of the row's metric,
``default`` (true for the default reading), ``applied`` (whether the switch
reached any run of that row; if not, the row repeats the default's; an analysis
choice re-judges every row) and ``seeds`` (noise seeds per stochastic run).
:func:`flips` says which readings change which verdicts, and
:func:`experiments.claims.robust.labels` turns them into ``claims.csv``'s
``robust`` column; :func:`multiverse_section` writes REPORT.md's section from
the CSV alone.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from ..app.compose import compose_config
from ..app.io import FIGURES, RESULTS, write_csv
from ..app.schemas import CSTRConfig
from ..claims.analysis import ANALYSIS_SWITCHES, AnalysisSwitch
from ..claims.evaluate import judge_claims, row_runs, run_claims
from ..claims.plan import RunKey, Task, Value, execute

DIFF_PLANTS = ("model1", "model2", "model3", "model4", "custom")  # difference-equation plants
DEFAULT = "default"  # the option name of the ledger's default reading


@dataclass(frozen=True)
class Switch:
    """One alternative reading of one ledger item, as config settings.

    Attributes
    ----------
    ledger
        The ledger id (A1 … A18).
    option
        A short name of the reading (also the figure's column label).
    settings
        The config settings that make the reading.
    plants
        Plant names (``cfg.plant.name``) it applies to; ``None``: every plant with the keys.
    controllers
        Controller kinds it applies to; ``None``: every controller with the keys.
    reason
        Why this is the alternative reading and why it applies where it does.
    """

    ledger: str
    option: str
    settings: tuple[tuple[str, Value], ...]
    plants: tuple[str, ...] | None
    controllers: tuple[str, ...] | None
    reason: str

    @property
    def label(self) -> str:
        """``A1 noise_var=0.0001``: the ledger id and the option."""
        return f"{self.ledger} {self.option}"


def _cstr_ts(ts: float) -> tuple[tuple[str, Value], ...]:
    """Ts = ``ts`` min with the RK4 sub-step kept at the default's (as C6d's sweep does)."""
    h = CSTRConfig.Ts_min / CSTRConfig.n_sub
    return (("plant.Ts_min", float(ts)), ("plant.n_sub", max(CSTRConfig.n_sub, math.ceil(ts / h))))


SWITCHES: tuple[Switch, ...] = (
    Switch(
        "A1",
        "noise_var=1e-4",
        (("plant.noise_var", 1e-4),),
        DIFF_PLANTS,
        None,
        "The other printed variance (§3.1); the CSTR has no equation noise (A18).",
    ),
    Switch(
        "A2",
        "period=25",
        (("period", 25),),
        None,
        None,
        "Half the default period: eight setpoint segments in 200 samples; the paper "
        "gives no period for models 1–4 and the CSTR's is applied everywhere by default.",
    ),
    Switch(
        "A2",
        "period=100",
        (("period", 100),),
        None,
        None,
        "Twice the default period: two segments, more time to settle each step.",
    ),
    Switch(
        "A3",
        "A=[1,-0.7771]",
        (("plant.A", "[1.0,-0.7771]"),),
        ("model1",),
        None,
        "Table 1's printed model-1 A read as first order (the two q^-1 terms summed); "
        "only model 1 is concerned.",
    ),
    Switch(
        "A4",
        "future_x=zero",
        (("controller.future_x", "zero"),),
        None,
        ("nlgpc",),
        "The other convention for x beyond Nu; an NLGPC key.",
    ),
    Switch(
        "A5",
        "bilinear_lag=1",
        (("plant.bilinear_lag", 1),),
        ("model4",),
        None,
        "Eq. 61 as printed pairs u(t−1) with y(t−2); only model 4 is bilinear (the "
        "controller's model follows the plant's lag).",
    ),
    Switch(
        "A6",
        "predictor=parallel",
        (("controller.predictor", "parallel"),),
        None,
        ("nlgpc",),
        "Eq. 23's parallel-model form under adaptation; an NLGPC key.",
    ),
    Switch(
        "A7",
        "regressors=incremental",
        (("estimator.regressors", "incremental"),),
        None,
        None,
        "Δ-differenced regressors, the other usual RLS form; an RLS key (not the fixed estimator).",
    ),
    Switch(
        "A8",
        "dead_zone=0",
        (("estimator.dead_zone", 0.0),),
        None,
        None,
        "No dead zone: the adaptation never switches off.",
    ),
    Switch(
        "A8",
        "dead_zone=0.01",
        (("estimator.dead_zone", 1e-2),),
        None,
        None,
        "Ten times the default threshold (C6's sweep range).",
    ),
    Switch(
        "A9",
        "forgetting=0.98",
        (("estimator.forgetting", 0.98),),
        None,
        None,
        "The low end of the paper's range 0.98–1.",
    ),
    Switch(
        "A10",
        "b_sign=positive",
        (("estimator.b_sign", "positive"),),
        None,
        None,
        "Paper-literal b_0j = +1 also for the CSTR (negative gain); models 1–4 have a "
        "positive gain, so there it changes nothing.",
    ),
    Switch(
        "A10",
        "theta0_small=1e-6",
        (("estimator.theta0_small", 1e-6),),
        None,
        None,
        '"Very small numbers" read as 1e-6 instead of 1e-3.',
    ),
    Switch(
        "A11",
        "Ts=0.5",
        _cstr_ts(0.5),
        ("cstr",),
        None,
        "Half the default CSTR sampling interval; a CSTR key.",
    ),
    Switch(
        "A11",
        "Ts=2",
        _cstr_ts(2.0),
        ("cstr",),
        None,
        "Twice the default CSTR sampling interval (RK4 sub-step kept); a CSTR key.",
    ),
    Switch(
        "A12",
        "scaling=raw",
        (("plant.scaling", "raw"),),
        ("cstr",),
        None,
        "Raw units (K, kg/h) with the paper's tuning as printed; a CSTR key.",
    ),
    Switch(
        "A13",
        "To0=483",
        (("plant.To0", 483.0),),
        ("cstr",),
        None,
        "A start 10 K (one setpoint step) above the first setpoint; a CSTR key.",
    ),
    Switch(
        "A14",
        "root_rule=nearest",
        (("controller.root_rule", "nearest"),),
        None,
        ("nlgpc",),
        "Any real root in bounds closest to u(t−1); an NLGPC key.",
    ),
    Switch(
        "A14",
        "root_rule=newton",
        (("controller.root_rule", "newton"),),
        None,
        ("nlgpc",),
        "Paper-literal Newton iteration (eq. 55–57); an NLGPC key.",
    ),
    Switch(
        "A15",
        "orders=plant",
        (("controller.orders", "plant"),),
        None,
        ("gpc",),
        "GPC's orders from the plant's linear part instead of the §8 selection; a GPC key.",
    ),
    Switch(
        "A16",
        "N1=1",
        (("controller.N1", 1),),
        (*DIFF_PLANTS[:4], "cstr"),
        None,
        "The text's rule N1 = d + 1 = 1; not on C7's plants, whose horizons are set "
        "for their own dead time.",
    ),
    Switch(
        "A17",
        "preview=false",
        (("controller.preview", False),),
        None,
        None,
        "No setpoint preview: w held at its current value over the horizon.",
    ),
    Switch(
        "A18",
        "noise_std=0.1",
        (("plant.noise_std", 0.1),),
        ("cstr",),
        None,
        "Measurement noise σ = 0.1 K on the CSTR (C6b's level); a CSTR key.",
    ),
    Switch(
        "A19",
        "start=identified",
        (("estimator.start", "identified"),),
        DIFF_PLANTS,
        None,
        "GPC (and NLGPC, for symmetry) started from a least-squares fit of its own model on "
        'the §8 identification data (§3.1: the best-fitting CARMA models "were used in the '
        'GPC design routine") instead of b_0j = 1 and 1e-3; an RLS key, difference-equation '
        "plants only (the CSTR has no identification experiment).",
    ),
)


@cache
def _config(key: RunKey):
    return compose_config(list(key.overrides()))


def applies(switch: Switch, key: RunKey) -> bool:
    """Whether ``switch`` is applied to the run ``key`` (see the module docstring)."""
    own = {k for k, _ in key.settings}
    if any(k in own for k, _ in switch.settings):
        return False
    cfg = _config(key)
    if switch.plants is not None and cfg.plant.name not in switch.plants:
        return False
    if switch.controllers is not None and cfg.controller.kind not in switch.controllers:
        return False
    missing = object()
    return all(OmegaConf.select(cfg, k, default=missing) is not missing for k, _ in switch.settings)


class Applier:
    """The ``extra`` of :func:`~experiments.claims.evaluate.evaluate_claims` for one switch.

    Records the keys it applied the switch to (``applied``).
    """

    def __init__(self, switch: Switch) -> None:
        self.switch = switch
        self.applied: set[RunKey] = set()

    def __call__(self, key: RunKey) -> tuple[tuple[str, Value], ...]:
        if not applies(self.switch, key):
            return ()
        self.applied.add(key)
        return self.switch.settings


def _rows(table: pd.DataFrame, reading: Switch | AnalysisSwitch | None, seeds: int,
          applied: set[RunKey] | None) -> list[dict[str, object]]:  # fmt: skip
    """The CSV rows of one reading's claims table."""
    out = []
    for r in table.itertuples(index=False):
        if reading is None or isinstance(reading, AnalysisSwitch):
            hit = reading is not None  # an analysis choice re-judges every row
        else:
            hit = any(row_runs(r.claim)(k) for k in applied or ())
        out.append(
            {
                "ledger": reading.ledger if reading else DEFAULT,
                "option": reading.option if reading else DEFAULT,
                "claim": r.claim,
                "kind": r.kind,
                "counted": bool(r.counted),
                "verdict": r.verdict,
                "n": int(r.n),
                "n_pass": int(r.n_pass),
                "median": r.median,
                "q10": r.q10,
                "q90": r.q90,
                "default": reading is None,
                "applied": hit,
                "seeds": seeds,
            }
        )
    return out


def reusing(cache: dict[RunKey, pd.DataFrame]):  # type: ignore[no-untyped-def]
    """An executor that takes a task's records from ``cache`` (the default reading's, same
    seeds) when its key is there, and runs the others."""

    def run(tasks: Sequence[Task], workers: int) -> dict[RunKey, pd.DataFrame]:
        todo = [t for t in tasks if t.key not in cache]
        out = execute(todo, workers) if todo else {}
        return {t.key: cache[t.key] if t.key in cache else out[t.key] for t in tasks}

    return run


def run_multiverse(
    seeds: Sequence[int],
    workers: int = 2,
    switches: Sequence[Switch] = SWITCHES,
    claims: Sequence[str] | None = None,
    analysis_switches: Sequence[AnalysisSwitch] = ANALYSIS_SWITCHES,
    default_table: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """Evaluate the claims at the default and under each switch; the rows of the CSV.

    ``default_table``: the default reading's rows to write instead of this run's own (the
    committed ``claims.csv`` when the other readings run fewer seeds than it has).
    """
    kw = {} if claims is None else {"claims": tuple(claims)}
    seeds = list(seeds)
    t0 = time.perf_counter()
    frames = run_claims(seeds=seeds, workers=workers, **kw)
    base = judge_claims(frames, **kw).table
    shown = base if default_table is None else default_table
    n_default = len(seeds) if default_table is None else int(default_table.attrs.get("seeds", 0))
    rows = _rows(shown, None, n_default or len(seeds), None)
    print(f"multiverse: default: {time.perf_counter() - t0:.1f} s", flush=True)
    errors: list[str] = []
    for sw in switches:
        t0 = time.perf_counter()
        applier = Applier(sw)
        try:
            f = run_claims(seeds=seeds, workers=workers, extra=applier,
                           execute_fn=reusing(frames), **kw)  # fmt: skip
            table = judge_claims(f, **kw).table
        except Exception as e:  # a reading that cannot be run is recorded, not fatal
            print(f"multiverse: {sw.label}: {type(e).__name__}: {e}", flush=True)
            errors.append(f"{sw.label}: {type(e).__name__}: {e}")
            continue
        rows += _rows(table, sw, len(seeds), applier.applied)
        print(f"multiverse: {sw.label}: {time.perf_counter() - t0:.1f} s", flush=True)
    for asw in analysis_switches:
        table = judge_claims(frames, analysis=asw.analysis, **kw).table
        rows += _rows(table, asw, len(seeds), None)
    if errors:
        print("multiverse: readings that failed to run:\n  " + "\n  ".join(errors))
    return pd.DataFrame(rows)


# --- Reading the CSV -------------------------------------------------------------------------


def flips(df: pd.DataFrame) -> pd.DataFrame:
    """The (option, claim row) pairs whose verdict differs from the default reading's.

    Returns the columns ``ledger, option, claim, default_verdict, verdict, n, n_pass``,
    in the CSV's order.
    """
    base = df[df["default"].astype(bool)].set_index("claim")["verdict"]
    alt = df[~df["default"].astype(bool)].copy()
    alt["default_verdict"] = alt["claim"].map(base)
    out = alt[alt["verdict"] != alt["default_verdict"]]
    return out[["ledger", "option", "claim", "default_verdict", "verdict", "n", "n_pass"]]


def flips_by_claim(df: pd.DataFrame) -> dict[str, list[str]]:
    """For each claims-table row (in the CSV's order), the readings that flip its verdict."""
    f = flips(df)
    claims = list(dict.fromkeys(df["claim"]))
    return {c: [f"{r.ledger} {r.option}" for r in f[f["claim"] == c].itertuples()] for c in claims}


# --- Figures ---------------------------------------------------------------------------------

_COLOURS = {
    "reproduced": "#4daf4a",
    "partly": "#ffcc33",
    "not reproduced": "#e41a1c",
    "finding: systematic": "#377eb8",
    "finding: holds": "#377eb8",
    "finding: not systematic": "#bbbbbb",
    "finding: does not hold": "#bbbbbb",
    "not testable": "#e0e0e0",
}


def plot_grid(df: pd.DataFrame, path: Path) -> None:
    """Claims × options, colour = verdict; a flipped cell carries a black ×."""
    options = list(dict.fromkeys(zip(df["ledger"], df["option"], strict=True)))
    claims = list(dict.fromkeys(df["claim"]))
    base = df[df["default"].astype(bool)].set_index("claim")["verdict"]
    cell = df.set_index(["ledger", "option", "claim"])
    fig, ax = plt.subplots(figsize=(0.32 * len(options) + 2.5, 0.2 * len(claims) + 2.0))
    for j, (led, opt) in enumerate(options):
        for i, c in enumerate(claims):
            r = cell.loc[(led, opt, c)]
            ax.add_patch(plt.Rectangle((j, i), 1, 1, color=_COLOURS.get(r["verdict"], "white")))
            if r["verdict"] != base[c]:
                ax.text(j + 0.5, i + 0.5, "×", ha="center", va="center", fontsize=9)
            elif not bool(r["default"]) and not bool(r["applied"]):
                ax.text(j + 0.5, i + 0.5, "·", ha="center", va="center", fontsize=7, alpha=0.5)
    ax.set_xlim(0, len(options))
    ax.set_ylim(len(claims), 0)
    ax.set_xticks(np.arange(len(options)) + 0.5)
    ax.set_xticklabels(
        [o if o == DEFAULT else f"{led} {o}" for led, o in options], rotation=90, fontsize=6
    )
    ax.set_yticks(np.arange(len(claims)) + 0.5)
    ax.set_yticklabels(claims, fontsize=6)
    seeds = int(df["seeds"].iloc[0])
    ax.set_title(
        f"Verdicts under each reading ({seeds} seeds); × = differs from the default, "
        "· = switch reaches no run of the claim",
        fontsize=7,
    )
    shown = ["reproduced", "partly", "not reproduced", "finding: systematic", "not testable"]
    handles = [plt.Rectangle((0, 0), 1, 1, color=_COLOURS[v]) for v in shown]
    ax.legend(
        handles,
        ["reproduced", "partly", "not reproduced", "finding", "not testable"],
        fontsize=6,
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
    )
    fig.tight_layout()
    _save(fig, path)


HEADLINE = {"C2d": "model 2", "C3d": "model 3"}  # GPC(best λ)/NLGPC post-start-up IAE ratio


def plot_spec_curve(df: pd.DataFrame, path: Path) -> None:
    """The headline ratio (C2d, C3d) over every specification, sorted, with q10–q90 bars."""
    d = df[df["claim"].isin(list(HEADLINE))].copy()
    d["median"] = d["median"].astype(float)
    d = d.sort_values("median").reset_index(drop=True)
    fig, ax = plt.subplots(figsize=(7.0, 3.4))
    for claim, marker in zip(HEADLINE, ("o", "s"), strict=True):
        s = d[d["claim"] == claim]
        err = np.vstack(
            [s["median"] - s["q10"].astype(float), s["q90"].astype(float) - s["median"]]
        )
        ax.errorbar(
            s.index,
            s["median"],
            yerr=err,
            fmt=marker,
            ms=3,
            lw=0.7,
            label=f"{HEADLINE[claim]} ({claim})",
        )
        dflt = s[s["default"].astype(bool)]
        ax.plot(dflt.index, dflt["median"], "k*", ms=8)
    ax.axhline(1.25, color="grey", ls="--", lw=0.8)
    ax.axhline(1.0, color="grey", ls=":", lw=0.8)
    ax.set_xlabel("specification (sorted by median); ★ = default reading")
    ax.set_ylabel("IAE_post ratio GPC(best λ) / NLGPC")
    ax.set_title(
        f"Headline comparison over {d['option'].nunique()} specifications "
        f"({int(d['seeds'].iloc[0])} seeds); dashed: claim threshold 1.25",
        fontsize=8,
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, path)


# --- REPORT.md ---------------------------------------------------------------------------------


def multiverse_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """REPORT.md's multiverse section, from ``results_dir/multiverse.csv`` alone."""
    csv = Path(results_dir) / "multiverse.csv"
    if not csv.exists():
        return "## The claims under every reading (multiverse)\n\nNot run (`make multiverse`).\n"
    df = pd.read_csv(csv)
    grid = _relpath(Path(figures_dir) / "multiverse.png", Path(report_dir))
    curve = _relpath(Path(figures_dir) / "multiverse_spec_curve.png", Path(report_dir))
    alt = df[~df["default"].astype(bool)]
    readings = alt[["ledger", "option"]].drop_duplicates()
    analysis = readings[readings["ledger"].astype(str).str.startswith("X")]
    ledger = readings[~readings["ledger"].astype(str).str.startswith("X")]
    seeds_default = int(df.loc[df["default"].astype(bool), "seeds"].iloc[0])
    seeds_alt = sorted({int(s) for s in alt["seeds"]})
    seed_text = (
        f"{seeds_default} noise seeds per stochastic run in every reading, the claims' own"
        if seeds_alt == [seeds_default]
        else f"the default reading is `claims.csv`'s ({seeds_default} seeds), the other "
        f"readings had {', '.join(map(str, seeds_alt))} seeds per stochastic run"
    )
    lines = [
        "## The claims under every reading (multiverse)",
        "",
        f"Every row of the claims table re-evaluated with one reading switched at a time: "
        f"{len(ledger)} readings of {ledger['ledger'].nunique()} ledger items (runs again; "
        f"a run a switch does not reach is the default's) and {len(analysis)} options of "
        f"the analysis's own choices X1–X4 (method §11.1: re-judging the default's runs); "
        f"{seed_text}. The option table with a reason per reading is "
        "`experiments/studies/multiverse.py` and `experiments/claims/analysis.py`; data: "
        "`results/multiverse.csv`. Each row's label in `claims.csv` (`robust`) is this "
        "table's row.",
        "",
        f"![verdicts under each reading]({grid})",
        "",
        f"![specification curve of the headline comparison]({curve})",
        "",
        "| row | default verdict | readings that change it (→ the verdict they give) |",
        "|---|---|---|",
    ]
    base = df[df["default"].astype(bool)].set_index("claim")["verdict"]
    f = flips(df)
    for claim in dict.fromkeys(df["claim"]):
        moved = f[f["claim"] == claim]
        cells = [f"{r.ledger} {r.option} → {r.verdict}" for r in moved.itertuples()]
        lines.append(f"| {claim} | {base[claim]} | {'; '.join(cells) or '—'} |")
    by_choice = []
    for led in sorted(analysis["ledger"].unique()):
        moved = f[f["ledger"] == led]
        by_choice.append(f"{led}: {len(moved)} verdicts move")
    if by_choice:
        lines += [
            "",
            "Verdicts that move with the analysis's choices: " + "; ".join(by_choice) + ".",
        ]
    h = df[df["claim"].isin(list(HEADLINE))]
    if len(h):
        lo, hi = h["median"].astype(float).min(), h["median"].astype(float).max()
        lines += [
            "",
            f"Headline ratio GPC(best λ)/NLGPC of post-start-up IAE (C2d, C3d): median "
            f"between {lo:.3g} and {hi:.3g} over all specifications.",
        ]
    return "\n".join(lines) + "\n"


def _save(fig: plt.Figure, path: Path) -> None:
    """``path``'s stem as PNG and PDF, atomically and without timestamps (deterministic)."""
    from ..paper.figures import save

    save(fig, path.stem, path.parent)


def _relpath(target: Path, start: Path) -> str:
    return os.path.relpath(target.resolve(), start.resolve())


def write(df: pd.DataFrame, results_dir: Path = RESULTS, figures_dir: Path = FIGURES) -> None:
    """Write the CSV and both figures."""
    results_dir.mkdir(parents=True, exist_ok=True)
    figures_dir.mkdir(parents=True, exist_ok=True)
    write_csv(df, results_dir / "multiverse.csv")  # atomic, the fixed float format
    plot_grid(df, figures_dir / "multiverse.png")
    plot_spec_curve(df, figures_dir / "multiverse_spec_curve.png")


def claims_seeds(results_dir: Path = RESULTS) -> range:
    """The seeds of ``results_dir/claims.csv`` (its record), the claims' default without one."""
    from ..claims.evaluate import DEFAULT_SEEDS
    from ..paper.reproduce import read_claims_seeds

    return read_claims_seeds(results_dir) or range(DEFAULT_SEEDS)


def relabel_claims(df: pd.DataFrame, results_dir: Path = RESULTS) -> pd.DataFrame | None:
    """Write ``claims.csv``'s ``robust`` column from the multiverse table ``df``; the
    relabelled table (None without a ``claims.csv``)."""
    from ..claims.robust import apply_labels

    path = Path(results_dir) / "claims.csv"
    if not path.exists():
        return None
    table = apply_labels(pd.read_csv(path), df)
    write_csv(table, path)
    return table


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m experiments.studies.multiverse [--seeds N] [--workers W]``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=None,
                   help="noise seeds per stochastic run (default: the claims')")  # fmt: skip
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)
    own = claims_seeds()
    if a.seeds is not None and a.seeds < 1:
        raise SystemExit(f"--seeds: must be >= 1, got {a.seeds}")
    seeds = own if a.seeds is None else range(own.start, own.start + a.seeds)
    t0 = time.perf_counter()
    default_table = None
    if len(seeds) != len(own) and (RESULTS / "claims.csv").exists():
        default_table = pd.read_csv(RESULTS / "claims.csv")
        default_table.attrs["seeds"] = len(own)
    df = run_multiverse(seeds, a.workers, default_table=default_table)
    write(df)
    relabel_claims(df)
    print(flips(df).to_string(index=False))
    print(f"multiverse: {time.perf_counter() - t0:.0f} s in all")


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
