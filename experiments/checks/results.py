"""Regression of every other committed result: re-run what wrote it, compare with results/.

    python -m experiments.checks.results [--only NAME ...] [--full] [--workers 2]
                                        [--results results] [--list]

:mod:`experiments.checks.compare` re-runs the paper runs and the claims and compares them
with ``results/metrics.csv`` and ``results/claims.csv``. This module does the same
for every other file in ``results/`` (the table :data:`PRODUCTS`: each entry is one
computation, the files it writes and the columns that name a row of each). Each
computation is re-run into a temporary directory, through the same writer as
``make results`` / ``make studies`` / ``make multiverse`` (never into ``results/`` or
``figures/``), and each file it writes is compared with the committed one by
:func:`experiments.checks.compare.compare`: numbers to rtol 1e-6 plus atol 1e-9, labels
and verdicts exactly, a missing or extra row always beyond tolerance. A CSV's rows
are keyed by its identifying columns (a composite key, ``plant=model2 lam=0.0001 …``,
with ``#k`` added to the k-th repeat of a key); a YAML file must be identical.

One line per file, ``N values match`` or the table of the values that moved, and
exit status 1 if a value moved beyond tolerance, a committed file is missing, the
re-run writes a file that is not committed, a re-run fails (one line, the others
still run), or a committed CSV is checked neither here nor by
:mod:`experiments.checks.compare` (so a new result cannot go unchecked).

The multiverse (``results/multiverse.csv``: every reading of the ledger and of the
analysis's choices, over the claims' seeds) is too slow to re-run whole on every
``make test``. By default it gets

1. a check of the whole file (:func:`multiverse_problems`): every reading of
   :data:`experiments.studies.multiverse.SWITCHES` and of
   :data:`experiments.claims.analysis.ANALYSIS_SWITCHES`, and every ledger item they
   cover, is there, each reading has every row of the claims table exactly once, each
   verdict follows from its ``n`` and ``n_pass`` by the claims' own rule
   (:func:`experiments.claims.verdict.recompute`, with the reading's cut-offs for
   X3), ``kind`` and ``counted`` are the claims table's, ``default`` is true exactly
   on the default reading's rows, a row whose switch reached none of its runs
   (``applied`` false) repeats the default's numbers, one seed count is recorded per
   reading, and the default reading is ``claims.csv`` (verdict, ``n``, ``n_pass``: one
   verdict per row) and ``claims.csv``'s ``robust`` labels are the file's flips;
2. a re-run of the fixed subset :data:`MULTIVERSE_SUBSET` of readings on the claims
   :data:`MULTIVERSE_CLAIMS` at the committed seed count, compared with the
   corresponding rows like any other file.

``--full`` (``make regression FULL=1``) re-runs every reading and compares the
whole file instead of 2.

The yardsticks' limits (``results/yardsticks_limit.csv``, the solver's stages from three
starts per limit) are re-run by default from the start that gave each committed limit
only: the same limit, hence the whole of ``yardsticks.csv``, at a third of the solver
time; ``--full`` re-runs every start.
"""

from __future__ import annotations

import argparse
import contextlib
import fnmatch
import io
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ..app.io import RESULTS, write_csv
from .compare import ATOL, RTOL, compare

COMPARED_ELSEWHERE = ("metrics.csv", "claims.csv")  # experiments.checks.compare checks these
KEY = "row"  # the composite key column added to both sides before compare()
MAX_ROWS = 40  # rows of a diff table printed per file (the count says how many moved)


@dataclass(frozen=True)
class Context:
    """What a re-run needs to know: the committed results and how to run."""

    results_dir: Path = RESULTS  # the committed results (read only)
    workers: int = 2  # processes of the claims and the tuning map (numbers do not depend on it)
    full: bool = False  # the multiverse: every reading instead of MULTIVERSE_SUBSET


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
    """

    name: str
    files: tuple[tuple[str, tuple[str, ...] | None], ...]
    write: Callable[[Path, Context], None]
    make: str
    select: Callable[[pd.DataFrame, Context], pd.DataFrame] | None = None
    problems: Callable[[pd.DataFrame, Path], list[str]] | None = None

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


def _claims_seeds(ctx: Context) -> range:
    from ..paper.reproduce import DEFAULT_SEEDS, read_claims_seeds

    return read_claims_seeds(ctx.results_dir) or range(DEFAULT_SEEDS)


def _paper_configs() -> dict:  # type: ignore[type-arg]
    from ..app.compose import compose_config
    from ..paper.registry import EXPERIMENTS

    return {name: compose_config([f"experiment={name}"]) for name in EXPERIMENTS}


def _write_paper(out: Path, ctx: Context) -> None:
    from ..paper.reproduce import run_paper, write_runs

    configs: dict = {}  # type: ignore[type-arg]
    metrics, trajectories = run_paper(configs=configs)
    write_runs(metrics, trajectories, configs, out)


def _write_order_selection(out: Path, ctx: Context) -> None:
    from ..app.io import write_csv
    from ..paper.reproduce import order_selection_table

    write_csv(order_selection_table(), out / "gpc_order_selection.csv")


def _write_bands(out: Path, ctx: Context) -> None:
    from ..paper.reproduce import write_bands

    write_bands(_paper_configs(), _claims_seeds(ctx), out)


def _write_sweeps(out: Path, ctx: Context) -> None:
    from ..app.io import write_csv
    from ..claims import evaluate_claims

    # the sweeps hold no disturbance run: leave those out
    res = evaluate_claims(seeds=_claims_seeds(ctx), workers=ctx.workers, disturbances=False)
    for stem, sweep in res.sweeps.items():  # as experiments.paper.reproduce writes them
        write_csv(sweep, out / "sweeps" / f"{stem}.csv")


def _read_claims(results_dir: Path) -> pd.DataFrame | None:
    path = Path(results_dir) / "claims.csv"
    return pd.read_csv(path) if path.exists() else None


def _write_causes(out: Path, ctx: Context) -> None:
    from ..studies import causes

    causes.main(results=out, seeds=_claims_seeds(ctx))


def _write_constraints(out: Path, ctx: Context) -> None:
    from ..studies.constraints import constraints_study

    constraints_study(out, None)


def _write_tuning_map(out: Path, ctx: Context) -> None:
    from ..studies import tuning_map

    tuning_map.main(results=out, figures=out / "figures", jobs=ctx.workers)


def _write_yardsticks(out: Path, ctx: Context) -> None:
    """The whole study; each limit from the committed best start only, unless ``--full``
    (the best start alone gives the same limit, so yardsticks.csv is re-run whole)."""
    from ..studies import yardsticks

    starts = None if ctx.full else yardsticks.best_starts(ctx.results_dir)
    yardsticks.main(results=out, figures=out / "figures", starts=starts)


def _yardsticks_select(df: pd.DataFrame, ctx: Context) -> pd.DataFrame:
    """The committed rows the default re-run repeats: all of yardsticks.csv, and of
    yardsticks_limit.csv the rows of the start that gave each limit (``--full``: all)."""
    if ctx.full or "best" not in df.columns:
        return df
    return df[df["best"].astype(bool)].reset_index(drop=True)


def _write_disturbances(out: Path, ctx: Context) -> None:
    from ..studies import disturbances

    disturbances.main(results=out)


# --- The multiverse --------------------------------------------------------------------------

MULTIVERSE_SUBSET = (
    "A14 root_rule=nearest",
    "X1 threshold=closed_loop",
    "X2 window=20",
    "X3 cuts=0.8/0.2",
    "X4 floor=zero",
)
"""The readings that ``make test`` re-runs, with the default reading, on the claims of
:data:`MULTIVERSE_CLAIMS`: A14, the reading the disturbance rows' labels name (it runs
NLGPC again and reuses the default's GPC runs), and one option of each analysis choice
(no runs: they re-judge the default's records)."""
MULTIVERSE_CLAIMS = ("C1", "C5")
"""The claims of the subset: C1 (the closed-loop threshold's reference loop, both
controllers on model 1) and C5 (the mismatch rows and the disturbance rows of both
controllers, which A14 and X4 move); C2's GPC sweep would double the time for the same
code paths."""

MULTIVERSE_COLUMNS = ("ledger", "option", "claim", "kind", "counted", "verdict", "n", "n_pass")
MULTIVERSE_COLUMNS += ("median", "q10", "q90", "default", "applied", "seeds")
_SAME_AS_DEFAULT = ("verdict", "n", "n_pass", "median", "q10", "q90")


def _switch(label: str):  # type: ignore[no-untyped-def]
    from ..claims.analysis import ANALYSIS_SWITCHES
    from ..studies.multiverse import SWITCHES

    for sw in (*SWITCHES, *ANALYSIS_SWITCHES):
        if sw.label == label:
            return sw
    raise KeyError(f"MULTIVERSE_SUBSET: {label!r} is not a reading of the multiverse")


def _multiverse_seeds(ctx: Context) -> range:
    from ..studies.multiverse import DEFAULT

    df = pd.read_csv(ctx.results_dir / "multiverse.csv", usecols=["ledger", "seeds"])
    others = df.loc[df["ledger"] != DEFAULT, "seeds"]
    first = _claims_seeds(ctx).start
    return range(first, first + int((others if len(others) else df["seeds"]).iloc[0]))


def _write_multiverse(out: Path, ctx: Context) -> None:
    from ..claims.analysis import ANALYSIS_SWITCHES
    from ..studies import multiverse as mv

    seeds = _multiverse_seeds(ctx)
    default_table = None
    if len(seeds) != len(_claims_seeds(ctx)):  # as multiverse.main: claims.csv's own rows
        default_table = pd.read_csv(ctx.results_dir / "claims.csv")
        default_table.attrs["seeds"] = len(_claims_seeds(ctx))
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
    from ..studies.multiverse import DEFAULT

    label = ref["ledger"].astype(str) + " " + ref["option"].astype(str)
    default = (ref["ledger"] == DEFAULT) & (ref["option"] == DEFAULT)
    mine = ref["claim"].map(_claim_of).isin(MULTIVERSE_CLAIMS)
    return ref[(default | label.isin(MULTIVERSE_SUBSET)) & mine]


def multiverse_problems(df: pd.DataFrame, claims: pd.DataFrame | None = None) -> list[str]:
    """Whatever is inconsistent in a multiverse table (empty: consistent); see the module doc.

    ``claims``: the committed ``claims.csv``, whose verdicts and labels the file must give.
    """
    from ..claims.analysis import ANALYSIS_IDS, ANALYSIS_SWITCHES
    from ..claims.table import CLAIM_IDS, ROW_IDS, row
    from ..claims.verdict import DEFAULT_CUTS, SIGN_TEST, SUMMARY, recompute
    from ..paper.ledger import LEDGER
    from ..studies.multiverse import DEFAULT, SWITCHES

    missing = [c for c in MULTIVERSE_COLUMNS if c not in df.columns]
    if missing:
        return [f"columns missing: {', '.join(missing)}"]
    out: list[str] = []
    for (led, opt), g in df.groupby(["ledger", "option"], sort=False):
        seeds = g["seeds"].unique()
        if len(seeds) != 1 or not float(seeds[0]).is_integer() or int(seeds[0]) < 1:
            out.append(f"{led} {opt}: one positive seed count expected, got {sorted(seeds)[:5]}")
    others = df.loc[df["ledger"] != DEFAULT, "seeds"].unique()
    if len(others) > 1:
        out.append(f"seeds: the readings other than the default differ: {sorted(others)}")
    cuts = {(s.ledger, s.option): s.analysis.cuts for s in ANALYSIS_SWITCHES}
    expected = [(DEFAULT, DEFAULT)] + [(s.ledger, s.option) for s in SWITCHES]
    expected += [(s.ledger, s.option) for s in ANALYSIS_SWITCHES]
    present = set(zip(df["ledger"], df["option"], strict=True))
    out += [f"reading {a} {b}: missing" for a, b in expected if (a, b) not in present]
    out += [
        f"reading {a} {b}: not a reading of experiments.studies.multiverse.SWITCHES"
        for a, b in sorted(present - set(expected))
    ]
    switched = {s.ledger for s in SWITCHES} | {s.ledger for s in ANALYSIS_SWITCHES}
    ids = {a.id for a in LEDGER} | set(ANALYSIS_IDS)
    out += [f"ledger {a.id}: no reading of it" for a in LEDGER if a.id in switched - set(df.ledger)]
    out += [
        f"ledger {x}: switched but not in experiments.paper.ledger" for x in sorted(switched - ids)
    ]
    is_default = (df["ledger"] == DEFAULT) & (df["option"] == DEFAULT)
    for r in df[df["default"].astype(bool) != is_default].itertuples():
        out.append(
            f"{r.ledger} {r.option} {r.claim}: default = {r.default}, should be {not r.default}"
        )
    for r in df[is_default & df["applied"].astype(bool)].itertuples():
        out.append(f"{r.ledger} {r.option} {r.claim}: applied = True on the default reading")
    table_ids = list(CLAIM_IDS) + list(ROW_IDS)
    spec = {c: (SUMMARY, "summary", False) for c in CLAIM_IDS}
    spec.update({r: (row(r).rule, row(r).kind, row(r).counted) for r in ROW_IDS})
    base = df[is_default].drop_duplicates("claim").set_index("claim")
    for (led, opt), g in df.groupby(["ledger", "option"], sort=False):
        where = f"{led} {opt}"
        count = Counter(g["claim"])
        gone = [c for c in table_ids if count[c] == 0]
        if gone:
            out.append(f"{where}: claims-table rows missing: {', '.join(gone)}")
        out += [f"{where} {c}: {k} rows, one expected" for c, k in count.items() if k > 1]
        out += [f"{where} {c}: not a row of the claims table" for c in count if c not in spec]
        g = g[g["claim"].isin(list(spec))]
        for r in g.itertuples():
            _, kind, counted = spec[r.claim]
            if r.kind != kind or bool(r.counted) != counted:
                out.append(
                    f"{where} {r.claim}: kind, counted = {r.kind}, {r.counted}; the claims "
                    f"table has {kind}, {counted}"
                )
        c = cuts.get((led, opt), DEFAULT_CUTS)
        records = [
            {
                "claim": r.claim,
                "rule": spec[r.claim][0],
                "n": r.n,
                "n_pass": r.n_pass,
                "threshold_value": c.sign_p if spec[r.claim][0] == SIGN_TEST else float("nan"),
                "counted": spec[r.claim][2],
                "verdict": r.verdict,
            }
            for r in g.itertuples()
        ]
        try:
            verdicts = recompute(records, c)
        except ValueError as e:
            out.append(f"{where}: {e}")
            continue
        for rec, v in zip(records, verdicts, strict=True):
            if rec["verdict"] != v:
                out.append(
                    f"{where} {rec['claim']}: verdict {rec['verdict']!r}, but n = {rec['n']}, "
                    f"n_pass = {rec['n_pass']} give {v!r} ({rec['rule']})"
                )
        for r in g[~g["applied"].astype(bool) & ~g["default"].astype(bool)].itertuples():
            if r.claim not in base.index:
                continue
            moved = [c for c in _SAME_AS_DEFAULT if not _equal(getattr(r, c), base.at[r.claim, c])]
            if moved:
                out.append(
                    f"{where} {r.claim}: not applied, yet {', '.join(moved)} differ from the "
                    "default reading's"
                )
    if claims is not None:
        out += _claims_agree(df[is_default], claims)
        if "robust" in claims.columns:
            out += robust_problems(df, claims)
    return out


def _claims_agree(default: pd.DataFrame, claims: pd.DataFrame) -> list[str]:
    """The multiverse's default reading against ``claims.csv``: the same verdict, ``n`` and
    ``n_pass`` per row."""
    out = []
    c = claims.set_index("claim")
    for r in default.itertuples():
        if r.claim not in c.index:
            out.append(f"default {r.claim}: not a row of claims.csv")
            continue
        want = c.loc[r.claim]
        for col in ("verdict", "n", "n_pass"):
            if str(want[col]) != str(getattr(r, col)):
                out.append(
                    f"default {r.claim}: {col} {getattr(r, col)!r}, claims.csv has "
                    f"{want[col]!r} (run make multiverse)"
                )
    return out


def robust_problems(mv: pd.DataFrame, claims: pd.DataFrame) -> list[str]:
    """``claims.csv``'s ``robust`` labels against the ones the multiverse table gives."""
    from ..claims.robust import apply_labels

    want = apply_labels(claims, mv).set_index("claim")["robust"]
    got = claims.set_index("claim")["robust"].fillna("")
    return [
        f"claims.csv {c}: robust = {got[c]!r}, the multiverse gives {want[c]!r}"
        for c in got.index
        if got[c] != want[c]
    ]


def _equal(a: object, b: object) -> bool:
    return bool(a == b) or (pd.isna(a) and pd.isna(b))  # type: ignore[arg-type]


# --- The table of products -------------------------------------------------------------------

SWEEP_KEYS = (
    "plant",
    "case",
    "controller",
    "tuning",
    "Ts_min",
    "noise_std",
    "dead_zone",
    "lam",
    "forgetting",
    "orders",
    "seed",
)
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
        _write_order_selection,
        "make results",
    ),
    Product(
        "bands",
        (("bands/*.csv", ("t",)), ("run_statuses.csv", ("run", "status"))),
        _write_bands,
        "make results",
    ),
    Product("sweeps", (("sweeps/*.csv", SWEEP_KEYS),), _write_sweeps, "make results"),
    Product(
        "constraints",
        (("constraints.csv", ("study", "case", "overrides")),),
        _write_constraints,
        "make results",
    ),
    Product(
        "tuning_map",
        (
            ("gpc_tuning_map.csv", ("model", "N2", "Nu", "T", "orders", "forgetting", "lam")),
            ("gpc_best_vs_nlgpc.csv", ("model",)),
            ("gpc_tuning_frontier.csv", ("model", "max_unstable_frac")),
        ),
        _write_tuning_map,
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
    ),
    Product(
        "disturbances",
        (("disturbances.csv", ("scenario", "model", "controller")),),
        _write_disturbances,
        "make studies",
    ),
    Product(
        "causes",
        (("causes.csv", ("cause",)),),
        _write_causes,
        "make studies",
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


# --- Comparing -------------------------------------------------------------------------------


def keyed(df: pd.DataFrame, keys: Sequence[str]) -> pd.DataFrame:
    """``df`` with a column :data:`KEY` naming each row by its ``keys`` columns.

    Only the key columns ``df`` has are used (none: the row number); the k-th repeat
    of a key gets `` #k`` so that every row has its own name.
    """
    cols = [c for c in keys if c in df.columns]
    if KEY in df.columns:
        raise ValueError(f"{KEY}: a column of the file; cannot key by it")
    if df.empty:
        return df.assign(**{KEY: pd.Series(dtype=object)})
    if cols:
        base = (
            df[cols]
            .astype(str)
            .apply(lambda r: " ".join(f"{c}={v}" for c, v in zip(cols, r, strict=True)), axis=1)
        )
    else:
        base = pd.Series([f"#{i}" for i in range(len(df))], index=df.index, dtype=object)
    k = base.groupby(base).cumcount()
    return df.assign(**{KEY: base.where(k == 0, base + " #" + k.astype(str))})


def compare_csv(ref: pd.DataFrame, new: pd.DataFrame, keys: Sequence[str]) -> pd.DataFrame:
    """:func:`experiments.checks.compare.compare` of two versions of a CSV, keyed by ``keys``."""
    return compare(keyed(ref, keys), keyed(new, keys), key=KEY)


def _print_table(table: pd.DataFrame) -> None:
    shown = table.sort_values("beyond", ascending=False, kind="stable").head(MAX_ROWS)
    with pd.option_context("display.width", 200, "display.max_colwidth", 60):
        print(shown.to_string(index=False))
    if len(table) > MAX_ROWS:
        print(f"… and {len(table) - MAX_ROWS} more")


def check_file(rel: str, committed: Path, new: Path, product: Product, ctx: Context) -> int:
    """Compare one re-run file with the committed one, print one line (or the diff); 0 if ok."""
    keys = product.keys_of(rel)
    where = f"results/{rel}"
    if keys is None:
        a, b = committed.read_text(encoding="utf-8"), new.read_text(encoding="utf-8")
        if a == b:
            print(f"{where}: identical ({len(a.splitlines())} lines)")
            return 0
        import difflib

        diff = list(difflib.unified_diff(a.splitlines(), b.splitlines(), "committed", "re-run"))
        print("\n".join(diff[:MAX_ROWS]))
        print(f"{where}: differs from the re-run ({product.make} writes it)")
        return 1
    ref, cur = pd.read_csv(committed), pd.read_csv(new)
    what = ""
    if product.select is not None:
        ref = product.select(ref, ctx)
        what = f" of the {len(ref)} rows re-run"
    table = compare_csv(ref, cur, keys)
    n_values = ref.shape[0] * ref.shape[1]
    if table.empty:
        print(f"{where}: {n_values} values{what} match (rtol {RTOL:g}, atol {ATOL:g})")
        return 0
    _print_table(table)
    bad = int(table["beyond"].sum())
    print(
        f"{where}: {len(table)} of {n_values} values{what} moved, {bad} beyond tolerance "
        f"(rtol {RTOL:g}, atol {ATOL:g})"
    )
    return 1 if bad else 0


def _files(root: Path, product: Product) -> set[str]:
    return {
        p.relative_to(root).as_posix()
        for p in root.rglob("*")
        if p.is_file() and product.covers(p.relative_to(root).as_posix())
    }


def uncovered(results_dir: Path = RESULTS, products: Sequence[Product] = PRODUCTS) -> list[str]:
    """The committed CSVs that neither a product nor :mod:`experiments.checks.compare` checks."""
    out = []
    for p in sorted(Path(results_dir).rglob("*.csv")):
        rel = p.relative_to(results_dir).as_posix()
        if rel not in COMPARED_ELSEWHERE and not any(pr.covers(rel) for pr in products):
            out.append(rel)
    return out


def check_product(product: Product, ctx: Context, only: Sequence[str] | None = None) -> int:
    """Re-run ``product`` into a temporary directory and compare its files; 0 if all match.

    ``only``: the files (relative to ``results/``) to check; the product's others are skipped.
    """
    results_dir = Path(ctx.results_dir)
    committed = _files(results_dir, product)
    wanted = (lambda rel: True) if only is None else (lambda rel: rel in only)
    status = 0
    if product.problems is not None:
        for rel in sorted(filter(wanted, committed)):
            status |= _consistency(product, results_dir, rel)
    if not any(map(wanted, committed)):  # nothing to compare with: do not re-run
        for rel in only or product.patterns:
            print(f"results/{rel}: committed file missing ({product.make} writes it)")
        return 1
    with tempfile.TemporaryDirectory(prefix="nlgpc-check-") as tmp:
        out = Path(tmp)
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # the producers' own tables
                product.write(out, ctx)
        except Exception as e:  # one broken re-run does not hide the other files' checks
            print(
                f"results/{'|'.join(product.patterns)}: the re-run failed: {type(e).__name__}: {e}"
            )
            return 1
        generated = _files(out, product)
        for rel in sorted(set(only or ()) | committed | generated):
            if not wanted(rel):
                continue
            if rel not in committed:
                print(
                    f"results/{rel}: committed file missing (the re-run writes it: {product.make})"
                )
                status = 1
            elif rel not in generated:
                print(f"results/{rel}: committed, but the re-run does not write it any more")
                status = 1
            else:
                status |= check_file(rel, results_dir / rel, out / rel, product, ctx)
    return status


def _consistency(product: Product, results_dir: Path, rel: str) -> int:
    """Print the whole-file consistency problems of ``rel`` (or one line: consistent)."""
    assert product.problems is not None
    df = pd.read_csv(results_dir / rel)
    problems = product.problems(df, results_dir)
    for line in problems[:MAX_ROWS]:
        print(f"results/{rel}: {line}")
    if len(problems) > MAX_ROWS:
        print(f"results/{rel}: … and {len(problems) - MAX_ROWS} more problems")
    if problems:
        print(f"results/{rel}: {len(problems)} problems in the committed file")
        return 1
    n_read = df[["ledger", "option"]].drop_duplicates().shape[0]
    print(
        f"results/{rel}: consistent ({n_read} readings x {df['claim'].nunique()} claims-table "
        f"rows, {int(df['seeds'].iloc[0])} seeds; every verdict follows from its n and n_pass)"
    )
    return 0


def check(
    products: Sequence[Product] = PRODUCTS,
    ctx: Context | None = None,
    files: Sequence[str] | None = None,
    coverage: bool = True,
) -> int:
    """Check ``products`` (only the ``files`` among them, if given); 0 if everything matches.

    ``files`` are relative to ``results/``. ``coverage``: also fail on a committed CSV
    that no product (and not :mod:`experiments.checks.compare`) checks.
    """
    ctx = Context() if ctx is None else ctx
    status = 0
    if coverage:
        for rel in uncovered(ctx.results_dir, products):
            print(f"results/{rel}: committed, but checked by nothing (add it to check_results)")
            status = 1
    for rel in files or ():
        if not any(p.covers(rel) for p in products):
            print(f"results/{rel}: not a file of {', '.join(p.name for p in products)}")
            status = 1
    times = []
    for product in products:
        mine = None if files is None else [f for f in files if product.covers(f)]
        if mine == []:
            continue
        t0 = time.perf_counter()
        status |= check_product(product, ctx, mine)
        times.append(f"{product.name} {time.perf_counter() - t0:.0f} s")
    verdict = "every file matches" if status == 0 else "FAILED"
    print(f"check_results: {verdict} ({', '.join(times) or 'nothing re-run'})")
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry; the exit status of :func:`check`."""
    names = [p.name for p in PRODUCTS]
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", choices=names, metavar="NAME", help=", ".join(names))
    ap.add_argument("--full", action="store_true", help="re-run the whole multiverse (~5 min)")
    ap.add_argument("--workers", type=int, default=2, help="processes (numbers do not depend)")
    ap.add_argument("--results", type=Path, default=RESULTS, help="the committed results")
    ap.add_argument("--list", action="store_true", help="list the products and their files")
    a = ap.parse_args(argv)
    if a.workers < 1:
        ap.error(f"--workers: must be >= 1, got {a.workers}")
    if not a.results.is_dir():
        print(f"--results: {a.results} is not a directory", file=sys.stderr)
        return 1
    products = tuple(p for p in PRODUCTS if a.only is None or p.name in a.only)
    if a.list:
        for p in products:
            for pattern, keys in p.files:
                print(f"{p.name:16} {pattern:28} {'text' if keys is None else ' '.join(keys)}")
        return 0
    return check(products, Context(a.results, a.workers, a.full), coverage=a.only is None)


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
