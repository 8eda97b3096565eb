"""Benchmark: single runs per sample, the batched engine per run-sample, Monte Carlo wall time.

    python -m experiments.checks.bench [--repeat 5] [--batch-size 1000] [--seeds 1000] [--json]
    python -m experiments.checks.bench --qp [--repeat 5]    # only the constrained (QP) paths
    python -m experiments.checks.bench --commands [--with-test]  # users' commands; make test's CPU
    python -m experiments.checks.bench_yardsticks  # the yardsticks' re-run, CPU seconds


Per-sample time covers plant, estimator and controller together (a whole run divided
by the samples it ran; for a batch, by the samples all its members ran); it is the
process's CPU time, so that other load on the machine inflates it less (the load
average is printed). The Monte Carlo line is wall time: every paper experiment over
``--seeds`` seeds, one batch per experiment, spread over the machine's cores. With
``--json`` the last line is one JSON object with every number. Speed goals are
checked here, never by a timed assertion in a test: the line ``goals`` gives issue
17's two (a single run of any paper experiment within 0.25 s, fig3 at S = 1000
within 1.5 µs per run-sample) beside the machine and the load. Issue 25's goal, the
yardsticks' re-run within 30 s of CPU, is :mod:`experiments.checks.bench_yardsticks`.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from nlgpc.controllers import gpc, nlgpc

from ..app.batch import run_experiment_batch
from ..app.build import build
from ..app.compose import compose_config
from ..app.entry import parse_command, worker_pool
from ..app.io import PACKAGE
from ..paper.registry import EXPERIMENTS

GROWTH_CASE = "fig3"  # NLGPC on model 2: the growth lines vary S, samples and N2 on it
S_GRID = (1, 10, 100, 1000, 3000)
SAMPLES_GRID = (100, 200, 400, 800)
N2_GRID = (3, 5, 10, 20)


SINGLE_RUN_GOAL_S = 0.25  # issue 17: a single run of any paper experiment
BATCH_GOAL_US = 1.5  # issue 17: fig3 at S = 1000, µs per run-sample


def single_times(name: str, repeat: int, overrides: Sequence[str] = ()) -> tuple[float, float]:
    """Median µs per sample and median seconds of one single run of ``name``."""
    cfg = compose_config([f"experiment={name}", *overrides])
    per_sample, whole = [], []
    for _ in range(repeat):
        exp = build(cfg)
        t0 = time.process_time()
        res = exp.run()
        dt = time.process_time() - t0
        per_sample.append(dt / max(res.y.size, 1))
        whole.append(dt)
    return statistics.median(per_sample) * 1e6, statistics.median(whole)


def machine() -> str:
    """The CPU model and the number of cores, for the line beside the numbers."""
    model = platform.processor() or platform.machine()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}"


def speed_reference(repeat: int = 3) -> float:
    """CPU seconds of a fixed pure-Python loop (best of ``repeat``): how fast this machine
    is now, beside the numbers. On a shared virtual machine the CPU seconds of the same
    work move by half or more with the other guests' load, which the load average does
    not see; two benchmarks compare only at similar references."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        sum(i * i for i in range(5_000_000))
        best = min(best, time.process_time() - t0)
    return best


def batch_us(name: str, S: int, repeat: int, overrides: Sequence[str] = ()) -> float:
    """Median µs per run-sample of a batch of S seeds of ``name``."""
    cfg = compose_config([f"experiment={name}", *overrides])
    times = []
    for _ in range(repeat):
        exp = build(cfg)
        t0 = time.process_time()
        res = run_experiment_batch(exp, range(S))
        times.append((time.process_time() - t0) / max(int(res.stop.sum()), 1))
    return statistics.median(times) * 1e6


def peak_mb(name: str, S: int) -> float:
    """Peak memory (MB, tracemalloc) of one batch of S seeds of ``name``, build excluded."""
    exp = build(compose_config([f"experiment={name}"]))
    tracemalloc.start()
    run_experiment_batch(exp, range(S))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 1e6


def _mc_job(job: tuple[str, int]) -> tuple[str, float, int]:
    name, seeds = job
    t0 = time.perf_counter()
    res = run_experiment_batch(build(compose_config([f"experiment={name}"])), range(seeds))
    return name, time.perf_counter() - t0, int(res.unstable.sum())


def montecarlo(seeds: int, workers: int) -> tuple[float, dict[str, int]]:
    """Wall time of every paper experiment over ``seeds`` seeds, and the unstable counts."""
    jobs = [(name, seeds) for name in EXPERIMENTS]
    t0 = time.perf_counter()
    if workers > 1:
        with worker_pool(workers) as pool:
            out = list(pool.map(_mc_job, jobs))
    else:
        out = [_mc_job(j) for j in jobs]
    return time.perf_counter() - t0, {name: n for name, _, n in out}


QP_CASES = {  # label → (preset, overrides): the constrained paths of method §6.1
    "NLGPC Nu=1 (closed form)": ("fig3", ["controller.N2=5"]),
    "NLGPC Nu=1 du_max=0.5 (clip)": ("fig3", ["controller.N2=5", "controller.du_max=0.5"]),
    "NLGPC Nu=2 (box LS)": ("fig3", ["controller.N2=5", "controller.Nu=2"]),
    "NLGPC Nu=3 du_max=0.5 (box LS)": (
        "fig3",
        ["controller.N2=5", "controller.Nu=3", "controller.du_max=0.5"],
    ),
    "GPC Nu=1 (closed form)": ("model2_gpc_lam1", ["controller.N2=5"]),
    "GPC Nu=2 du_max=0.5 (active set)": (
        "model2_gpc_lam1",
        ["controller.N2=5", "controller.Nu=2", "controller.du_max=0.5"],
    ),
    "GPC Nu=3 du_max=0.2 (active set)": (
        "model2_gpc_lam1",
        ["controller.N2=5", "controller.Nu=3", "controller.du_max=0.2"],
    ),
}


def qp_path(repeat: int) -> dict[str, dict[str, float]]:
    """Per-sample cost of the constrained paths: µs per sample and QP solves per sample.

    The solves are counted by wrapping the solvers the controllers call; a sample whose
    unconstrained optimum is feasible needs no solve.
    """
    calls = [0]

    def counted(fn):  # type: ignore[no-untyped-def]
        def wrap(*a, **k):  # type: ignore[no-untyped-def]
            calls[0] += 1
            return fn(*a, **k)

        return wrap

    orig = nlgpc.box_lsq, gpc.ineq_qp
    out: dict[str, dict[str, float]] = {}
    try:
        nlgpc.box_lsq, gpc.ineq_qp = counted(orig[0]), counted(orig[1])
        for label, (name, ov) in QP_CASES.items():
            us = single_times(name, repeat, ov)[0]
            calls[0] = 0
            res = build(compose_config([f"experiment={name}", *ov])).run()
            out[label] = {"us_per_sample": us, "solves_per_sample": calls[0] / res.y.size}
    finally:
        nlgpc.box_lsq, gpc.ineq_qp = orig
    return out


def print_qp(repeat: int) -> dict[str, dict[str, float]]:
    """Print :func:`qp_path`'s table and return it."""
    table = qp_path(repeat)
    print(f"{'constrained path (single run)':36s} {'us/sample':>10s} {'solves/sample':>14s}")
    for label, v in table.items():
        print(f"{label:36s} {v['us_per_sample']:10.1f} {v['solves_per_sample']:14.2f}")
    return table


FIG3_GOAL_S = 1.5  # issue 17: `python -m experiments.run experiment=fig3`, wall, import included
FIGURES_WARM_GOAL_S = 15.0  # issue 17: `make figures` with the venv and the run cache in place


def _measured(cmd: Sequence[str], cwd: Path) -> tuple[float, float]:
    """Wall and CPU seconds of one command, its children included (output discarded);
    it must succeed."""
    t0, c0 = time.perf_counter(), _children_cpu()
    subprocess.run(list(cmd), cwd=cwd, check=True, capture_output=True)
    return time.perf_counter() - t0, _children_cpu() - c0


def _children_cpu() -> float:
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return kids.ru_utime + kids.ru_stime


def make_test_times(root: Path) -> dict[str, float]:
    """``make test`` once: its wall and CPU seconds, and the CPU seconds of its parts.

    CPU is every process's user + system time (pytest's workers and the regression's
    pools included). The regression writes its own parts (``--times``: the metrics and
    claims, the other results, each product); pytest's is the rest of make test's
    (make itself is a few milliseconds).
    """
    with tempfile.TemporaryDirectory(prefix="nlgpc-bench-") as tmp:
        json_path = Path(tmp) / "times.json"
        wall, cpu = _measured(["make", "test", f"REGRESSION_ARGS=--times {json_path}"], root)
        parts = json.loads(json_path.read_text(encoding="utf-8"))
    regression = sum(parts[k]["cpu_s"] for k in ("start_up", "compare", "results"))
    out = {"make_test_s": wall, "make_test_cpu_s": cpu, "pytest_cpu_s": cpu - regression}
    out["regression_cpu_s"] = regression
    out["regression_compare_cpu_s"] = parts["compare"]["cpu_s"]
    for name, t in parts["products"].items():
        out[f"regression_{name}_cpu_s"] = t["cpu_s"]
    return out


def command_times(repeat: int, with_test: bool = False) -> dict[str, float | list[float]]:
    """The users' commands as they type them, wall time (the README's Speed table).

    ``fig3``: ``python -m experiments.run experiment=fig3`` (from the checkout, or from
    a temporary folder when installed) into a temporary folder, ``repeat`` times; in a
    checkout (a ``Makefile`` beside ``experiments/``) also ``make figures`` twice (the
    second is the warm one: venv and run cache in place; it leaves the tracked files as
    they were) and, ``with_test``, ``make test``.
    """
    root = PACKAGE.parent
    out: dict[str, float | list[float]] = {}
    with tempfile.TemporaryDirectory(prefix="nlgpc-bench-") as tmp:
        cwd = root if (root / "Makefile").is_file() else Path(tmp)  # a checkout: from it
        run = [sys.executable, "-m", f"{PACKAGE.name}.run", "experiment=fig3"]
        out["fig3_s"] = [
            _measured([*run, f"hydra.run.dir={tmp}/run{i}"], cwd)[0] for i in range(repeat)
        ]
    if (root / "Makefile").is_file():
        out["make_figures_first_s"] = _measured(["make", "figures"], root)[0]
        out["make_figures_warm_s"] = _measured(["make", "figures"], root)[0]
        if with_test:
            out.update(make_test_times(root))
    return out


def print_commands(repeat: int, with_test: bool) -> dict[str, Any]:
    """:func:`command_times`, printed with the machine and the load; the numbers."""
    load0, ref0 = os.getloadavg()[0], speed_reference()
    t = command_times(repeat, with_test)
    load1, ref1 = os.getloadavg()[0], speed_reference()
    fig3 = sorted(t["fig3_s"])  # type: ignore[arg-type]
    print(f"machine: {machine()}; load average (1 min) {load0:.2f} -> {load1:.2f}")
    print(f"speed reference (speed_reference, CPU s): {ref0:.2f} -> {ref1:.2f}")
    print(
        f"python -m experiments.run experiment=fig3: median {statistics.median(fig3):.2f} s, "
        f"best {fig3[0]:.2f} s of {len(fig3)} (goal <= {FIG3_GOAL_S} s)"
    )
    if "make_figures_warm_s" in t:
        print(
            f"make figures: {t['make_figures_first_s']:.1f} s, then warm "
            f"{t['make_figures_warm_s']:.1f} s (goal <= {FIGURES_WARM_GOAL_S} s)"
        )
    if "make_test_s" in t:
        print(
            f"make test: {t['make_test_s']:.0f} s (goal <= 180 s), CPU "
            f"{t['make_test_cpu_s']:.0f} s (goal <= 330 s): pytest {t['pytest_cpu_s']:.0f} s, "
            f"regression {t['regression_cpu_s']:.0f} s"
        )
        parts = {k[len("regression_") : -len("_cpu_s")]: v for k, v in t.items()
                 if k.startswith("regression_") and k != "regression_cpu_s"}  # fmt: skip
        print("  regression CPU s: " + ", ".join(f"{k} {v:.0f}" for k, v in parts.items()))
    return {
        **t,
        "load_average_start": load0,
        "load_average_end": load1,
        "speed_reference_start_s": ref0,
        "speed_reference_end_s": ref1,
        "machine": machine(),
    }


def _options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--batch-size", type=int, default=1000)
    p.add_argument("--seeds", type=int, default=1000, help="Monte Carlo seeds")
    p.add_argument("--qp", action="store_true", help="only the constrained (QP) paths")
    p.add_argument("--commands", action="store_true",
                   help="only the users' commands, wall time: fig3 from the CLI, make "
                   "figures (twice)")  # fmt: skip
    p.add_argument("--with-test", action="store_true",
                   help="--commands: make test too, wall and CPU")  # fmt: skip


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_command(__doc__, argv, workers=os.cpu_count() or 1, json=True, options=_options)
    if args.commands or args.qp:
        what, numbers = (
            ("commands", print_commands(args.repeat, args.with_test))
            if args.commands
            else ("qp_path", print_qp(args.repeat))
        )
        if args.json:
            print(json.dumps({what: numbers}, sort_keys=True))
        return
    S, rep = args.batch_size, args.repeat
    out: dict[str, Any] = {"batch_size": S, "cpu_count": os.cpu_count(), "machine": machine()}
    out["load_average_start"] = os.getloadavg()[0]
    print(f"machine: {out['machine']}")
    print(f"load average (1 min) at the start: {out['load_average_start']:.2f}")
    head = f"{'single us/sample':>17s} {'single run s':>13s} {f'batch S={S} us/run-sample':>26s}"
    print(f"{'experiment':18s} {head}")
    single, single_s, batch = {}, {}, {}
    for name in EXPERIMENTS:
        single[name], single_s[name] = single_times(name, rep)
        batch[name] = batch_us(name, S, max(1, rep // 2))
        print(f"{name:18s} {single[name]:17.1f} {single_s[name]:13.3f} {batch[name]:26.3f}")
    out.update(single_us_per_sample=single, single_run_s=single_s, batch_us_per_run_sample=batch)
    worst = max(single_s, key=single_s.__getitem__)
    fig3 = batch.get(GROWTH_CASE, float("nan"))
    print(
        f"goals (issue 17, CPU time at load {os.getloadavg()[0]:.2f}): slowest single run "
        f"{worst} {single_s[worst]:.3f} s (<= {SINGLE_RUN_GOAL_S} s); {GROWTH_CASE} at S = {S} "
        f"{fig3:.3f} us per run-sample (<= {BATCH_GOAL_US} at S = 1000)"
    )
    print(f"\ngrowth, {GROWTH_CASE} batched (us per run-sample):")
    out["growth"] = {"case": GROWTH_CASE}
    # per run-sample: flat along samples when the cost per sample does not grow with the run
    growth = (("S", S_GRID, "by_batch_size"), ("samples", SAMPLES_GRID, "by_samples"),
              ("controller.N2", N2_GRID, "by_N2"))  # fmt: skip
    for key, grid, name in growth:
        by = out["growth"][name] = {
            v: batch_us(GROWTH_CASE, v, max(1, rep // 2))
            if key == "S"
            else batch_us(GROWTH_CASE, S, 1, [f"{key}={v}"])
            for v in grid
        }
        print(f"  {key.rpartition('.')[2]:8s}" + "  ".join(f"{v:>8d}" for v in by))
        print("  us      " + "  ".join(f"{v:8.3f}" for v in by.values()))
    mem = peak_mb(GROWTH_CASE, S)
    print(f"  peak memory of one batch, {GROWTH_CASE} at S = {S}: {mem:.1f} MB")
    out["batch_peak_mb"] = mem
    wall, unstable = montecarlo(args.seeds, args.workers)
    print(
        f"\nMonte Carlo: {len(EXPERIMENTS)} paper runs x {args.seeds} seeds on "
        f"{args.workers} processes: {wall:.2f} s"
    )
    print("  unstable members: " + ", ".join(f"{k} {v}" for k, v in unstable.items()))
    out.update(montecarlo_seeds=args.seeds, montecarlo_s=wall, montecarlo_workers=args.workers,
               montecarlo_unstable=unstable)  # fmt: skip
    out["load_average_end"] = os.getloadavg()[0]
    print(f"load average (1 min) at the end: {out['load_average_end']:.2f}")
    if args.json:
        print(json.dumps(out, sort_keys=True))


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
