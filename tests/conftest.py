"""Test session setup: the app is imported from this checkout, in subprocesses too.

The Hydra app ``experiments`` is not installed as a top-level package (setup.py
installs it as ``nlgpc_experiments``): it is found from the repository root, as
``pythonpath = ["."]`` in pyproject.toml does for this process. Tests that start
``python -m experiments.run`` from another folder get the root on PYTHONPATH.
"""

from __future__ import annotations

import os
import resource
from pathlib import Path

import pytest

# One BLAS thread per process, this one and every subprocess a test starts (set before numpy
# is imported): pytest-xdist already runs a worker per core, and OpenBLAS's own threads on
# top of them spin for work (about a quarter more CPU in the optimisation tests, none
# faster). A user's setting is kept.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
ROOT = Path(__file__).resolve().parent.parent
_paths = [str(ROOT), *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))]
os.environ["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(_paths))
_START = pytest.StashKey[float]()


# --- CPU seconds per test (`pytest --cpu-durations=N`) ----------------------------------------
# pytest's --durations is wall time, which other load on a shared machine stretches; the
# goal of < 5 s per unit test is checked in CPU seconds: the test's process and every
# child it waited for (a subprocess, a pool's workers), setup and teardown included.


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--cpu-durations",
        type=int,
        default=None,
        metavar="N",
        help="list the N tests with the most CPU seconds (0: all)",
    )


def _cpu() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None):  # type: ignore[no-untyped-def]
    item.stash[_START] = _cpu()
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):  # type: ignore[no-untyped-def, type-arg]
    outcome = yield
    if call.when == "teardown" and item.config.getoption("cpu_durations") is not None:
        report = outcome.get_result()
        report.user_properties.append(("cpu_s", _cpu() - item.stash[_START]))


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:  # type: ignore[no-untyped-def]
    n = config.getoption("cpu_durations")
    if n is None:
        return
    rows = [
        (dict(r.user_properties)["cpu_s"], r.nodeid)
        for key in ("passed", "failed", "error", "")
        for r in terminalreporter.stats.get(key, [])
        if getattr(r, "when", None) == "teardown" and "cpu_s" in dict(r.user_properties)
    ]
    rows.sort(reverse=True)
    terminalreporter.write_sep("=", f"CPU seconds per test (of {len(rows)})")
    for cpu, nodeid in rows if n == 0 else rows[:n]:
        terminalreporter.write_line(f"{cpu:8.2f}s {nodeid}")
    terminalreporter.write_line(f"{sum(c for c, _ in rows):8.2f}s in all")
