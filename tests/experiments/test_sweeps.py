"""Sweeps: launchers, summary.csv at the sweep's root, resume, the cluster config."""

from __future__ import annotations

import io
import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from experiments.app import collect, resume, sweep
from experiments.app.build import run_config
from experiments.app.compose import compose_config
from experiments.app.progress import mode, progress
from tests.helpers import cli_in_process

ROOT = Path(__file__).resolve().parents[2]
GRID = ["samples=30", "controller.lam=1e-4,1e-2", "seed=0,1"]


def multirun(sweep_dir: Path, *args: str, timeout: float = 180) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "experiments.run", "-m", f"hydra.sweep.dir={sweep_dir}", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def multirun_here(sweep_dir: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """:func:`multirun` in this process (Hydra's basic launcher runs its jobs in-process too):
    for sweeps that need no interpreter of their own (no kill, no launcher subprocess)."""
    return cli_in_process("-m", f"hydra.sweep.dir={sweep_dir}", *args, cwd=ROOT)


def expected_iae(overrides: list[str]) -> float:
    """The job's IAE computed in this process, independently of the launcher."""
    _, row = run_config(compose_config(overrides))
    return float(row["iae"])


def check_summary(sweep_dir: Path, n_jobs: int) -> pd.DataFrame:
    df = pd.read_csv(sweep_dir / "summary.csv")
    assert len(df) == n_jobs
    assert list(df.columns[:3]) == ["samples", "controller.lam", "seed"]
    assert list(df.columns[-3:]) == ["status", "reused", "job_dir"]
    for _, row in df.iterrows():
        job = pd.read_csv(sweep_dir / str(row["job_dir"]) / "metrics.csv")
        assert row["status"] == (job["status"].iloc[0] if "status" in job else "complete")
        assert job["iae"].iloc[0] == row["iae"]
        assert job["seed"].iloc[0] == row["seed"]
        cfg = yaml.safe_load((sweep_dir / str(row["job_dir"]) / "config.yaml").read_text())
        assert cfg["controller"]["lam"] == row["controller.lam"]
        keys = ("samples", "controller.lam", "seed")
        want = expected_iae([f"{k}={row[k]}" for k in keys])
        assert row["iae"] == pytest.approx(want, rel=1e-9)
    return df


# --- launchers, end to end -------------------------------------------------------------------


@pytest.mark.slow
def test_joblib_sweep_writes_one_summary(tmp_path: Path) -> None:
    out = multirun(tmp_path, "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", *GRID)
    assert out.returncode == 0, out.stderr
    df = check_summary(tmp_path, 4)
    assert sorted(zip(df["controller.lam"], df["seed"], strict=True)) == [
        (1e-4, 0),
        (1e-4, 1),
        (1e-2, 0),
        (1e-2, 1),
    ]
    assert not df["reused"].any()
    assert "Joblib.Parallel(n_jobs=2" in out.stdout + out.stderr
    # each job's console line names its overrides
    assert "job 3 [samples=30 controller.lam=0.01 seed=1]: done" in out.stdout


@pytest.mark.slow
def test_submitit_local_sweep_writes_one_summary(tmp_path: Path) -> None:
    out = multirun(
        tmp_path, "hydra/launcher=submitit_local", "samples=30", "controller.lam=1e-4,1e-2"
    )
    assert out.returncode == 0, out.stderr
    df = pd.read_csv(tmp_path / "summary.csv")
    assert list(df["controller.lam"]) == [1e-4, 1e-2]
    assert not df["status"].isin(["incomplete", "failed"]).any()
    assert list(df["job_dir"].astype(str)) == ["0", "1"]  # .submitit/ is not a job
    assert (tmp_path / ".submitit").is_dir()  # the jobs ran as submitit subprocesses
    for _, row in df.iterrows():
        want = expected_iae(["samples=30", f"controller.lam={row['controller.lam']}"])
        assert row["iae"] == pytest.approx(want, rel=1e-9)


# --- resume ----------------------------------------------------------------------------------


def _snapshot(job_dir: Path) -> dict[str, tuple[int, bytes]]:
    return {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in sweep.output_files(job_dir)}


@pytest.mark.slow
def test_interrupted_sweep_resumes_and_leaves_finished_jobs_untouched(tmp_path: Path) -> None:
    # without .hydra/ (the job record of the callback is enough); job 2 is refused
    args = ["hydra.output_subdir=null", "samples=30"]
    out = multirun_here(tmp_path, *args, "plant.noise_var=1e-3,1e-4,-1,2e-4")
    assert out.returncode == 2
    assert not (tmp_path / "0" / ".hydra").exists()
    assert sweep.is_complete(tmp_path / "0") and sweep.is_complete(tmp_path / "1")
    assert not (tmp_path / "2" / sweep.MARKER).exists()
    shutil.rmtree(tmp_path / "3", ignore_errors=True)  # the sweep was killed before job 3
    partial = collect.summarize(tmp_path)  # what `python -m experiments.app.collect` shows
    assert len(partial) == 4  # job 3 from the sweep's job list (.sweep.json)
    assert partial["status"].iloc[3] == collect.NOT_STARTED and partial["job_dir"].iloc[3] == ""
    assert partial["status"].iloc[2] in ("incomplete", "failed")
    assert not partial["status"].iloc[:2].isin(["incomplete", "failed"]).any()
    assert np.isnan(partial["iae"].iloc[2])
    # job 1's trajectory cut short after its marker was written (a half-written file)
    traj = tmp_path / "1" / "trajectory.csv"
    traj.write_bytes(traj.read_bytes()[:100])
    before = _snapshot(tmp_path / "0")

    # the same sweep with the value fixed: job 0 is reused untouched, job 1 (half-written)
    # and job 2 (changed) are redone, job 3 runs
    out = multirun_here(tmp_path, *args, "plant.noise_var=1e-3,1e-4,0,2e-4")
    assert out.returncode == 0, out.stderr
    assert _snapshot(tmp_path / "0") == before
    assert len(traj.read_bytes()) > 100
    df = pd.read_csv(tmp_path / "summary.csv")
    assert list(df["reused"]) == [True, False, False, False]
    assert not df["status"].isin(["incomplete", "failed"]).any()
    assert list(df["plant.noise_var"]) == [1e-3, 1e-4, 0, 2e-4]
    for _, row in df.iterrows():
        want = expected_iae(["samples=30", f"plant.noise_var={row['plant.noise_var']}"])
        assert row["iae"] == pytest.approx(want, rel=1e-9)
    # hydra.* overrides are not the job's: neither in its label nor in the summary
    assert "job 0 [samples=30 plant.noise_var=0.001]: reused" in out.stdout
    assert "job 1 [samples=30 plant.noise_var=0.0001]: done" in out.stdout
    assert "hydra.output_subdir" not in df.columns
    # the complete job was filtered out before the launch, the other three launched
    assert "resume: 1 of 4 jobs complete, not launched; launching 3" in out.stdout

    # run again on the complete sweep: no job is handed to the launcher at all
    out = multirun_here(tmp_path, *args, "plant.noise_var=1e-3,1e-4,0,2e-4")
    assert out.returncode == 0, out.stderr
    assert "resume: 4 of 4 jobs complete, not launched; launching 0" in out.stdout
    assert "Launching" not in out.stdout + out.stderr  # Hydra's basic launcher's line
    assert list(pd.read_csv(tmp_path / "summary.csv")["reused"]) == [True] * 4


def test_a_resumed_sweep_composes_each_finished_job_once(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Hydra's check before the launch, the refusal of another config's jobs and the
    launcher's filter look at the same finished jobs: each is composed once in all."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl

    composed: list[str] = []
    load = ConfigLoaderImpl.load_sweep_config

    def counted(self, master_config, sweep_overrides):  # type: ignore[no-untyped-def]
        composed.append(" ".join(sweep_overrides))
        return load(self, master_config, sweep_overrides)

    monkeypatch.setattr(ConfigLoaderImpl, "load_sweep_config", counted)
    args = ["hydra.output_subdir=null", "samples=20", "plant.noise_var=1e-3,1e-4"]
    assert multirun_here(tmp_path, *args).returncode == 0
    assert len(composed) == 4  # Hydra's check and the launcher, for each of the 2 jobs
    composed.clear()
    out = multirun_here(tmp_path, *args)
    assert out.returncode == 0 and "resume: 2 of 2 jobs complete" in out.stdout
    assert sorted(composed) == [
        "samples=20 plant.noise_var=0.0001",
        "samples=20 plant.noise_var=0.001",
    ]
    assert resume._composed[1] == {}  # each taken out by its last check: nothing kept


@pytest.mark.slow
def test_a_single_run_writes_no_sweep_files(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "experiments.run", "samples=20", f"hydra.run.dir={tmp_path}"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "metrics.csv").is_file()
    for name in (sweep.MARKER, sweep.JOB, sweep.REUSED):
        assert not (tmp_path / name).exists()


# --- the sweep module, in-process ------------------------------------------------------------


def _fake_job(
    job_dir: Path, overrides: list[str], metrics: pd.DataFrame, cfg_over=(), hydra_dir=False
) -> None:
    """A job directory as a sweep leaves it: the callback's record, or Hydra's .hydra/."""
    num = int(job_dir.name) if job_dir.name.isdigit() else 0
    if hydra_dir:
        (job_dir / ".hydra").mkdir(parents=True)
        (job_dir / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
        hydra_yaml = yaml.safe_dump({"hydra": {"job": {"num": num}}})
        (job_dir / ".hydra" / "hydra.yaml").write_text(hydra_yaml)
    else:
        job_dir.mkdir(parents=True)
        sweep.write_job(job_dir, num, overrides)
    metrics.to_csv(job_dir / "metrics.csv", index=False)
    (job_dir / "trajectory.csv").write_text("t,y\n0,1\n")
    sweep.mark_complete(job_dir, compose_config([*overrides, *cfg_over]))


def test_config_hash_follows_the_resolved_config() -> None:
    a = sweep.config_hash(compose_config(["seed=1"]))
    assert a == sweep.config_hash(compose_config(["seed=1"]))
    assert a != sweep.config_hash(compose_config(["seed=2"]))
    assert len(a) == 64


def test_marker_checks_every_output(tmp_path: Path) -> None:
    cfg = compose_config(["seed=4"])
    job = tmp_path / "0"
    _fake_job(job, ["seed=4"], pd.DataFrame({"seed": [4], "iae": [1.5]}))
    assert sweep.is_complete(job, sweep.config_hash(cfg))
    assert not sweep.is_complete(job, sweep.config_hash(compose_config(["seed=5"])))
    assert sweep.reuse(cfg, job) == 1.5 and sweep.was_reused(job)
    (job / "trajectory.csv").write_text("t,y\n0,2\n")  # edited after completion
    assert not sweep.is_complete(job)
    assert sweep.reuse(cfg, job) is None  # redone: the stale marker and flag are gone
    assert not (job / sweep.MARKER).exists() and not sweep.was_reused(job)
    (job / sweep.MARKER).write_text('{"config_sha256": "x", "fil')  # half-written marker
    assert not sweep.is_complete(job)


def test_failed_runs_get_no_marker(tmp_path: Path) -> None:
    job = tmp_path / "0"
    _fake_job(job, [], pd.DataFrame({"iae": [np.nan], "status": ["failed"]}))
    assert not (job / sweep.MARKER).exists()
    df = collect.summarize(tmp_path)
    assert list(df["status"]) == ["failed"]  # passed through, and redone on resume
    empty = tmp_path / "1"
    _fake_job(empty, [], pd.DataFrame({"iae": [2.0]}))
    (empty / "metrics.csv").unlink()
    assert not sweep.mark_complete(empty, compose_config())


def test_summary_has_one_row_per_seed_and_names_overrides_as_typed(tmp_path: Path) -> None:
    seeds = pd.DataFrame(
        {"name": "run", "seed": [7, 8, 9], "controller": "gpc", "iae": [1.0, 2.0, 3.0]}
    )
    _fake_job(tmp_path / "0", ["controller=gpc", "controller.lam=0.1", "seed=7"], seeds)
    _fake_job(
        tmp_path / "1",
        ["controller=gpc", "controller.lam=1", "seed=7", "+plant.A=[1,-0.5]"],
        seeds.assign(iae=[4.0, 5.0, 6.0]),
    )
    df = collect.summarize(tmp_path)
    assert list(df.columns) == [
        "controller",
        "controller.lam",
        "seed",
        "plant.A",
        "name",
        "metrics.seed",
        "iae",
        "status",
        "reused",
        "job_dir",
    ]
    assert len(df) == 6
    assert list(df["metrics.seed"]) == [7, 8, 9, 7, 8, 9]  # the seeds each job ran
    assert list(df["controller.lam"]) == [0.1, 0.1, 0.1, 1, 1, 1]
    assert df["plant.A"].iloc[3] == "[1,-0.5]"
    assert list(df["job_dir"]) == ["0"] * 3 + ["1"] * 3
    assert collect.describe(df) == "6 rows from 2 jobs (0 reused, 0 incomplete)"


def test_jobs_come_in_job_order_from_either_record(tmp_path: Path) -> None:
    for n in (10, 2, 1):
        _fake_job(
            tmp_path / str(n), [f"seed={n}"], pd.DataFrame({"iae": [float(n)]}), hydra_dir=n == 2
        )
    assert list(collect.summarize(tmp_path)["seed"]) == [1, 2, 10]


def test_a_refused_job_is_failed_with_its_reason(tmp_path: Path) -> None:
    _fake_job(tmp_path / "0", ["seed=1"], pd.DataFrame({"iae": [1.0]}))
    bad = tmp_path / "1"
    bad.mkdir()
    sweep.write_job(bad, 1, ["seed=-1"])
    (bad / sweep.ERROR).write_text("error: seed: must be >= 0, got -1\n")
    df = collect.summarize(tmp_path)
    assert list(df["status"]) == ["complete", "failed"]
    assert df["error"].iloc[1] == "error: seed: must be >= 0, got -1"
    assert sweep.reuse(compose_config(["seed=1"]), bad) is None
    assert not (bad / sweep.ERROR).exists()  # a job run again starts from a clean slate


def test_collect_cli(tmp_path: Path) -> None:
    _fake_job(tmp_path / "0", ["seed=3"], pd.DataFrame({"iae": [1.0]}))
    assert collect.main([str(tmp_path)]) == 0
    assert pd.read_csv(tmp_path / "summary.csv")["seed"].tolist() == [3]
    out = subprocess.run(
        [sys.executable, "-m", "experiments.app.collect", str(tmp_path / "nothing")],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
    assert out.stderr.strip() == f"error: sweep_dir: no directory {tmp_path / 'nothing'}"


# --- the cluster config ----------------------------------------------------------------------


def test_slurm_config_renders_the_sbatch_script(tmp_path: Path, monkeypatch) -> None:
    """configs/hydra/launcher/submitit_slurm_nlgpc.yaml → the sbatch lines submitit writes."""
    import submitit
    from hydra import compose
    from hydra_plugins.hydra_submitit_launcher.config import BaseQueueConf
    from omegaconf import OmegaConf
    from submitit.slurm import slurm

    fake = tmp_path / "bin"
    fake.mkdir()
    (fake / "srun").write_text("#!/bin/sh\nexit 0\n")
    (fake / "srun").chmod(stat.S_IRWXU)
    monkeypatch.setenv("PATH", f"{fake}{os.pathsep}{os.environ['PATH']}")
    from experiments.app.compose import hydra_compose

    hydra_compose()  # initialises Hydra on configs/ (compose_config's fast path does not)
    cfg = compose(
        config_name="config",
        overrides=["hydra/launcher=submitit_slurm_nlgpc", "hydra.launcher.partition=cpu"],
        return_hydra_config=True,
    )
    params = OmegaConf.to_container(cfg.hydra.launcher)
    assert isinstance(params, dict)
    assert params["_target_"].endswith("SlurmLauncher")
    # the launcher's own translation (hydra_submitit_launcher.submitit_launcher.launch)
    base = set(OmegaConf.structured(BaseQueueConf).keys())
    folder = str(tmp_path / ".submitit" / "%j")
    ex = submitit.AutoExecutor(
        cluster="slurm", folder=folder, slurm_max_num_timeout=params["max_num_timeout"]
    )
    skip = {"_target_", "submitit_folder", "max_num_timeout", "name"}
    ex.update_parameters(
        name="run",
        **{k if k in base else f"slurm_{k}": v for k, v in params.items() if k not in skip},
    )
    text = slurm._make_sbatch_string(
        command="python -m submitit", folder=folder, map_count=100, **ex._executor.parameters
    )
    for line in [
        "#SBATCH --partition=cpu",
        "#SBATCH --cpus-per-task=1",
        "#SBATCH --time=20",
        "#SBATCH --array=0-99%64",
        "#SBATCH --mem=2GB",
        "export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1",
    ]:
        assert line in text, line


# --- packaging -------------------------------------------------------------------------------


def test_no_top_level_experiments_package_is_installed(tmp_path: Path) -> None:
    """`experiments` is found from the checkout only; installed, the app is nlgpc_experiments."""
    code = "import importlib.util as u; print(u.find_spec('experiments'), u.find_spec('nlgpc'))"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # tests/conftest.py sets it
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    found_experiments, found_nlgpc = out.stdout.split(" ", 1)
    assert found_experiments == "None"
    assert "nlgpc" in found_nlgpc


@pytest.mark.slow
def test_console_entry_point_runs_from_anywhere(tmp_path: Path) -> None:
    """nlgpc-run from another folder, its job in a submitit subprocess that imports the app."""
    exe = shutil.which("nlgpc-run", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.skip("nlgpc-run is not installed (pip install -e .)")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    args = ["-m", "hydra/launcher=submitit_local", f"hydra.sweep.dir={tmp_path / 's'}"]
    out = subprocess.run(
        [exe, *args, "samples=30", "seed=2"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    got = pd.read_csv(tmp_path / "s" / "summary.csv")
    assert got["iae"].iloc[0] == pytest.approx(expected_iae(["samples=30", "seed=2"]), rel=1e-9)
    marker = json.loads((tmp_path / "s" / "0" / sweep.MARKER).read_text())
    assert marker["config_sha256"] == sweep.config_hash(compose_config(["samples=30", "seed=2"]))


# --- progress --------------------------------------------------------------------------------


class _Stream(io.StringIO):
    def __init__(self, tty: bool) -> None:
        super().__init__()
        self.tty = tty

    def isatty(self) -> bool:
        return self.tty


def test_progress_logs_plain_lines_off_a_terminal(monkeypatch) -> None:
    monkeypatch.delenv("NLGPC_PROGRESS", raising=False)
    stream = _Stream(tty=False)
    assert list(progress(iter(range(25)), total=25, desc="runs", stream=stream)) == list(range(25))
    lines = stream.getvalue().splitlines()
    counts = [int(line.split(": ")[1].split("/")[0]) for line in lines]
    assert counts == [3, 5, 8, 10, 13, 15, 18, 20, 23, 25]
    assert lines[-1].startswith("runs: 25/25 (100%), ")


def test_progress_draws_a_bar_on_a_terminal_unless_ci(monkeypatch) -> None:
    monkeypatch.delenv("NLGPC_PROGRESS", raising=False)
    monkeypatch.delenv("CI", raising=False)
    tty = _Stream(tty=True)
    assert list(progress(range(5), desc="runs", stream=tty)) == list(range(5))
    assert tty.getvalue().startswith("\rruns:   0%|") and "0/5" in tty.getvalue()  # tqdm
    monkeypatch.setenv("CI", "true")
    assert mode(_Stream(tty=True)) == "log"
    monkeypatch.setenv("NLGPC_PROGRESS", "off")
    quiet = _Stream(tty=True)
    assert list(progress(range(3), stream=quiet)) == [0, 1, 2] and quiet.getvalue() == ""
