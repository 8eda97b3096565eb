"""The whole regression of ``make test``: the metrics and claims, then every other result.

    python -m experiments.checks.regression [--full] [--workers 2] [--times times.json]

Runs :mod:`experiments.checks.compare` (``results/metrics.csv``, ``results/claims.csv``)
and then :mod:`experiments.checks.results` (every other committed file), both to the
end, and exits with the worse of their statuses (1: a value moved or a file is
missing; 2: a committed file is unreadable, from the first check that read it).

Several checks need the same unit of work: the claims' tasks are re-run by the claims
comparison, again by the sweeps product (the same tasks, their sweeps) and again by
the multiverse subset (its default reading); the paper runs by the metrics comparison
and the paper product. Here each such unit runs once: both checks share a run cache
(:mod:`experiments.app.cache`) in a temporary directory that this command creates
empty and removes at the end, so every number compared was computed by this code
during this command, never read from an earlier run (the ``.cache/runs`` of
``make figures`` is not opened). The two commands alone, as before, share nothing.

The last line gives the wall and CPU seconds of the whole and of its two parts (CPU:
this process and every pool it ran); ``--times`` writes them, with each product's, as
JSON (``make bench WITH_TEST=1`` reads it).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from ..app import cache
from ..app.entry import parse_command
from ..app.io import RESULTS, write_text
from . import compare, results
from .products import PRODUCTS, Context


def _options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--full", action="store_true", help="re-run the whole multiverse")
    p.add_argument("--times", type=Path, help="write each part's wall and CPU seconds there (JSON)")


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 if both checks pass, else the worse of their statuses."""
    a = parse_command(__doc__, argv, workers=2, options=_options)
    t0, c0 = time.perf_counter(), results.cpu_seconds()
    with tempfile.TemporaryDirectory(prefix="nlgpc-regression-") as tmp:
        runs = Path(tmp)
        with cache.enabled(runs):
            status = compare.main([])
        t1, c1 = time.perf_counter(), results.cpu_seconds()
        ctx = Context(RESULTS, a.workers, a.full, runs=runs)
        products: dict[str, dict[str, float]] = {}
        status = max(status, results.check(PRODUCTS, ctx, timings=products))
    t2, c2 = time.perf_counter(), results.cpu_seconds()
    times = {
        "start_up": {"cpu_s": c0},  # the interpreter and the imports, before main
        "compare": {"wall_s": t1 - t0, "cpu_s": c1 - c0},
        "results": {"wall_s": t2 - t1, "cpu_s": c2 - c1},
        "products": products,
    }
    print(
        f"checks.regression: {t2 - t0:.0f} s, CPU {c2 - c0:.0f} s (metrics and claims "
        f"{c1 - c0:.0f} s, the other results {c2 - c1:.0f} s)"
    )
    if a.times is not None:
        write_text(json.dumps(times, indent=1, sort_keys=True) + "\n", a.times)
    return status


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
