"""experiments/checks/bench.py's make-test line: the wall and CPU seconds of make test and
of its parts (pytest, the regression and its products), and the CPU it counts."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import pytest

from experiments.checks import bench, results


def test_make_test_times_splits_the_cpu_into_pytest_and_the_regressions_parts(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    asked: list[list[str]] = []

    def fake(cmd: Sequence[str], cwd: Path) -> tuple[float, float]:
        asked.append(list(cmd))
        (arg,) = [c for c in cmd if c.startswith("REGRESSION_ARGS=--times ")]
        parts = {
            "start_up": {"cpu_s": 3.0},
            "compare": {"wall_s": 40.0, "cpu_s": 50.0},
            "results": {"wall_s": 60.0, "cpu_s": 100.0},
            "products": {"paper": {"wall_s": 9.0, "cpu_s": 8.0}},
        }
        Path(arg.split(" ", 1)[1]).write_text(json.dumps(parts))
        return 170.0, 320.0

    monkeypatch.setattr(bench, "_measured", fake)
    t = bench.make_test_times(tmp_path)
    assert asked[0][:2] == ["make", "test"]
    assert t["make_test_s"] == 170.0 and t["make_test_cpu_s"] == 320.0
    assert t["regression_cpu_s"] == 153.0 and t["pytest_cpu_s"] == 320.0 - 153.0
    assert t["regression_compare_cpu_s"] == 50.0 and t["regression_paper_cpu_s"] == 8.0


def test_the_cpu_of_a_command_counts_its_children() -> None:
    spin = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.1: pass"
    quick = [sys.executable, "-I", "-S"]  # no site: the interpreter alone
    code = f"import subprocess; subprocess.run({[*quick, '-c', spin]!r})"
    before = results.cpu_seconds()
    wall, cpu = bench._measured([*quick, "-c", code], Path.cwd())
    assert cpu >= 0.1 and wall > 0  # the grandchild's 0.1 s of CPU is in
    assert results.cpu_seconds() - before >= 0.1  # and in this process's, a waited-for child


def test_the_speed_reference_is_cpu_seconds_of_the_fixed_loop() -> None:
    """The reference is the best of its repeats, CPU seconds of real work (not 0, not a
    wall time spent sleeping)."""
    t = bench.speed_reference(repeat=2)
    assert 0.005 < t < 30.0
    t0 = time.process_time()
    bench.speed_reference(repeat=1)
    assert time.process_time() - t0 >= 0.5 * t
