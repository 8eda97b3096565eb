"""The whole regression of ``make test``: the metrics and claims, then every other result.

    python -m experiments.checks.regression [--full] [--workers 2]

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
"""

from __future__ import annotations

import argparse
import tempfile
from collections.abc import Sequence
from pathlib import Path

from ..app import cache
from ..app.errors import ConfigError
from ..app.io import RESULTS
from . import compare, results
from .products import PRODUCTS, Context


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 if both checks pass, else the worse of their statuses."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="re-run the whole multiverse")
    ap.add_argument("--workers", type=int, default=2, help="processes (numbers do not depend)")
    a = ap.parse_args(argv)
    if a.workers < 1:
        raise ConfigError(f"--workers: must be >= 1, got {a.workers}")
    with tempfile.TemporaryDirectory(prefix="nlgpc-regression-") as tmp:
        runs = Path(tmp)
        with cache.enabled(runs):
            status = compare.main([])
        ctx = Context(RESULTS, a.workers, a.full, runs=runs)
        status = max(status, results.check(PRODUCTS, ctx))
    return status


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
