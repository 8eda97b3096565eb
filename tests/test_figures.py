"""The figures: drawn from stored CSVs, every file present and valid, byte-identical redraws."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from experiments import figures
from experiments.io import write_csv
from experiments.paper import EXPERIMENTS

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
EXPECTED_STEMS = {
    "fig1_nlgpc_model1",
    "fig2_gpc_model1",
    "fig3_nlgpc_model2",
    "fig4_gpc_model2",
    "fig5_nlgpc_model3",
    "fig6_gpc_model3",
    "fig7_nlgpc_model4",
    "fig8_nlgpc_cstr",
    "extra_model4_gpc",
    "extra_model2_gpc_lam1",
    "extra_model3_gpc_lam1",
}


def write_results(metrics: pd.DataFrame, trajectories: dict[str, pd.DataFrame], folder: Path):
    """Write a results folder the way ``experiments.reproduce`` does."""
    write_csv(metrics, folder / "metrics.csv")
    for name, df in trajectories.items():
        write_csv(df, folder / "trajectories" / f"{name}.csv")
    return folder


@pytest.fixture(scope="module")
def paper_results(tmp_path_factory) -> Path:
    """Every paper run, simulated now and written to a temporary results folder."""
    from experiments.reproduce import run_paper

    metrics, trajectories = run_paper()
    return write_results(metrics, trajectories, tmp_path_factory.mktemp("results"))


def synthetic_results(folder: Path, *, stop: int | None, plant: str = "model2") -> Path:
    """One hand-made run (``fig4``): 200 samples, or stopped at ``stop``."""
    n = 200 if stop is None else stop
    t = np.arange(n)
    w = np.where((t // 50) % 2 == 0, 1.0, 0.0) if plant != "cstr" else 473.0 - 10 * ((t // 50) % 2)
    df = pd.DataFrame({"t": t, "w": w, "y": w * (1 - np.exp(-t / 3)), "u": np.sin(t / 5)})
    if plant == "cstr":
        df["u"] = 1e4 + 5e3 * (t > 50)
    metrics = pd.DataFrame(
        [
            {
                "name": "fig4",
                "plant": plant,
                "controller": "gpc",
                "unstable": int(stop is not None),
                "unstable_at": -1 if stop is None else stop,
                "samples_run": n,
                "reason": "" if stop is None else "output 217.1 left the envelope [-100, 100]",
            }
        ]
    )
    return write_results(metrics, {"fig4": df}, folder)


@pytest.mark.slow
def test_draw_all_writes_every_figure(paper_results, tmp_path):
    paths = figures.draw_all(paper_results, tmp_path / "figures")
    expected = {f"{stem}.{ext}" for stem in EXPECTED_STEMS for ext in ("png", "pdf")}
    assert {p.name for p in paths} == expected
    assert {p.name for p in (tmp_path / "figures").iterdir()} == expected  # no temp files left
    for p in paths:
        data = p.read_bytes()
        if p.suffix == ".png":
            assert data.startswith(PNG_SIGNATURE), p
        else:
            assert data.startswith(b"%PDF-") and data.rstrip().endswith(b"%%EOF"), p
    assert plt.get_fignums() == []  # every figure closed


@pytest.mark.slow
def test_same_csv_gives_byte_identical_files(paper_results, tmp_path):
    a = figures.draw_all(paper_results, tmp_path / "a")
    b = figures.draw_all(paper_results, tmp_path / "b")
    for pa, pb in zip(a, b, strict=True):
        assert pa.name == pb.name
        assert pa.read_bytes() == pb.read_bytes(), f"{pa.name} differs between two draws"


@pytest.mark.slow
def test_paper_figures_mark_the_stopped_runs(paper_results):
    metrics = pd.read_csv(paper_results / "metrics.csv").set_index("name")
    for name in EXPERIMENTS:
        run = figures.load_run(name, paper_results)
        if metrics.loc[name, "unstable"]:
            assert run.stopped_at == metrics.loc[name, "unstable_at"]
            assert figures.stop_annotation(run).startswith(f"run stopped at t = {run.stopped_at}")
        else:
            assert run.stopped_at is None and figures.stop_annotation(run) is None


def test_one_function_per_figure_draws_from_the_csv(tmp_path):
    results = synthetic_results(tmp_path, stop=None)
    fig = figures.fig4(results)
    try:
        assert isinstance(fig, Figure)
        assert fig.get_suptitle() == f"Figure 4. {EXPERIMENTS['fig4'][1]}"
        ax_y, ax_u = fig.axes
        assert ax_u.get_xlabel() == "sample"
        assert "[–]" in ax_y.get_ylabel() and "[–]" in ax_u.get_ylabel()
        assert [t.get_text() for t in ax_y.texts] == []  # ran to the end: no stop mark
    finally:
        plt.close(fig)
    for name in EXPERIMENTS:
        assert callable(getattr(figures, name))


@pytest.mark.parametrize("stop", [37, 170, 0])
def test_a_stopped_run_is_marked_and_keeps_the_full_axis(tmp_path, stop):
    results = synthetic_results(tmp_path, stop=stop)
    run = figures.load_run("fig4", results)
    note = figures.stop_annotation(run)
    assert note == f"run stopped at t = {stop}: output 217.1 left the envelope [-100, 100]"
    fig = figures.draw(run)
    try:
        ax_y, ax_u = fig.axes
        assert note in [t.get_text() for t in ax_y.texts]
        assert ax_u.get_xlim() == (0.0, 200.0)
        for ax in (ax_y, ax_u):  # a vertical line at the stop
            assert any(np.allclose(line.get_xdata(), stop) for line in ax.get_lines())
        paths = figures.save(fig, "stopped", tmp_path / "figures")
        assert [p.name for p in paths] == ["stopped.png", "stopped.pdf"]
    finally:
        plt.close(fig)


def test_truncated_csv_without_unstable_flag_is_still_marked(tmp_path):
    results = synthetic_results(tmp_path, stop=None)
    df = pd.read_csv(results / "trajectories" / "fig4.csv").iloc[:60]
    write_csv(df, results / "trajectories" / "fig4.csv")
    run = figures.load_run("fig4", results)
    assert run.stopped_at == 60
    assert figures.stop_annotation(run) == "run stopped at t = 60"


def test_cstr_figure_has_units_and_the_feed_bounds(tmp_path):
    results = synthetic_results(tmp_path, stop=None, plant="cstr")
    fig = figures.draw(figures.load_run("fig4", results))
    try:
        ax_y, ax_u = fig.axes
        assert ax_y.get_ylabel().endswith("[K]")
        assert ax_u.get_ylabel().endswith("[kg/h]")
        horizontal = {
            float(line.get_ydata()[0])
            for line in ax_u.get_lines()
            if len(set(line.get_ydata())) == 1
        }
        assert {1e4, 5e4} <= horizontal
        lo, hi = ax_u.get_ylim()
        assert lo < 1e4 and hi > 5e4
    finally:
        plt.close(fig)


def test_output_stems():
    assert figures.output_stem("fig3", "nlgpc", "model2") == "fig3_nlgpc_model2"
    assert figures.output_stem("fig8", "nlgpc", "cstr") == "fig8_nlgpc_cstr"
    assert figures.output_stem("model4_gpc", "gpc", "model4") == "extra_model4_gpc"


def test_missing_metrics_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"experiments\.reproduce"):
        figures.draw_all(tmp_path, tmp_path / "figures")
