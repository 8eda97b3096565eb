"""Bad input on the command line: one line naming the key, status 2, nothing left behind.

The table :data:`BAD` holds every bad input a user met (issue 18), one case a row. Each
runs the CLI's own entry point in this process (``experiments.app.run.cli``, what
``python -m experiments.run`` calls), from a fresh working directory, and checks the
status, the single stderr line, the absence of a traceback and that no file or folder
appeared or vanished. Only the closed pipe needs a real process.
"""

from __future__ import annotations

import json
import logging
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from experiments.app import locks, preflight
from tests.helpers import hold_in_child, root_logger_kept, run_cli

ROOT = Path(__file__).resolve().parents[2]
ROOT_USER = os.geteuid() == 0  # root writes into a folder of mode 0555 all the same


def tree(root: Path) -> set[str]:
    """Every file and folder under ``root`` (relative), ``root`` itself included."""
    return {"."} | {p.relative_to(root).as_posix() for p in root.rglob("*")}


def _file(tmp: Path) -> str:
    (tmp / "a_file").write_text("the user's")
    return str(tmp / "a_file")


def _holding(name: str):  # type: ignore[no-untyped-def]
    def make(tmp: Path) -> str:
        (tmp / "old").mkdir()
        (tmp / "old" / name).write_text("an earlier run's")
        return str(tmp / "old")

    return make


def _read_only(tmp: Path) -> str:
    d = tmp / "locked"
    d.mkdir()
    d.chmod(0o555)
    return str(d)


def _user_folder(tmp: Path) -> str:
    (tmp / "mine").mkdir()
    (tmp / "mine" / "notes.txt").write_text("the user's")
    return str(tmp / "mine")


def _empty_user_dirs(tmp: Path) -> str:
    (tmp / "mine" / "deeper" / "run").mkdir(parents=True)
    return str(tmp / "mine" / "deeper" / "run")


# (arguments, the key the one line names, a set-up function or None); "{dir}" is replaced by
# the path the row's set-up function made in the working directory
BAD = [
    pytest.param(["hydra.run.dir=/proc/x"], "hydra.run.dir", None, id="proc"),
    pytest.param(["hydra.run.dir=/proc/1"], "hydra.run.dir", None, id="proc-existing"),
    pytest.param(["hydra.run.dir={dir}"], "hydra.run.dir", _file, id="existing-file"),
    pytest.param(["hydra.run.dir={dir}/x/y"], "hydra.run.dir", _file, id="under-a-file"),
    pytest.param(
        ["hydra.run.dir={dir}"], "hydra.run.dir", _holding("config.yaml"), id="only-config-yaml"
    ),
    pytest.param(["hydra.run.dir={dir}"], "hydra.run.dir", _holding("run.log"), id="only-run-log"),
    pytest.param(
        ["hydra.run.dir={dir}"], "hydra.run.dir", _holding("metrics.csv"), id="holding-metrics"
    ),
    pytest.param(
        ["hydra.run.dir={dir}"],
        "hydra.run.dir",
        _read_only,
        id="read-only",
        marks=pytest.mark.skipif(ROOT_USER, reason="root writes into a read-only folder"),
    ),
    pytest.param(["controller.N2=100000"], "controller.N2", None, id="huge-horizon"),
    pytest.param(
        ["controller=gpc", "controller.N2=60000"], "controller.N2", None, id="huge-horizon-gpc"
    ),
    pytest.param(
        ["controller.T=[1,-0.5]", "controller.memory=2000000000"],
        "controller.memory",
        None,
        id="huge-memory",
    ),
    pytest.param(["samples=100000000"], "samples", None, id="huge-trajectory"),
    pytest.param(
        ["max_trajectory_mb=-1"], "max_trajectory_mb", None, id="trajectory-limit-negative"
    ),
    pytest.param(["max_trajectory_mb=0"], "max_trajectory_mb", None, id="trajectory-limit-zero"),
    pytest.param(["n_seeds=0"], "n_seeds", None, id="n-seeds-zero"),
    pytest.param(["controller.lam=inf"], "controller.lam", None, id="lam-inf"),
    pytest.param(
        ["-m", "controller.lam=1,inf", "hydra.sweep.dir=sweep"],
        "controller.lam",
        None,
        id="lam-inf-in-a-sweep",
    ),
    pytest.param(
        ["controller=gpc", "controller.lam=inf"], "controller.lam", None, id="gpc-lam-inf"
    ),
    pytest.param(["plant.setpoints=[]"], "plant.setpoints", None, id="plant-setpoints-empty"),
    pytest.param(["setpoints=[]"], "setpoints", None, id="setpoints-empty"),
    pytest.param(["n_seeds=2", "seed=-1"], "seed", None, id="batch-negative-seed"),
    pytest.param(["plant.setpoints=[1,.inf]"], "plant.setpoints[1]", None, id="setpoint-nan"),
    pytest.param(["plant=hammerstein_schema"], "plant", None, id="plant-schema"),
    pytest.param(["plant=cstr_schema"], "plant", None, id="cstr-schema"),
    pytest.param(["controller=gpc_schema"], "controller", None, id="controller-schema"),
    pytest.param(["estimator=rls_schema"], "estimator", None, id="estimator-schema"),
    # Hydra's own refusals, caught first (experiments.app.overrides): one line, status 2
    pytest.param(["plant.foo=1"], "plant.foo", None, id="unknown-key"),
    pytest.param(["foo=1"], "foo", None, id="unknown-top-level-key"),
    pytest.param(["controller.N1=abc"], "controller.N1", None, id="wrong-type"),
    pytest.param(["plant.A=abc"], "plant.A", None, id="not-a-list"),
    pytest.param(["plant=nosuch"], "plant", None, id="no-such-option"),
    pytest.param(["-m", "seed=0,1", "--cfg", "job"], "command line", None, id="two-modes"),
    pytest.param(["experiment=fig9"], "experiment", None, id="no-such-experiment"),
    pytest.param(
        ["-m", "controller.lam=0.1,abc", "hydra.sweep.dir=sweep"],
        "controller.lam",
        None,
        id="bad-value-in-a-sweep",
    ),
    pytest.param(["-m", "seed=range(0)", "hydra.sweep.dir=sweep"], "seed", None, id="empty-sweep"),
    pytest.param(
        ["-m", "seed=range(5,5)", "hydra.sweep.dir=sweep"],
        "seed",
        None,
        id="empty-sweep-range",
    ),
    pytest.param(
        ["-m", "seed=0,1", "hydra.sweep.dir=/proc/x"], "hydra.sweep.dir", None, id="sweep-proc"
    ),
    pytest.param(
        ["-m", "seed=0,1", "hydra.sweep.dir={dir}"], "hydra.sweep.dir", _file, id="sweep-file"
    ),
    pytest.param(["controller.N2=1"], "controller.N2", None, id="short-horizon"),
    pytest.param(["plant.A=[2,1]"], "plant.A", None, id="not-monic"),
    pytest.param(["plant.A=[1,1e308]"], "plant.A", None, id="overflowing"),
    pytest.param(
        ["controller.N2=1", "hydra.run.dir={dir}"],
        "controller.N2",
        _empty_user_dirs,
        id="into-empty-user-dirs",
    ),
    pytest.param(
        ["controller.N2=1", "hydra.run.dir={dir}"],
        "controller.N2",
        _user_folder,
        id="into-user-folder",
    ),
    pytest.param(
        ["controller.N2=1", "hydra.run.dir={dir}/new/run"],
        "controller.N2",
        _empty_user_dirs,
        id="below-empty-user-dirs",
    ),
]


@pytest.mark.parametrize(("args", "key", "setup"), BAD)
def test_bad_input_is_one_line_status_2_and_leaves_nothing(
    tmp_path: Path, args: list[str], key: str, setup, monkeypatch, capsys
) -> None:
    where = setup(tmp_path) if setup is not None else ""
    args = [a.replace("{dir}", where) for a in args]
    before = tree(tmp_path)
    code, out, err = run_cli(args, tmp_path, monkeypatch, capsys)
    assert code == 2, (out, err)
    assert err.count("\n") == 1 and err.startswith(f"error: {key}:"), err
    assert "Traceback" not in out + err
    assert tree(tmp_path) == before  # nothing made, nothing removed
    assert not os.path.lexists("/proc/x")
    assert preflight.MADE == []


@pytest.mark.parametrize(
    ("flags", "first"),
    [
        (["--cfg", "job"], "plant:"),
        (["--cfg", "hydra"], "hydra:"),
        (["--cfg=all"], "hydra:"),
        (["--info"], "Hydra "),
        (["--info", "defaults"], ""),
    ],
    ids=["cfg-job", "cfg-hydra", "cfg-all", "info", "info-defaults"],
)
def test_cfg_and_info_print_and_run_nothing(
    tmp_path: Path, flags: list[str], first: str, monkeypatch, capsys
) -> None:
    """``--cfg job`` prints the composed config (``experiment=fig3``'s own values) and exits
    0; no run, no folder, nothing on stderr."""
    args = ["experiment=fig3", "controller.lam=0.5", f"hydra.run.dir={tmp_path}/run", *flags]
    code, out, err = run_cli(args, tmp_path, monkeypatch, capsys)
    assert code == 0 and "error:" not in err, err  # (a stale handler may complain)
    assert out.lstrip().startswith(first), out[:200]
    if flags[0] == "--cfg":
        assert "name: fig3" in out or "lam: 0.5" in out or "hydra:" in out
    assert tree(tmp_path) == {"."}


@pytest.fixture
def made_reset():  # type: ignore[no-untyped-def]
    yield
    preflight.MADE.clear()


def test_only_the_folders_this_process_made_are_removed(tmp_path: Path, made_reset) -> None:
    """The user's empty folders above the run's directory survive; the run's own do not."""
    user = tmp_path / "mine" / "empty"
    user.mkdir(parents=True)
    run_dir = user / "new" / "run"
    made = preflight.prepare_run_dir(run_dir)
    assert made == [user / "new", run_dir] and run_dir.is_dir()
    preflight.leave_nothing(run_dir)
    assert user.is_dir() and not (user / "new").exists()
    # a file that appeared in a folder the run made keeps that folder
    run_dir = user / "again"
    preflight.prepare_run_dir(run_dir / "sub")
    (run_dir / "notes.txt").write_text("the user's")
    preflight.leave_nothing()
    assert (run_dir / "notes.txt").is_file() and not (run_dir / "sub").exists()


def test_a_refused_run_into_an_empty_folder_keeps_it_and_its_parents(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    run_dir = tmp_path / "a" / "b" / "run"
    run_dir.mkdir(parents=True)
    args = ["controller.N2=1", f"hydra.run.dir={run_dir}"]
    code, _, _ = run_cli(args, tmp_path, monkeypatch, capsys)
    assert code == 2
    assert run_dir.is_dir() and not any(run_dir.iterdir())


def test_help_offers_options_not_schemas(tmp_path: Path, monkeypatch, capsys) -> None:
    code, out, _ = run_cli(["--help"], tmp_path, monkeypatch, capsys)
    assert code == 0
    assert "plant: cstr, custom, model1, model2, model3, model4" in out
    assert "controller: gpc, nlgpc, nmpc" in out
    assert "_schema" not in out
    assert tree(tmp_path) == {"."}


def test_help_into_a_closed_pipe_is_one_line() -> None:
    """``--help | head``: the reader has gone before the help is written."""
    p = subprocess.Popen(
        [sys.executable, "-m", "experiments.run", "--help"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stdout is not None and p.stderr is not None
    p.stdout.close()  # the reader is gone before the help is written
    err = p.stderr.read()
    p.wait(timeout=120)
    assert p.returncode == 2, err
    assert err.count("\n") == 1 and err.startswith("error: stdout:"), err
    assert "Traceback" not in err and "BrokenPipeError" not in err


def test_a_run_into_a_closed_pipe_is_one_line_and_its_files_are_whole(tmp_path: Path) -> None:
    """``python -m experiments.run … | head -0``: no logging traceback; the run's files written."""
    out = tmp_path / "run"
    p = subprocess.Popen(
        [sys.executable, "-m", "experiments.run", "samples=20", f"hydra.run.dir={out}"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stdout is not None and p.stderr is not None
    p.stdout.close()
    err = p.stderr.read()
    p.wait(timeout=120)
    assert p.returncode == 2, err
    assert err.count("\n") == 1 and err.startswith("error: stdout:"), err
    assert (out / "metrics.csv").is_file() and "output:" in (out / "run.log").read_text()


def test_a_directory_locked_by_another_process_is_refused(tmp_path: Path, made_reset) -> None:
    """A folder whose OS lock another process holds is refused naming the holder; once that
    process is gone the lock file left on disk blocks nothing."""
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    holder = hold_in_child(run_dir)
    try:
        with pytest.raises(preflight.Refused, match=f"in use by pid {holder.pid} on host"):
            preflight.prepare_run_dir(run_dir)
        assert locks.HELD == {}
    finally:
        holder.kill()
        holder.wait()
    assert (run_dir / locks.LOCK).is_file()  # left by the killed holder, but not held
    preflight.prepare_run_dir(run_dir)
    assert locks.HELD and json.loads((run_dir / locks.LOCK).read_text())["pid"] == os.getpid()
    locks.release()
    assert sorted(p.name for p in run_dir.iterdir()) == [locks.LOCK]


@pytest.mark.slow
def test_two_runs_at_once_into_one_directory(tmp_path: Path) -> None:
    """Exactly one of two simultaneous runs into the same directory runs; the other
    exits 2 with one line naming the lock's holder (or, if the first one had finished,
    finds it done and does not run again); the directory holds one run's files."""
    from experiments.app.io import ROOT

    out = tmp_path / "same"
    cmd = [sys.executable, "-m", "experiments.run", "experiment=fig3", f"hydra.run.dir={out}"]
    procs = [
        subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=120) for p in procs]  # (stdout, stderr)
    results = [(p.returncode, err, out) for p, (out, err) in zip(procs, outs, strict=True)]
    codes = sorted(code for code, _, _ in results)
    err = next((e for code, e, _ in results if code == 2), "")
    # the second is refused (in use), or, if the first had finished, finds it done (status 0)
    assert codes == [0, 2] or (codes == [0, 0] and "not run again" in str(results)), results
    if err:
        assert err.count("\n") == 1 and "is in use by pid" in err, err
    assert sorted(p.name for p in out.iterdir()) == [
        ".nlgpc.lock",
        "config.yaml",
        "metrics.csv",
        "run.log",
        "trajectory.csv",
    ]


def _readme_statuses() -> dict[int, str]:
    """The README's table of exit statuses: ``{status: when}``."""
    text = (ROOT / "README.md").read_text()
    table = text.split("The exit statuses of `python -m experiments.run`", 1)[1]
    rows = re.findall(r"^\| (\d+) \| (.+) \|$", table.split("\n\n", 2)[1], re.M)
    return {int(code): when for code, when in rows}


def test_the_readme_states_the_status_of_a_refusal(tmp_path: Path, monkeypatch, capsys) -> None:
    """The README's error section and the CLI agree (issue 27): a refusal's status is the
    table's "refusal" row, and each example refusal prints the README's line."""
    statuses = _readme_statuses()
    refusal = [code for code, when in statuses.items() if "a refusal" in when]
    assert refusal == [2] and {0, 2, 130, 143} <= set(statuses), statuses
    text = (ROOT / "README.md").read_text().split("**Errors.**", 1)[1]
    examples = re.findall(r"^\$ python -m experiments\.run (.+)\n(error: .+)$", text, re.M)
    assert examples, "the README's error section lost its examples"
    for args, line in examples:
        code, _, err = run_cli(args.split(), tmp_path, monkeypatch, capsys)
        assert (code, err.strip()) == (refusal[0], line)


def test_a_run_in_this_process_leaves_no_handler_on_a_closed_stream(
    tmp_path: Path, monkeypatch, capsys
) -> None:  # type: ignore[no-untyped-def]
    """Hydra gives the root logger handlers on this test's captured streams (closed when
    the test ends); :func:`run_cli` takes them off again (:func:`root_logger_kept`)."""
    root = logging.getLogger()
    before, level = root.handlers[:], root.level
    with root_logger_kept():
        logging.getLogger().addHandler(logging.StreamHandler(sys.stderr))
        assert root.handlers != before
    assert root.handlers == before
    code, _, err = run_cli(["samples=10"], tmp_path, monkeypatch, capsys)
    assert code == 0, err
    assert root.handlers == before and root.level == level
