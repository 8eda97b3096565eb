"""Faults a user meets: killed runs and sweeps, two at once into one folder, finished results.

Each fault ends in one of two ways: the work goes on (a re-run into the same folder
resumes: finished jobs kept byte for byte and not run again), or it is refused in one
line on stderr with status 2 that says what to do. The kills are at a seeded random
point (after a seeded number of finished jobs, then a seeded delay); whatever that
point, nothing blocks the re-run and nothing finished is lost. A process that holds a
folder is either a real run or sweep, or :func:`tests.helpers.hold_in_child` standing in
for one (the same OS lock), so that the refusals need no race to be seen.
"""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from experiments.app import locks, sweep
from experiments.app.compose import compose_config
from experiments.app.sweep import MARKER
from tests.helpers import hold_in_child, run_cli

ROOT = Path(__file__).resolve().parents[2]
SWEEP = ["samples=30", "seed=0,1,2"]
KILLS = [signal.SIGTERM, signal.SIGKILL]


def start(*args: str) -> subprocess.Popen[str]:
    """``python -m experiments.run *args`` as a process of its own (so that it can be killed)."""
    return subprocess.Popen(
        [sys.executable, "-m", "experiments.run", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_held(folder: Path, proc: subprocess.Popen[str], timeout: float = 60) -> None:
    """Wait until ``proc`` holds ``folder``'s lock (its pid in the lock file, lock held)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if f"pid {proc.pid} " in (locks.held_elsewhere(folder) or ""):
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    raise AssertionError(f"{proc.pid} never held {folder}")


def refused(code: int, err: str, *words: str) -> None:
    """One line on stderr, status 2, no traceback, naming ``words``."""
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("error: "), err
    assert "Traceback" not in err
    for word in words:
        assert word in err, (word, err)


def finished_jobs(sweep_dir: Path) -> dict[str, tuple[bytes, bytes, int]]:
    """Each finished job's marker and metrics bytes, and the metrics' modification time."""
    out = {}
    for marker in sorted(sweep_dir.glob(f"*/{MARKER}")):
        metrics = marker.parent / "metrics.csv"
        out[marker.parent.name] = (
            marker.read_bytes(),
            metrics.read_bytes(),
            metrics.stat().st_mtime_ns,
        )
    return out


def tree(root: Path) -> set[str]:
    return {p.relative_to(root).as_posix() for p in root.rglob("*")}


# --- killed ------------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("sig", KILLS, ids=lambda s: s.name)
def test_a_killed_sweep_resumes_into_its_folder(tmp_path: Path, sig, monkeypatch, capsys) -> None:
    """Killed after a seeded number of finished jobs: no lock held, the re-run keeps the
    finished jobs untouched (reused, not run again) and runs the rest."""
    rng = random.Random(27 + int(sig))
    sweep_dir = tmp_path / "sweep"
    args = ["-m", f"hydra.sweep.dir={sweep_dir}", *SWEEP]
    proc = start(*args)
    wait_held(sweep_dir, proc)
    k = rng.randrange(3)  # finished jobs before the kill
    assert proc.stdout is not None
    done = 0
    while done < k and (line := proc.stdout.readline()):
        done += ": done" in line
    time.sleep(rng.uniform(0.0, 0.3))
    proc.send_signal(sig)
    proc.communicate(timeout=60)
    assert locks.held_elsewhere(sweep_dir) is None  # the lock file may stay; nobody holds it
    before = finished_jobs(sweep_dir)
    assert len(before) >= done
    code, _, err = run_cli(args, tmp_path, monkeypatch, capsys)
    assert code == 0, err
    after = finished_jobs(sweep_dir)
    assert sorted(after) == ["0", "1", "2"]
    assert {j: after[j] for j in before} == before  # the same bytes, not written again
    df = pd.read_csv(sweep_dir / "summary.csv")
    assert len(df) == 3 and (df["status"] == "ok").all(), df
    assert int(df["reused"].sum()) == len(before)


@pytest.mark.slow
@pytest.mark.parametrize("sig", KILLS, ids=lambda s: s.name)
def test_a_killed_run_leaves_no_lock(tmp_path: Path, sig, monkeypatch, capsys) -> None:
    """Killed at a seeded point: nothing blocks the re-run into its folder. A finished run is
    not run again; an interrupted one is refused saying how to run it again, and runs with
    the switch; a folder with nothing of the run in it takes the run."""
    rng = random.Random(270 + int(sig))
    out = tmp_path / "run"
    args = ["samples=600", f"hydra.run.dir={out}"]
    proc = start(*args)
    wait_held(out, proc)
    time.sleep(rng.uniform(0.0, 1.0))
    proc.send_signal(sig)
    proc.communicate(timeout=60)
    assert locks.held_elsewhere(out) is None
    finished = (out / "metrics.csv").is_file()
    interrupted = not finished and any(p.name in ("run.log", "config.yaml") for p in out.iterdir())
    code, stdout, err = run_cli(args, tmp_path, monkeypatch, capsys)
    if finished:
        assert code == 0 and "not run again" in stdout, (stdout, err)
    elif interrupted:
        refused(code, err, "interrupted run", "NLGPC_OVERWRITE=1")
        monkeypatch.setenv(locks.OVERWRITE_ENV, "1")
        code, stdout, err = run_cli(args, tmp_path, monkeypatch, capsys)
    assert code == 0, err
    assert (out / "metrics.csv").is_file() and (out / "config.yaml").is_file()


# --- two at once -------------------------------------------------------------------------------


@pytest.mark.slow
def test_two_sweeps_at_once_into_one_folder(tmp_path: Path) -> None:
    """Never both running: one sweep runs, the other is refused naming it (or, started after
    the first had finished, reuses every job); the summary is the whole sweep's."""
    sweep_dir = tmp_path / "sweep"
    procs = [start("-m", f"hydra.sweep.dir={sweep_dir}", *SWEEP) for _ in range(2)]
    outs = [p.communicate(timeout=120) for p in procs]
    codes = [p.returncode for p in procs]
    assert sorted(codes) in ([0, 0], [0, 2]), outs
    for p, (stdout, err) in zip(procs, outs, strict=True):
        if p.returncode == 2:
            other = next(q for q in procs if q is not p)
            refused(2, err, "hydra.sweep.dir:", f"in use by pid {other.pid} ")
        elif codes == [0, 0] and "reused" in stdout:
            assert "3 reused" in stdout, stdout
    df = pd.read_csv(sweep_dir / "summary.csv")
    assert len(df) == 3 and (df["status"] == "ok").all(), df
    assert sorted(finished_jobs(sweep_dir)) == ["0", "1", "2"]


@pytest.mark.slow
def test_a_single_run_into_a_running_sweeps_folder_is_refused(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    """A real sweep and a single run into its folder: the run is refused (in use, or, if the
    sweep had finished, a sweep's folder); the sweep's jobs are whole."""
    sweep_dir = tmp_path / "sweep"
    proc = start("-m", f"hydra.sweep.dir={sweep_dir}", *SWEEP)
    wait_held(sweep_dir, proc)
    code, _, err = run_cli(
        ["samples=30", f"hydra.run.dir={sweep_dir}"], tmp_path, monkeypatch, capsys
    )
    refused(code, err, "hydra.run.dir:")
    assert f"in use by pid {proc.pid} " in err or "already holds a sweep" in err, err
    proc.communicate(timeout=120)
    assert proc.returncode == 0
    assert sorted(finished_jobs(sweep_dir)) == ["0", "1", "2"]
    assert not (sweep_dir / "metrics.csv").exists()


@pytest.mark.parametrize(
    "args",
    [
        pytest.param(["samples=30", "hydra.run.dir={dir}"], id="run-into-held"),
        pytest.param(["samples=30", "hydra.run.dir={dir}/0"], id="run-inside-held"),
        pytest.param(
            ["-m", "samples=30", "seed=0,1", "hydra.sweep.dir={dir}"], id="sweep-into-held"
        ),
    ],
)
def test_a_folder_another_process_holds_is_refused_naming_it(
    tmp_path: Path, args: list[str], monkeypatch, capsys
) -> None:
    """Held by a live process (a run or a sweep): refused in one line naming its pid and host;
    nothing written; once the holder is killed the same command runs."""
    folder = tmp_path / "held"
    folder.mkdir()
    holder = hold_in_child(folder)
    argv = [a.format(dir=folder) for a in args]
    try:
        before = tree(tmp_path)
        code, _, err = run_cli(argv, tmp_path, monkeypatch, capsys)
        refused(code, err, f"pid {holder.pid} on host", "wait for it to end")
        assert tree(tmp_path) == before
    finally:
        holder.kill()
        holder.wait()
    code, _, err = run_cli(argv, tmp_path, monkeypatch, capsys)
    assert code == 0, err


# --- finished results are never overwritten unless asked ---------------------------------------


def test_a_finished_run_of_another_config_is_refused_unless_overwrite(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    out = tmp_path / "run"
    assert run_cli(["samples=30", f"hydra.run.dir={out}"], tmp_path, monkeypatch, capsys)[0] == 0
    first = (out / "metrics.csv").read_bytes()
    code, stdout, _ = run_cli(["samples=30", f"hydra.run.dir={out}"], tmp_path, monkeypatch, capsys)
    assert code == 0 and "not run again" in stdout  # the same config: kept, not run again
    assert (out / "metrics.csv").read_bytes() == first
    other = ["samples=30", "seed=4", f"hydra.run.dir={out}"]
    code, _, err = run_cli(other, tmp_path, monkeypatch, capsys)
    refused(code, err, "finished run of another config", "NLGPC_OVERWRITE=1")
    assert (out / "metrics.csv").read_bytes() == first
    monkeypatch.setenv(locks.OVERWRITE_ENV, "1")
    assert run_cli(other, tmp_path, monkeypatch, capsys)[0] == 0
    assert pd.read_csv(out / "metrics.csv")["seed"].tolist() == [4]


def test_an_interrupted_folder_says_what_it_holds(tmp_path: Path, monkeypatch, capsys) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / "run.log").write_text("[...] an earlier run, killed\n")
    args = ["samples=30", f"hydra.run.dir={out}"]
    code, _, err = run_cli(args, tmp_path, monkeypatch, capsys)
    refused(code, err, "interrupted run (run.log; no metrics.csv", "NLGPC_OVERWRITE=1", "remove")
    monkeypatch.setenv(locks.OVERWRITE_ENV, "1")
    assert run_cli(args, tmp_path, monkeypatch, capsys)[0] == 0
    assert "earlier run" not in (out / "run.log").read_text()


@pytest.mark.slow
def test_a_sweep_of_another_config_into_finished_jobs_is_refused_unless_overwrite(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    sweep_dir = tmp_path / "sweep"
    first = ["-m", f"hydra.sweep.dir={sweep_dir}", "samples=30", "seed=0,1"]
    assert run_cli(first, tmp_path, monkeypatch, capsys)[0] == 0
    before = finished_jobs(sweep_dir)
    planned = (sweep_dir / ".sweep.json").read_bytes()
    other = ["-m", f"hydra.sweep.dir={sweep_dir}", "samples=30", "seed=5,6"]
    code, _, err = run_cli(other, tmp_path, monkeypatch, capsys)
    refused(
        code, err, "hydra.sweep.dir:", "job 0", "another config (and 1 more)", "NLGPC_OVERWRITE"
    )
    assert finished_jobs(sweep_dir) == before
    assert (sweep_dir / ".sweep.json").read_bytes() == planned  # the first sweep's job list
    monkeypatch.setenv(locks.OVERWRITE_ENV, "1")
    assert run_cli(other, tmp_path, monkeypatch, capsys)[0] == 0
    df = pd.read_csv(sweep_dir / "summary.csv")
    assert df["seed"].tolist() == [5, 6] and not df["reused"].any()


@pytest.mark.parametrize(
    "args",
    [
        pytest.param(["hydra.run.dir="], id="run-dir-empty"),
        pytest.param(["hydra.run.dir=null"], id="run-dir-null"),
        pytest.param(["hydra.run.dir=''"], id="run-dir-quoted-empty"),
        pytest.param(["~hydra.run.dir"], id="run-dir-deleted"),
        pytest.param(["-m", "seed=0,1", "hydra.sweep.dir="], id="sweep-dir-empty"),
        pytest.param(["-m", "seed=0,1", "hydra.sweep.dir=null"], id="sweep-dir-null"),
    ],
)
def test_an_empty_output_directory_is_refused(
    tmp_path: Path, args: list[str], monkeypatch, capsys
) -> None:
    code, _, err = run_cli(["samples=30", *args], tmp_path, monkeypatch, capsys)
    key = args[-1].lstrip("~").partition("=")[0]
    refused(code, err, f"{key}: is empty")
    assert tree(tmp_path) == set()


def test_a_job_of_another_sweeper_leaves_a_finished_job_of_another_config(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    """Behind a sweeper whose sweeps are not checked before the launch, the job itself
    leaves another config's finished job as it is (one line), unless the switch is set."""
    job = tmp_path / "0"
    job.mkdir()
    pd.DataFrame({"iae": [1.0], "status": ["ok"]}).to_csv(job / "metrics.csv", index=False)
    assert sweep.mark_complete(job, compose_config(["samples=30"]))
    before = finished_jobs(tmp_path)
    other = compose_config(["samples=40"])
    assert np.isnan(sweep.reuse(other, job))
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "another config" in err and "NLGPC_OVERWRITE=1" in err
    assert not sweep.mark_complete(job, other)  # nor is its marker replaced
    assert finished_jobs(tmp_path) == before
    monkeypatch.setenv(locks.OVERWRITE_ENV, "1")
    assert sweep.reuse(other, job) is None and not (job / MARKER).exists()
