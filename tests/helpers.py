"""Small helpers the tests share (not oracles: see tests/oracles.py for those)."""

from __future__ import annotations

import logging
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.paper.grades import DEFAULT_VALUE

ONE = np.ones(1, dtype=bool)  # the one member of a batch of one, active


def attach(ctl, samples: int, S: int = 1) -> tuple[np.ndarray, np.ndarray, int]:  # type: ignore[no-untyped-def]
    """Loop buffers ``(length, S)`` at rest (zeros), the controller started on them.

    Returns ``(y, u, pad)``: time t sits at index ``pad + t``.
    """
    L = ctl.pad_needed + samples + 1
    y, u = np.zeros((L, S)), np.zeros((L, S))
    ctl.start(y, u)
    return y, u, ctl.pad_needed


@contextmanager
def root_logger_kept() -> Iterator[None]:
    """The root logger's handlers and level as they were before the block, whatever ran.

    A Hydra run in this process gives the root logger handlers on the streams captured
    for it (:func:`run_cli`: pytest's, closed when the test ends), and a later test's first
    log record before Hydra's own set-up then printed ``--- Logging error ---`` into that
    test's stderr (seen once the scheduling put such a test after one that ran Hydra).
    The handlers the block added are closed. Used around the run in :func:`run_cli` and
    :func:`cli_in_process`, inside one test phase, so pytest's own handlers are the same
    before and after.
    """
    root = logging.getLogger()
    handlers, level = root.handlers[:], root.level
    try:
        yield
    finally:
        for handler in root.handlers:
            if handler not in handlers:
                handler.close()
        root.handlers[:] = handlers
        root.setLevel(level)


def run_cli(args: list[str], cwd: Path, monkeypatch, capsys) -> tuple[int, str, str]:  # type: ignore[no-untyped-def]
    """``python -m experiments.run *args`` in this process: ``(status, stdout, stderr)``.

    The CLI's own entry point (``experiments.app.run.cli``) from ``cwd``, without the
    second or so a new interpreter costs. The machine's memory is taken as 8 GiB, so
    that the size refusals do not depend on the machine the tests run on.
    """
    from hydra.core.global_hydra import GlobalHydra

    from experiments.app import limits
    from experiments.app.run import cli

    monkeypatch.setattr(limits, "physical_memory", lambda: 8.0 * 2**30)
    monkeypatch.chdir(cwd)
    monkeypatch.setattr(sys, "argv", ["experiments.run", *args])
    GlobalHydra.instance().clear()  # hydra.main initialises its own (compose_config may have)
    code = 0
    try:
        with root_logger_kept():
            cli()
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else 1
    finally:
        GlobalHydra.instance().clear()
    out, err = capsys.readouterr()
    return code, out, err


def cli_in_process(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """:func:`run_cli` without pytest's fixtures, shaped like ``subprocess.run``'s answer."""
    import contextlib
    import io
    import os

    from hydra.core.global_hydra import GlobalHydra

    from experiments.app.run import cli

    out, err = io.StringIO(), io.StringIO()
    argv, here = sys.argv, Path.cwd()
    code = 0
    os.chdir(cwd)
    sys.argv = ["experiments.run", *args]
    GlobalHydra.instance().clear()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), root_logger_kept():
            cli()
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else 1
    finally:
        GlobalHydra.instance().clear()
        sys.argv = argv
        os.chdir(here)
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())


def multiverse_rows(rows: list[tuple[str, str, str, str, bool]], **extra: object) -> pd.DataFrame:
    """A multiverse table (results/multiverse.csv's columns the headline reads) from
    ``(ledger, option, claim, verdict, applied)``; ``extra``: more columns, one value each."""
    return pd.DataFrame(
        [
            {
                "ledger": led,
                "option": opt,
                "claim": claim,
                "kind": "claim",
                "counted": True,
                "verdict": verdict,
                "default": led == DEFAULT_VALUE,
                "applied": applied,
                **extra,
            }
            for led, opt, claim, verdict, applied in rows
        ]
    )


HOLD = (
    "import sys; from experiments.app.locks import hold; "
    "assert hold(sys.argv[1]) is None; print('held', flush=True); sys.stdin.read()"
)


def hold_in_child(folder: Path) -> subprocess.Popen[str]:
    """Another process holding ``folder``'s OS lock (as a run or a sweep does) until killed."""
    root = Path(__file__).resolve().parents[1]
    child = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(folder)],
        cwd=root,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert child.stdout is not None and child.stdout.readline().strip() == "held"
    return child
