"""What ``experiments.checks.results`` re-runs: the table of products (:class:`Product`),
each a computation and the committed files it writes, with the columns that name a row of
each, through the same writer as ``make results`` / ``make studies`` / ``make multiverse``.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..app.compose import compose_config
from ..app.csvfile import BadFile, read_csv
from ..app.io import RESULTS, write_csv
from ..claims import evaluate_claims
from ..claims.analysis import ANALYSIS_SWITCHES
from ..claims.assemble import CLAIMS_SEEDS, read_claims_seeds
from ..paper.registry import EXPERIMENTS
from ..paper.reproduce import (
    DEFAULT_SEEDS,
    order_selection_table,
    run_paper,
    write_bands,
    write_runs,
)
from ..studies import causes, disturbances, limit_bounds, tuning_map, yardsticks
from ..studies import multiverse as mv
from ..studies.constraints import constraints_study
from ..studies.ledger_csv import write_ledger
from .consistency import multiverse_problems
from .path import yardsticks_path


@dataclass(frozen=True)
class Context:
    """What a re-run needs to know: the committed results and how to run."""

    results_dir: Path = RESULTS  # the committed results (read only)
    workers: int = 2  # processes of the claims and the tuning map (numbers do not depend on it)
    full: bool = False  # the multiverse: every reading instead of MULTIVERSE_SUBSET
    # a run cache this regression made empty for itself (experiments.checks.regression):
    # a unit of work two products need runs once; None: every product runs its own
    runs: Path | None = None


@dataclass(frozen=True)
class Product:
    """One computation and the committed files it writes.

    Attributes
    ----------
    name
        Short name (``--only``).
    files
        ``(pattern, keys)`` pairs: a glob relative to ``results/`` and the columns
        that name a row of each matching CSV (``None``: a text file compared exactly).
    write
        ``write(out, ctx)`` re-runs the computation and writes its files into ``out``
        with the same relative paths as in ``results/``.
    make
        The make target that regenerates the committed files.
    select
        For a partial re-run: ``select(committed, ctx)`` keeps the rows it re-ran.
    problems
        A whole-file consistency check of the committed CSV (and the committed results
        folder it may be checked against): one line per problem.
    path
        ``path(rel, diff, committed)``: which moved cells of a diff of ``rel`` are a
        local solver's path rather than what it pins down (:func:`rejudge`); ``committed``
        is the committed file keyed as the diff (:func:`~experiments.checks.diff.keyed`;
        :mod:`experiments.checks.path`).
    """

    name: str
    files: tuple[tuple[str, tuple[str, ...] | None], ...]
    write: Callable[[Path, Context], None]
    make: str
    select: Callable[[pd.DataFrame, Context], pd.DataFrame] | None = None
    problems: Callable[[pd.DataFrame, Path], list[str]] | None = None
    path: Callable[[str, pd.DataFrame, pd.DataFrame], np.ndarray] | None = None

    @property
    def patterns(self) -> tuple[str, ...]:
        """The globs of :attr:`files`."""
        return tuple(p for p, _ in self.files)

    def covers(self, rel: str) -> bool:
        """Whether the file ``rel`` (relative to ``results/``) is one of this product's."""
        return any(fnmatch.fnmatchcase(rel, p) for p in self.patterns)

    def keys_of(self, rel: str) -> tuple[str, ...] | None:
        """The key columns of ``rel`` (``None``: compared as text)."""
        for p, keys in self.files:
            if fnmatch.fnmatchcase(rel, p):
                return keys
        raise KeyError(f"{rel}: not a file of {self.name}")


# --- The re-runs -----------------------------------------------------------------------------


def claims_seeds(results_dir: Path) -> range:
    """The seeds of ``results_dir/claims.csv`` (its ``claims_seeds.json``; the claims'
    default without one); :class:`~experiments.app.csvfile.BadFile` if the record is bad."""
    try:
        return read_claims_seeds(results_dir) or range(DEFAULT_SEEDS)
    except (ValueError, KeyError, TypeError) as e:  # JSONDecodeError is a ValueError
        raise BadFile(Path(results_dir) / CLAIMS_SEEDS, f"not a seeds record: {e}") from None


def _write_paper(out: Path, ctx: Context) -> None:
    configs: dict = {}  # type: ignore[type-arg]
    metrics, trajectories = run_paper(configs=configs)
    write_runs(metrics, trajectories, configs, out)


def _write_bands(out: Path, ctx: Context) -> None:
    configs = {name: compose_config([f"experiment={name}"]) for name in EXPERIMENTS}
    write_bands(configs, claims_seeds(ctx.results_dir), out)


def _write_sweeps(out: Path, ctx: Context) -> None:
    # the sweeps hold no disturbance run: leave those out
    res = evaluate_claims(
        seeds=claims_seeds(ctx.results_dir), workers=ctx.workers, disturbances=False
    )
    for stem, sweep in res.sweeps.items():  # as experiments.paper.reproduce writes them
        write_csv(sweep, out / "sweeps" / f"{stem}.csv")
    write_csv(res.by_level, out / "claims_by_level.csv")  # no disturbance row: the same rows


def _read_claims(results_dir: Path) -> pd.DataFrame | None:
    path = Path(results_dir) / "claims.csv"
    return read_csv(path, ("claim", "verdict", "n", "n_pass")) if path.exists() else None


def _write_yardsticks(out: Path, ctx: Context) -> None:
    """The whole study; each limit from the committed best start only, unless ``--full``
    (the best start alone gives the same limit, so yardsticks.csv is re-run whole)."""
    starts = None if ctx.full else yardsticks.best_starts(ctx.results_dir)
    yardsticks.main(results=out, figures=out / "figures", starts=starts)


def _yardsticks_select(df: pd.DataFrame, ctx: Context) -> pd.DataFrame:
    """The committed rows the default re-run repeats: all of yardsticks.csv, and of
    yardsticks_limit.csv the rows of the start that gave each limit (``--full``: all)."""
    if ctx.full or "best" not in df.columns:
        return df
    return df[df["best"].astype(bool)].reset_index(drop=True)


def _write_limit_bounds(out: Path, ctx: Context) -> None:
    """The lower bounds from the committed limits; by default only the quick steps
    (:data:`~experiments.studies.limit_bounds.QUICK`: the LP and its cuts), ``--full``
    every step (the bound tightening and the branch and bound take minutes)."""
    steps = limit_bounds.STEPS if ctx.full else limit_bounds.QUICK
    limit_bounds.main(results=out, steps=steps, source=ctx.results_dir)


def _limit_bounds_select(df: pd.DataFrame, ctx: Context) -> pd.DataFrame:
    """The committed rows the default re-run repeats: the quick steps' (``--full``: all)."""
    if ctx.full:
        return df
    keep = df["method"].isin(limit_bounds.QUICK) | df["model"].isin(limit_bounds.UNCERTIFIED)
    return df[keep].reset_index(drop=True)


def _limit_bounds_problems(df: pd.DataFrame, results_dir: Path) -> list[str]:
    """The limit as a floor (:func:`~experiments.studies.limit_bounds.floor_problems`):
    every committed noise-free controller at or above the limit, every certified lower
    bound at most it."""
    return limit_bounds.floor_problems(read_csv(Path(results_dir) / "yardsticks.csv"), df)


# --- The multiverse --------------------------------------------------------------------------

MULTIVERSE_SUBSET = ("A14 root_rule=nearest", "X1 threshold=closed_loop", "X2 window=20",
                     "X3 cuts=0.8/0.2", "X4 floor=zero")  # fmt: skip
"""The readings that ``make test`` re-runs, with the default reading, on the claims of
:data:`MULTIVERSE_CLAIMS`: A14, the reading the disturbance rows' labels name (it runs
NLGPC again and reuses the default's GPC runs), and one option of each analysis choice
(no runs: they re-judge the default's records)."""
MULTIVERSE_JOINT = ("P1",)
"""The joint primary readings of the subset (by name): P1 runs every primary value that
is not the default's on NLGPC at once (A4, A6, A14; A5 on model 4), the headline's path."""
MULTIVERSE_CLAIMS = ("C1", "C5")
"""The claims of the subset: C1 (the closed-loop threshold's reference loop, both
controllers on model 1) and C5 (the mismatch rows and the disturbance rows of both
controllers, which A14 and X4 move); C2's GPC sweep would double the time for the same
code paths."""


def _switch(label: str):  # type: ignore[no-untyped-def]
    for sw in (*mv.SWITCHES, *ANALYSIS_SWITCHES):
        if sw.label == label:
            return sw
    raise KeyError(f"MULTIVERSE_SUBSET: {label!r} is not a reading of the multiverse")


def _multiverse_seeds(ctx: Context) -> range:
    df = read_csv(
        ctx.results_dir / "multiverse.csv", ("ledger", "seeds"), usecols=["ledger", "seeds"]
    )
    others = df.loc[df["ledger"] != mv.DEFAULT, "seeds"]
    first = claims_seeds(ctx.results_dir).start
    return range(first, first + int((others if len(others) else df["seeds"]).iloc[0]))


def _write_multiverse(out: Path, ctx: Context) -> None:
    seeds, own = _multiverse_seeds(ctx), claims_seeds(ctx.results_dir)
    default_table = None
    if len(seeds) != len(own):  # as multiverse.main: claims.csv's own rows
        default_table = read_csv(ctx.results_dir / "claims.csv", ("claim",))
        default_table.attrs["seeds"] = len(own)
    if ctx.full:
        df = mv.run_multiverse(seeds, ctx.workers, default_table=default_table)
        mv.write(df, out, out / "figures")
        return
    picked = [_switch(s) for s in MULTIVERSE_SUBSET]
    df = mv.run_multiverse(
        seeds,
        ctx.workers,
        switches=[s for s in picked if s in mv.SWITCHES],
        claims=MULTIVERSE_CLAIMS,
        analysis_switches=[s for s in picked if s in ANALYSIS_SWITCHES],
        joints=[j for j in mv.JOINT_READINGS if j.name in MULTIVERSE_JOINT],
        default_table=None
        if default_table is None
        else default_table[default_table["claim"].map(_claim_of).isin(MULTIVERSE_CLAIMS)],
    )
    write_csv(df, out / "multiverse.csv")  # as multiverse.write: the fixed float format


def _claim_of(row_id: object) -> str:
    """``C5-load-model2`` → ``C5``: the claim a claims-table row belongs to."""
    return str(row_id)[:2]


def _multiverse_select(ref: pd.DataFrame, ctx: Context) -> pd.DataFrame:
    """The committed rows that :func:`_write_multiverse` re-runs."""
    if ctx.full:
        return ref
    label = ref["ledger"].astype(str) + " " + ref["option"].astype(str)
    default = (ref["ledger"] == mv.DEFAULT) & (ref["option"] == mv.DEFAULT)
    joint = (ref["ledger"] == mv.JOINT) & ref["option"].astype(str).str.partition("[")[0].isin(
        MULTIVERSE_JOINT
    )
    mine = ref["claim"].map(_claim_of).isin(MULTIVERSE_CLAIMS)
    return ref[(default | joint | label.isin(MULTIVERSE_SUBSET)) & mine]


# --- The table of products -------------------------------------------------------------------

SWEEP_KEYS = ("plant", "case", "controller", "tuning", "Ts_min", "noise_std", "dead_zone")
SWEEP_KEYS += ("lam", "forgetting", "orders", "seed")
"""The columns that name a row of a claims sweep (each sweep has some of them)."""

PRODUCTS: tuple[Product, ...] = (
    Product(
        "paper",
        (("trajectories/*.csv", ("t",)), ("configs/*.yaml", None)),
        _write_paper,
        "make results",
    ),
    Product(
        "order_selection",
        (("gpc_order_selection.csv", ("plant", "nA", "nB")),),
        lambda out, ctx: write_csv(order_selection_table(), out / "gpc_order_selection.csv"),
        "make results",
    ),
    Product(
        "bands",
        (("bands/*.csv", ("t",)), ("run_statuses.csv", ("run", "status"))),
        _write_bands,
        "make results",
    ),
    Product(
        "sweeps",
        (("sweeps/*.csv", SWEEP_KEYS), ("claims_by_level.csv", ("claim", "level"))),
        _write_sweeps,
        "make results",
    ),
    Product(
        "constraints",
        (("constraints.csv", ("study", "case", "overrides")),),
        lambda out, ctx: constraints_study(out, None),
        "make results",
    ),
    Product(
        "tuning_map",
        (
            ("gpc_tuning_map.csv", ("model", "N2", "Nu", "T", "orders", "forgetting", "lam")),
            ("gpc_best_vs_nlgpc.csv", ("model",)),
            ("gpc_tuning_frontier.csv", ("model", "max_unstable_frac")),
        ),
        lambda out, ctx: tuning_map.main(results=out, figures=out / "figures", jobs=ctx.workers),
        "make studies",
    ),
    Product(
        "yardsticks",
        (
            ("yardsticks.csv", ("model", "noise", "controller")),
            ("yardsticks_limit.csv", ("model", "controller", "start", "stage")),
        ),
        _write_yardsticks,
        "make studies",
        select=_yardsticks_select,
        path=yardsticks_path,
    ),
    Product(
        "limit_bounds",
        (("limit_bounds.csv", ("model", "window", "method")),),
        _write_limit_bounds,
        "make studies",
        select=_limit_bounds_select,
        problems=_limit_bounds_problems,
    ),
    Product(
        "disturbances",
        (("disturbances.csv", ("scenario", "model", "controller")),),
        lambda out, ctx: disturbances.main(results=out),
        "make studies",
    ),
    Product(
        "causes",
        (("causes.csv", ("cause",)),),
        lambda out, ctx: causes.main(results=out, seeds=claims_seeds(ctx.results_dir)),
        "make studies",
    ),
    Product(
        "ledger",
        (("ledger.csv", ("id", "value")),),
        lambda out, ctx: write_ledger(out),
        "make report",
    ),
    Product(
        "multiverse",
        (("multiverse.csv", ("ledger", "option", "claim")),),
        _write_multiverse,
        "make multiverse",
        select=_multiverse_select,
        problems=lambda df, rd: multiverse_problems(df, _read_claims(rd)),
    ),
)
