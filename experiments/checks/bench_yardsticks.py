"""Benchmark of issue 25's goal: the CPU seconds of the regression's yardsticks re-run.

    python -m experiments.checks.bench_yardsticks [--json]

Every configuration of the study, then each limit from its committed best start, in
this process with one BLAS thread (:func:`yardsticks_cpu`), split into the NMPC
configurations, the others and the limits; the goal is all within 30 s.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from typing import Any

from ..app.entry import parse_command
from ..studies import yardsticks as ys
from ..studies.blas import one_blas_thread
from .bench import machine

YARDSTICKS_GOAL_S = 30.0  # issue 25: the yardsticks' part of the regression, CPU seconds


def yardsticks_cpu() -> dict[str, float]:
    """CPU seconds of the regression's yardsticks re-run, in this process (one BLAS thread):
    ``nmpc`` (every NMPC configuration), ``other_runs`` (the other configurations),
    ``limits`` (each limit from the committed best start) and ``total``."""
    out = {"nmpc": 0.0, "other_runs": 0.0, "limits": 0.0}
    starts = ys.best_starts()
    longest = ys.sweep_name(max(ys.HORIZONS))
    with one_blas_thread():
        for model in ys.PRESETS:
            free: dict[str, Any] = {}
            for noise in (False, True) if model in ys.DE_MODELS else (False,):
                seeds = list(range(ys.N_SEEDS)) if noise else [0]
                for name, ov in ys.model_configs(model, noise).items():
                    t0 = time.process_time()
                    run = ys.iae_runs(ov, seeds)
                    out["nmpc" if name.startswith("nmpc") else "other_runs"] += (
                        time.process_time() - t0
                    )
                    if not noise:
                        free[name] = run
            for name, window in ys.LIMITS.items():
                nmpc_u = free[longest].u if longest in free else None
                t0 = time.process_time()
                ys.solve_limit(
                    model, free["nlgpc_adaptive"].u, window, starts.get((model, name)),
                    nmpc_u=nmpc_u, best_u=ys.best_controller_u(free, window),
                )  # fmt: skip
                out["limits"] += time.process_time() - t0
    out["total"] = sum(out.values())
    return out


def print_yardsticks() -> dict[str, Any]:
    """:func:`yardsticks_cpu`, printed with the machine, the load and the goal."""
    load0 = os.getloadavg()[0]
    t = yardsticks_cpu()
    load1 = os.getloadavg()[0]
    print(f"machine: {machine()}; load average (1 min) {load0:.2f} -> {load1:.2f}")
    print(
        f"yardsticks (regression re-run, CPU s, one process): NMPC {t['nmpc']:.1f}, other "
        f"configurations {t['other_runs']:.1f}, limits {t['limits']:.1f}; total "
        f"{t['total']:.1f} s (goal <= {YARDSTICKS_GOAL_S:g} s)"
    )
    return {**t, "load_average_start": load0, "load_average_end": load1, "machine": machine()}


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_command(__doc__, argv, json=True)
    numbers = print_yardsticks()
    if args.json:
        print(json.dumps({"yardsticks": numbers}, sort_keys=True))


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
