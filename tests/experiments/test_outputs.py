"""What a user of the CLI sees: output directories, files, logs, statuses, refusals, Ctrl-C.

Each test is a defect a user met on the command line (one directory shared by two
runs, private file modes, empty logs, a raw traceback on Ctrl-C, a sweep stopped
by one bad job, "ok" printed for a loop that never moved, ...).
"""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from experiments.app.build import ConfigError, build, run_config
from experiments.app.compose import compose_config
from experiments.app.io import write_csv, write_text
from tests.helpers import cli_in_process

ROOT = Path(__file__).resolve().parents[2]


def cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    """The CLI in this process (its entry point, a new interpreter adds nothing here)."""
    return cli_in_process(*args, cwd=cwd)


def cli_process(
    *args: str, cwd: Path = ROOT, timeout: float = 120
) -> subprocess.CompletedProcess[str]:
    """The CLI as a process of its own (a sweep's workers and exit hooks)."""
    return subprocess.run(
        [sys.executable, "-m", "experiments.run", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _default_sigint() -> None:
    # a shell without job control starts background commands with SIGINT ignored, and a child
    # inherits that; restore the default so that Python turns SIGINT into KeyboardInterrupt
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(*args: str, cwd: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "experiments.run", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
    )


def run_dirs(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.glob("outputs/*/*/metrics.csv"))


# --- 1. every run its own directory ----------------------------------------------------------


@pytest.mark.slow
def test_four_concurrent_runs_leave_four_complete_directories(tmp_path: Path) -> None:
    procs = [start("plant=model1", "seed=1", "samples=60", cwd=tmp_path) for _ in range(4)]
    for p in procs:
        assert p.wait(timeout=120) == 0, p.stderr.read() if p.stderr else ""
    dirs = run_dirs(tmp_path)
    assert len(dirs) == 4
    for d in dirs:
        assert {"metrics.csv", "trajectory.csv", "config.yaml", "run.log"} <= {
            f.name for f in d.iterdir()
        }


@pytest.mark.slow
def test_two_concurrent_sweeps_get_two_sweep_directories(tmp_path: Path) -> None:
    procs = [start("-m", "seed=0,1", "samples=30", cwd=tmp_path) for _ in range(2)]
    for p in procs:
        assert p.wait(timeout=120) == 0
    sweeps = sorted((tmp_path / "multirun").iterdir())
    assert len(sweeps) == 2
    for s in sweeps:
        assert sorted(p.parent.name for p in s.glob("*/metrics.csv")) == ["0", "1"]


def test_a_directory_holding_results_is_never_written_into(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert cli("samples=30", f"hydra.run.dir={out}").returncode == 0
    files = lambda: {f.name: f.read_bytes() for f in out.iterdir() if f.name != ".nlgpc.lock"}  # noqa: E731
    before = files()
    proc = cli("samples=40", "seed=3", f"hydra.run.dir={out}")
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: hydra.run.dir:") and "already holds" in proc.stderr
    assert "NLGPC_OVERWRITE=1" in proc.stderr
    assert files() == before  # run.log included; the lock file names its last holder


# --- 2. the usual file mode -------------------------------------------------------------------


def test_written_files_honour_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        import importlib

        import experiments.app.io as io

        importlib.reload(io)  # FILE_MODE is read at import
        io.write_text("x", tmp_path / "a.txt")
        io.write_csv(pd.DataFrame({"a": [1]}), tmp_path / "b.csv")
    finally:
        os.umask(old)
        importlib.reload(io)
    for name in ("a.txt", "b.csv"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644


def test_cli_files_are_readable_by_others(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert cli("samples=30", f"hydra.run.dir={out}").returncode == 0
    for f in out.iterdir():
        assert stat.S_IMODE(f.stat().st_mode) & 0o044 == 0o044, f.name


def test_committed_outputs_are_readable_by_others() -> None:
    for f in [
        ROOT / "REPORT.md",
        *(ROOT / "results").rglob("*.csv"),
        *(ROOT / "figures").iterdir(),
    ]:
        assert stat.S_IMODE(f.stat().st_mode) & 0o044 == 0o044, f


# --- 3. refused runs leave nothing; the log holds the console -------------------------------


# refusals: tests/experiments/test_cli_inputs.py holds the table of bad inputs (one a row)


def test_run_log_holds_the_console_and_the_last_line_names_the_directory(tmp_path: Path) -> None:
    proc = cli("plant=model3", "controller.Nu=2", "samples=100", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    (d,) = run_dirs(tmp_path)
    lines = proc.stdout.strip().splitlines()
    assert lines[-1] == f"output: {d.resolve()}"
    log = (d / "run.log").read_text().strip().splitlines()
    assert len(log) == len(lines)
    for console, logged in zip(lines, log, strict=True):
        assert logged.endswith(console)


# --- 4. Ctrl-C --------------------------------------------------------------------------------


@pytest.mark.slow
def test_ctrl_c_stops_with_one_line_and_status_130(tmp_path: Path) -> None:
    out = tmp_path / "run"
    # a minute of simulation; Ctrl-C once the output directory exists (Hydra made it, the
    # simulation is under way or about to be)
    p = start("samples=400000", "max_trajectory_mb=1000", f"hydra.run.dir={out}", cwd=tmp_path)
    deadline = time.monotonic() + 60
    while not out.exists() and time.monotonic() < deadline and p.poll() is None:
        time.sleep(0.05)
    time.sleep(1.0)
    assert p.poll() is None, "the run ended before Ctrl-C"
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130
    assert "Traceback" not in err
    assert err.strip().count("\n") == 0 and "interrupted" in err
    assert not (out / "metrics.csv").exists()
    assert not list(out.glob(".*.tmp"))


# --- 5. a trajectory size limit ---------------------------------------------------------------


def test_huge_runs_are_refused_before_allocating() -> None:
    with pytest.raises(ConfigError, match=r"^samples: 100000000 samples .* max_trajectory_mb"):
        build(compose_config(["samples=100000000"]))
    # the limit is a documented config key
    build(compose_config(["samples=100000", "max_trajectory_mb=1000"]))


# --- 6. one bad job does not stop a sweep -----------------------------------------------------


@pytest.mark.slow
def test_a_bad_job_is_reported_at_the_end_and_the_others_run(tmp_path: Path) -> None:
    proc = cli_process("-m", "controller.N2=3,-1,4", "samples=40", f"hydra.sweep.dir={tmp_path}")
    assert proc.returncode == 2
    assert sorted(p.parent.name for p in tmp_path.glob("*/metrics.csv")) == ["0", "2"]
    assert (tmp_path / "1" / "error.txt").read_text().startswith("error: controller.N2:")
    assert "1 job(s) of the sweep failed" in proc.stderr
    assert "job 1: error: controller.N2: must be >= 1, got -1" in proc.stderr
    assert "Traceback" not in proc.stderr


# --- 7. an honest status ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "status"),
    [
        ([], "ok"),
        (["experiment=fig4"], "unstable"),
        (["estimator.dead_zone=1000"], "frozen"),  # 0 updates, every one in the dead zone
        (["plant=model3", "controller.Nu=2"], "offset"),  # no longer frozen (method §6.1)
        (["setpoints=[500,0]"], "offset"),  # the input saturates far below 500
        # no steady window but the last segment's (N2 = 100 > the period 50, as N2 = 500
        # once was: a segment needs N2 + 20 samples, and N2 = 100 costs a fifth of 500)
        (["controller.N2=100"], "unsettled"),
        (["controller=gpc", "controller.lam=0.1", "estimator=fixed"], "ok"),
        (["estimator=fixed", "controller.lam=10"], "offset"),  # NLGPC's λ bias (method §6)
    ],
)
def test_status_says_what_is_wrong(overrides: list[str], status: str) -> None:
    _, row = run_config(compose_config(overrides))
    assert row["status"] == status, row


def test_suspicious_tunings_are_warned_about_before_running() -> None:
    w = build(compose_config(["plant=model1", "controller.N1=1", "plant.d=1"])).warnings
    assert any(m.startswith("controller.N1 = 1 < d + 1 = 2") for m in w)
    w = build(compose_config(["controller.N2=45"])).warnings
    assert any(m.startswith("controller.N2 = 45 with period = 50") for m in w)
    w = build(compose_config(["setpoints=[500,0]"])).warnings
    assert any(m.startswith("setpoints: [500.0] lie outside") for m in w)
    assert build(compose_config()).warnings == []


def test_console_line_carries_the_status(tmp_path: Path) -> None:
    proc = cli("setpoints=[500,0]", "samples=100", f"hydra.run.dir={tmp_path / 'r'}")
    assert proc.returncode == 0
    assert "warning: setpoints: [500.0]" in proc.stdout
    assert "status offset" in proc.stdout
    assert pd.read_csv(tmp_path / "r" / "metrics.csv")["status"].iloc[0] == "offset"


# --- 10. a preset's name follows what ran ------------------------------------------------------


def test_a_preset_refuses_a_contradicting_group() -> None:
    with pytest.raises(ConfigError, match=r"^plant: experiment=fig3 fixes plant=model2"):
        build(compose_config(["experiment=fig3", "plant=model1"]))
    with pytest.raises(ConfigError, match=r"^controller: experiment=fig3 fixes controller=nlgpc"):
        build(compose_config(["experiment=fig3", "controller=gpc"]))
    assert build(compose_config(["experiment=fig3", "controller.lam=0.1"])).name == "fig3"


def test_kind_is_fixed_by_the_option() -> None:
    with pytest.raises(ConfigError, match=r"^controller.kind: is set by the option"):
        build(compose_config(["controller.kind=gpc"]))


def test_an_unstable_output_filter_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"^controller.P: must be stable"):
        build(compose_config(["controller.P=[1,-2]"]))


# --- 11. units of the trajectory --------------------------------------------------------------


def test_cstr_trajectory_is_in_plant_units_or_named_dev(tmp_path: Path) -> None:
    out = tmp_path / "r"
    assert cli("experiment=fig8", "samples=60", f"hydra.run.dir={out}").returncode == 0
    df = pd.read_csv(out / "trajectory.csv")
    assert "x" not in df.columns and "x_dev" in df.columns
    # predictions of To in K, next to the measured To in K (not deviations around 0)
    assert (df["yhat_2"].iloc[20:] - df["y"].iloc[20:]).abs().median() < 1.0
    assert df["yhat_2"].iloc[20:].between(450, 490).all()
    assert df["y"].between(450, 490).all() and df["u"].between(1e4, 5e4).all()


def test_hammerstein_trajectory_keeps_its_names(tmp_path: Path) -> None:
    out = tmp_path / "r"
    assert cli("samples=30", f"hydra.run.dir={out}").returncode == 0
    assert {"x", "yhat_2", "yhat_3"} <= set(pd.read_csv(out / "trajectory.csv").columns)


# --- 12. one-line errors ----------------------------------------------------------------------


def test_cstr_feed_temperature_above_the_setpoint_names_ti() -> None:
    with pytest.raises(ConfigError, match=r"^plant.Ti: must be below the first setpoint 473 K"):
        build(compose_config(["plant=cstr", "plant.Ti=1e6"]))


def test_overflowing_coefficients_are_refused_without_a_warning() -> None:
    with pytest.raises(ConfigError, match=r"^plant.A: coefficients must be at most"):
        build(compose_config(["plant.A=[1,1e308]"]))


def test_figures_from_a_run_directory_is_a_one_line_error(tmp_path: Path) -> None:
    write_csv(pd.DataFrame({"name": ["run"]}), tmp_path / "metrics.csv")
    write_text("", tmp_path / "config.yaml")
    proc = subprocess.run(
        [sys.executable, "-m", "experiments.paper.figures", "--results", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: --results:") and proc.stderr.count("\n") == 1
