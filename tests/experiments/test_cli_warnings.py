"""What a run says before it starts, how it labels a changed paper plant, and its sizes.

Warnings are one line each and the run goes on (:mod:`experiments.app.prerun`); the
memory estimate (:mod:`experiments.app.limits`) is checked against the peak that
``tracemalloc`` measures; a sweep's summary lists the jobs that never started.
"""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path

import pytest

from experiments.app.build import build, measure
from experiments.app.collect import NOT_STARTED, describe, summarize
from experiments.app.compose import compose_config
from experiments.app.limits import memory_estimate
from experiments.app.prerun import plant_label, plant_warnings
from experiments.app.run import console_line, run
from experiments.app.sweep import SWEEP_JOBS, write_job
from experiments.paper.registry import EXPERIMENTS


def warnings_of(overrides: list[str]) -> list[str]:
    cfg = compose_config(overrides)
    exp = build(cfg)
    return [*exp.warnings, *plant_warnings(cfg, exp)]


@pytest.mark.parametrize(
    ("overrides", "start"),
    [
        (
            ["plant.load_step=[500,0.2]"],
            "plant.load_step: starts at sample 500, but the run's last",
        ),
        (["plant=model4", "plant.drift=[300,400,2]"], "plant.drift: starts at sample 300"),
        (["plant=model4", "plant.drift=[100,400,2]"], "plant.drift: ramps until sample 400"),
        (["plant=cstr", "plant.Ti_step=[200,450]"], "plant.Ti_step: starts at sample 200"),
        (["plant.B=[[1,-1]]"], "plant.B: every B_j(1) = 0, a zero steady-state gain"),
        # Fi pinned: 480 K needs Fi = 9 798 kg/h, below the lower bound 10 000 kg/h
        (["plant=cstr", "setpoints=[480,473]"], "setpoints: 480 cannot be held in steady state"),
        (["plant=cstr", "setpoints=[599,473]"], "setpoints: 599 K lies above 478.2 K"),
        (["setpoints=[30,0]"], "setpoints: 30 cannot be held in steady state"),  # |y_ss| <= 25.1
    ],
)
def test_a_setting_that_cannot_act_is_warned_about(overrides: list[str], start: str) -> None:
    w = warnings_of(overrides)
    assert any(m.startswith(start) for m in w), w
    assert all("\n" not in m for m in w)


def test_the_cstr_warning_names_the_feed_the_setpoint_needs() -> None:
    (msg,) = [m for m in warnings_of(["plant=cstr", "setpoints=[480,473]"]) if "held" in m]
    assert "(holding 480 K needs Fi = 9,798 kg/h)" in msg
    assert "plant.u_bounds [10000, 50000]" in msg


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_the_papers_runs_get_no_warning(name: str) -> None:
    """No false alarm: every setpoint of the paper's runs is reachable, every event inside,
    and the paper's plants are labelled as the paper's."""
    assert warnings_of([f"experiment={name}"]) == []
    pc = compose_config([f"experiment={name}"]).plant
    assert plant_label(pc) == pc.name


def test_reachable_setpoints_and_events_inside_the_run_are_not_warned_about() -> None:
    assert warnings_of(["setpoints=[25,0]"]) == []  # within model 1's [-25.08, 25.08]
    assert warnings_of(["plant.load_step=[150,0.2]"]) == []
    assert warnings_of(["plant=cstr", "plant.Ti_step=[100,450]"]) == []


@pytest.mark.parametrize(
    ("overrides", "label"),
    [
        ([], "model1"),
        (["plant.A=[1,-2.5,1.5]"], "model1 (modified: A)"),
        (["plant=model4", "plant.B_bl=[0.02,0.003]"], "model4 (modified: B_bl)"),
        (["plant=model2", "plant.B=[[0.5,0.1],[0.1]]"], "model2 (modified: B)"),
        (["plant=model2", "plant.d=1"], "model2 (modified: d)"),
        (["plant=model4", "plant.bilinear_lag=1"], "model4 (modified: bilinear_lag)"),
        (["plant=model2", "plant.noise_var=1e-4"], "model2"),  # noise is not the model (A1)
        (["plant=custom", "plant.A=[1,-0.5]", "plant.B=[[1]]"], "custom"),
        (["plant=cstr"], "cstr"),
        (["plant=cstr", "plant.Ti=450"], "cstr (modified: Ti)"),
    ],
)
def test_a_changed_paper_plant_is_labelled_as_changed(overrides: list[str], label: str) -> None:
    cfg = compose_config(overrides)
    assert plant_label(cfg.plant) == label
    assert build(cfg).labels["plant"] == label


def test_the_metrics_and_the_console_carry_the_label(tmp_path: Path) -> None:
    cfg = compose_config(["plant.A=[1,-0.7771]", "samples=30"])
    row = run(cfg, tmp_path)
    assert row["plant"] == "model1 (modified: A)"
    assert "model1 (modified: A)" in (tmp_path / "metrics.csv").read_text()
    assert console_line(row).startswith("run: model1 (modified: A) / nlgpc / seed 0:")


def test_the_console_never_says_ok_beside_a_failed_status() -> None:
    cfg = compose_config(["plant=model3", "controller.Nu=2"])
    exp = build(cfg)
    row = measure(exp, exp.run())
    assert row["status"] == "offset"
    line = console_line(row)
    assert " ok" not in line and "(ok" not in line, line
    assert "(limit " in line and line.endswith("status offset")


# --- the memory estimate --------------------------------------------------------------------


# The runs are as short as the property allows (tracemalloc makes each ~4 times dearer): the
# N2 × N2 terms do not grow with samples, so 30 samples hold the same matrices as 50; the
# per-sample case is long enough (1 000 samples) for its records and the CSV writer's cells
# to set the peak, which keeps the estimate within 10 times the peak (about 7.5 here).
@pytest.mark.parametrize(
    "overrides",
    [
        ["samples=30", "controller.N2=300"],
        ["samples=30", "controller=gpc", "controller.orders=plant", "controller.N2=300"],
        ["samples=50", "controller.N2=150", "n_seeds=4"],
        ["samples=1000"],
        ["samples=60", "plant=cstr", "controller.N2=200"],
    ],
)
def test_the_memory_estimate_is_above_the_measured_peak(tmp_path: Path, overrides) -> None:  # type: ignore[no-untyped-def]
    cfg = compose_config(overrides)
    tracemalloc.start()
    try:
        run(cfg, tmp_path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    est = memory_estimate(cfg).total
    assert peak <= est <= 10 * peak, (peak, est)


def test_the_horizon_term_grows_as_n2_squared() -> None:
    small = memory_estimate(compose_config(["controller.N2=1000"])).horizon
    big = memory_estimate(compose_config(["controller.N2=2000"])).horizon
    assert big == pytest.approx(4 * small)
    assert memory_estimate(compose_config(["controller.N2=100000"])).dominant_key() == (
        "controller.N2"
    )
    assert memory_estimate(compose_config(["samples=10000000"])).dominant_key() == "samples"


# --- jobs that never started ----------------------------------------------------------------


def test_the_summary_lists_jobs_that_never_started(tmp_path: Path) -> None:
    jobs = [["seed=0"], ["seed=1"], ["seed=2"]]
    record = [{"num": i, "overrides": o} for i, o in enumerate(jobs)]
    (tmp_path / SWEEP_JOBS).write_text(json.dumps(record))
    write_job(tmp_path / "1", 1, ["seed=1"])  # started, never finished
    df = summarize(tmp_path)
    assert list(df["seed"]) == [0, 1, 2]
    assert list(df["status"]) == [NOT_STARTED, "incomplete", NOT_STARTED]
    assert list(df["job_dir"].fillna("")) == ["", "1", ""]
    assert describe(df) == "3 rows from 3 jobs (0 reused, 1 incomplete, 2 not started)"
