"""Benchmark: median time per closed-loop sample, and the wall time of all the paper runs.

    python -m experiments.bench [--repeat 7]

Per-sample time covers plant, estimator and controller together (one full run
divided by the samples it ran). Speed goals are checked here, never by a timed
assertion in a test.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Sequence

from experiments.build import build
from experiments.compose import compose_config
from experiments.paper import EXPERIMENTS
from experiments.reproduce import run_paper

CASES = {
    "NLGPC, model 2 (fig3)": ["experiment=fig3"],
    "NLGPC, bilinear model 4 (fig7)": ["experiment=fig7"],
    "NLGPC, CSTR with RK4 (fig8)": ["experiment=fig8"],
    "GPC, model 1 (fig2)": ["experiment=fig2"],
    "GPC, model 2, lam=1 (stable)": ["experiment=fig4", "controller.lam=1"],
}


def per_sample(overrides: list[str], repeat: int) -> tuple[float, int]:
    """Median seconds per sample over ``repeat`` full runs, and the samples per run."""
    cfg = compose_config(overrides)
    times, n = [], 0
    for _ in range(repeat):
        exp = build(cfg)
        t0 = time.perf_counter()
        res = exp.run()
        times.append(time.perf_counter() - t0)
        n = res.y.size
    return statistics.median(times) / max(n, 1), n


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    print(f"{'case':34s} {'us/sample':>10s} {'samples':>8s}")
    for label, ov in CASES.items():
        t, n = per_sample(ov, args.repeat)
        print(f"{label:34s} {t * 1e6:10.1f} {n:8d}")
    walls = []
    for _ in range(max(1, args.repeat // 2)):
        t0 = time.perf_counter()
        run_paper()
        walls.append(time.perf_counter() - t0)
    print(
        f"{len(EXPERIMENTS)} paper runs (compose + build + run): "
        f"median {statistics.median(walls):.3f} s"
    )


if __name__ == "__main__":
    main()
