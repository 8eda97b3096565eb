"""Regression of every other committed result: re-run what wrote it, compare with results/.

    python -m experiments.checks.results [--only NAME ...] [--full] [--workers 2]
                                        [--results results] [--list]

:mod:`experiments.checks.compare` checks ``metrics.csv`` and ``claims.csv``; this module
every other file in ``results/`` (:data:`experiments.checks.products.PRODUCTS`). Each
computation is re-run into a temporary directory through the writer of ``make results`` /
``make studies`` / ``make multiverse`` (never into ``results/`` or ``figures/``) and each
file compared with the committed one by :func:`experiments.checks.diff.compare` (numbers to
rtol 1e-6 plus atol 1e-9, labels exactly, a missing or extra row always beyond tolerance),
a CSV's rows keyed by its identifying columns (:func:`~experiments.checks.diff.keyed`), a
YAML file identical. Every committed CSV is validated before anything is re-run
(:func:`validate`): an empty, garbage, truncated or key-less file is one line naming it and
exit status 2. Files are named as ``--results`` gives them.

One line per file, ``N values match`` or the table of the values that moved, and exit
status 1 if a value moved beyond tolerance, a committed file is missing, the re-run writes
a file that is not committed, a re-run fails (one line, the others still run), or a
committed CSV is checked neither here nor by :mod:`experiments.checks.compare`.

The multiverse (``results/multiverse.csv``) is too slow to re-run whole on every
``make test``. By default it gets

1. a check of the whole file
   (:func:`experiments.checks.consistency.multiverse_problems`): every reading of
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
2. a re-run of the fixed subset :data:`~experiments.checks.products.MULTIVERSE_SUBSET`
   of readings on the claims :data:`~experiments.checks.products.MULTIVERSE_CLAIMS` at
   the committed seed count, compared with the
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
import difflib
import io
import os
import resource
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

import pandas as pd

from ..app import cache
from ..app.csvfile import BadFile, read_csv
from ..app.entry import parse_command, worker_pool
from ..app.io import RESULTS
from .diff import KEY, compare_csv, keyed, n_compared, shown, summary
from .path import MACHINE, PATH_ATOL, PATH_RTOL, rejudge
from .products import PRODUCTS, SWEEP_KEYS, Context, Product

COMPARED_ELSEWHERE = ("metrics.csv", "claims.csv", "claims_per_seed.csv")  # checks.compare
MAX_ROWS = 40  # rows of a diff table printed per file (the count says how many moved)


def _print_table(table: pd.DataFrame) -> None:
    shown = table.sort_values("beyond", ascending=False, kind="stable").head(MAX_ROWS)
    with pd.option_context("display.width", 200, "display.max_colwidth", 60):
        print(shown.to_string(index=False))
    if len(table) > MAX_ROWS:
        print(f"… and {len(table) - MAX_ROWS} more")


def check_file(rel: str, committed: Path, new: Path, product: Product, ctx: Context) -> int:
    """Compare one re-run file with the committed one, print one line (or the diff); 0 if ok."""
    keys = product.keys_of(rel)
    where = shown(committed)  # the file as the user named it (--results)
    if keys is None:
        a, b = committed.read_text(encoding="utf-8"), new.read_text(encoding="utf-8")
        if a == b:
            print(f"{where}: identical ({len(a.splitlines())} lines)")
            return 0
        diff = list(difflib.unified_diff(a.splitlines(), b.splitlines(), "committed", "re-run"))
        print("\n".join(diff[:MAX_ROWS]))
        print(f"{where}: differs from the re-run ({product.make} writes it)")
        return 1
    ref, cur = read_csv(committed, rows=False), read_csv(new, rows=False)
    what = ""
    if product.select is not None:
        ref = product.select(ref, ctx)
        what = f" of the {len(ref)} rows re-run"
    table = compare_csv(ref, cur, keys)
    if product.path is not None and not table.empty:
        table = rejudge(table, product.path(rel, table, keyed(ref, keys)))
    line = summary(table, where, n_compared(keyed(ref, keys), keyed(cur, keys), KEY), what)
    if not table.empty:
        _print_table(table)
    if "path" in table and table["path"].any():
        timed = table["path"] & table["metric"].isin(MACHINE)
        n = int((table["path"] & ~timed).sum())
        if n:
            line += (
                f"; {n} of the moved values are the limit solver's path, to rtol {PATH_RTOL:g} "
                f"plus {PATH_ATOL:g} (bit for bit only on one machine: docs/data.md)"
            )
        if timed.any():
            line += f"; {int(timed.sum())} are NMPC's CPU times (not compared)"
    print(line)
    return 1 if table["beyond"].any() else 0


def _label(results_dir: Path, rel: str) -> str:
    """A committed file as the user named it: ``--results`` joined with ``rel``
    (``results/<rel>`` for the default, the checkout's results folder)."""
    return shown(Path(results_dir) / rel)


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
            print(f"{_label(results_dir, rel)}: committed file missing ({product.make} writes it)")
        return 1
    with tempfile.TemporaryDirectory(prefix="nlgpc-check-") as tmp:
        out = Path(tmp)
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # the producers' own tables
                product.write(out, ctx)
        except Exception as e:  # one broken re-run does not hide the other files' checks
            print(
                f"{_label(results_dir, '|'.join(product.patterns))}: the re-run failed: "
                f"{type(e).__name__}: {e}"
            )
            return 1
        generated = _files(out, product)
        for rel in sorted(set(only or ()) | committed | generated):
            if not wanted(rel):
                continue
            where = _label(results_dir, rel)
            if rel not in committed:
                print(f"{where}: committed file missing (the re-run writes it: {product.make})")
                status = 1
            elif rel not in generated:
                print(f"{where}: committed, but the re-run does not write it any more")
                status = 1
            else:
                status |= check_file(rel, results_dir / rel, out / rel, product, ctx)
    return status


def _consistency(product: Product, results_dir: Path, rel: str) -> int:
    """Print the whole-file consistency problems of ``rel`` (or one line: consistent)."""
    assert product.problems is not None
    df, where = read_csv(results_dir / rel), _label(results_dir, rel)
    problems = product.problems(df, results_dir)
    for line in problems[:MAX_ROWS]:
        print(f"{where}: {line}")
    if len(problems) > MAX_ROWS:
        print(f"{where}: … and {len(problems) - MAX_ROWS} more problems")
    if problems:
        print(f"{where}: {len(problems)} problems in the committed file")
        return 1
    if "ledger" not in df.columns:  # not the multiverse: nothing more to say
        print(f"{where}: consistent")
        return 0
    n_read = df[["ledger", "option"]].drop_duplicates().shape[0]
    print(
        f"{where}: consistent ({n_read} readings x "
        f"{df['claim'].nunique()} claims-table rows, {int(df['seeds'].iloc[0])} seeds; every "
        "verdict follows from its n and n_pass)"
    )
    return 0


def validate(
    products: Sequence[Product], results_dir: Path, files: Sequence[str] | None = None
) -> None:
    """Read every committed CSV of ``products`` (only ``files``, if given) before any
    re-run: :class:`~experiments.app.csvfile.BadFile` for the first that is empty,
    garbage, truncated or lacks its key columns (a sweep: all of :data:`SWEEP_KEYS`)."""
    root = Path(results_dir)
    for product in products:
        for rel in sorted(_files(root, product)):
            keys = product.keys_of(rel)
            if keys is None or (files is not None and rel not in files):
                continue
            df = read_csv(root / rel, () if keys == SWEEP_KEYS else keys, rows=False)
            if keys == SWEEP_KEYS and not set(keys) & set(df.columns):
                raise BadFile(root / rel, f"columns missing: none of {', '.join(keys)}")


def check(
    products: Sequence[Product] = PRODUCTS,
    ctx: Context | None = None,
    files: Sequence[str] | None = None,
    coverage: bool = True,
    timings: dict[str, dict[str, float]] | None = None,
) -> int:
    """Check ``products`` (only the ``files`` among them, if given); 0 if everything matches.

    ``files`` are relative to ``results/``. ``coverage``: also fail on a committed CSV
    that no product (and not :mod:`experiments.checks.compare`) checks. ``timings``, if
    given, receives each product's wall and CPU seconds (``{name: {"wall_s", "cpu_s"}}``;
    CPU: the product's process and the pools it ran, :func:`cpu_seconds`).
    """
    ctx = Context() if ctx is None else ctx
    validate(products, ctx.results_dir, files)
    status = 0
    if coverage:
        for rel in uncovered(ctx.results_dir, products):
            print(
                f"{_label(ctx.results_dir, rel)}: committed, but checked by nothing "
                "(add it to experiments/checks/products.py)"
            )
            status = 1
    for rel in files or ():
        if not any(p.covers(rel) for p in products):
            names = ", ".join(p.name for p in products)
            print(f"{_label(ctx.results_dir, rel)}: not a file of {names}")
            status = 1
    jobs = []
    for product in products:
        mine = None if files is None else [f for f in files if product.covers(f)]
        if mine != []:
            jobs.append((product, mine))
    times = []
    timings = {} if timings is None else timings
    # None (the default): the cache off, whatever a caller opened; closing: an interrupt
    # while a product's lines are printed ends the pool before the caller's cleanup
    outcomes = contextlib.closing(_run_all(jobs, ctx))
    with cache.enabled(ctx.runs), outcomes as done:
        for name, (code, text, seconds, cpu) in zip([p.name for p, _ in jobs], done, strict=True):
            sys.stdout.write(text)
            sys.stdout.flush()
            status |= code
            times.append(f"{name} {seconds:.0f} s, CPU {cpu:.0f} s")
            timings[name] = {"wall_s": seconds, "cpu_s": cpu}
    verdict = "every file matches" if status == 0 else "FAILED"
    print(f"checks.results: {verdict} ({', '.join(times) or 'nothing re-run'})")
    return status


FIRST = ("yardsticks", "multiverse", "tuning_map")  # the longest re-runs start first


def _run_one(job: tuple[str, Context, Sequence[str] | None]) -> tuple[int, str, float, float]:
    """Worker: re-run and compare the product named ``job[0]``; :func:`_timed`'s tuple."""
    name, ctx, mine = job
    os.environ["NLGPC_PROGRESS"] = "off"  # side by side, the products' progress would interleave
    product = next(p for p in PRODUCTS if p.name == name)
    with cache.enabled(ctx.runs):
        return _timed(product, ctx, mine)


def cpu_seconds() -> float:
    """CPU seconds (user + system) of this process and of every child it has waited for
    (a pool's workers count once the pool is shut down)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _timed(
    product: Product, ctx: Context, mine: Sequence[str] | None
) -> tuple[int, str, float, float]:
    """Re-run and compare ``product``: (status, its lines, wall seconds, CPU seconds)."""
    out = io.StringIO()
    t0, c0 = time.perf_counter(), cpu_seconds()
    with contextlib.redirect_stdout(out):
        code = check_product(product, ctx, mine)
    return code, out.getvalue(), time.perf_counter() - t0, cpu_seconds() - c0


def _run_all(
    jobs: list[tuple[Product, Sequence[str] | None]], ctx: Context
) -> Iterator[tuple[int, str, float, float]]:
    """Each product's (status, lines, wall and CPU seconds), in the order of ``jobs``.

    With ``ctx.workers`` > 1 the products re-run side by side in that many processes (the
    longest, :data:`FIRST`, started first); each one's lines are printed whole, when it
    and the products before it are done. A product that is not one of :data:`PRODUCTS`
    (a test's own) runs in this process.
    """
    parallel = ctx.workers > 1 and len(jobs) > 1 and all(p in PRODUCTS for p, _ in jobs)
    if not parallel:
        for product, mine in jobs:
            yield _timed(product, ctx, mine)
        return
    print(
        f"checks.results: re-running {len(jobs)} products side by side on {ctx.workers} "
        "processes; each one's lines follow when it and those above it are done",
        flush=True,
    )
    order = sorted(range(len(jobs)), key=lambda i: FIRST.index(jobs[i][0].name)
                   if jobs[i][0].name in FIRST else len(FIRST))  # fmt: skip
    with worker_pool(ctx.workers) as pool:
        futures = {i: pool.submit(_run_one, (jobs[i][0].name, ctx, jobs[i][1])) for i in order}
        for i in range(len(jobs)):
            yield futures[i].result()


def _options(p: argparse.ArgumentParser) -> None:
    names = [p.name for p in PRODUCTS]
    p.add_argument("--only", nargs="+", choices=names, metavar="NAME", help=", ".join(names))
    p.add_argument("--full", action="store_true", help="re-run the whole multiverse (~5 min)")
    p.add_argument("--list", action="store_true", help="list the products and their files")


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry; the exit status of :func:`check`."""
    a = parse_command(__doc__, argv, workers=2, results="the committed results", options=_options)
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
