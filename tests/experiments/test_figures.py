"""The figures: drawn from stored CSVs, every file present and valid, byte-identical redraws."""

from __future__ import annotations

import shutil
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure
from omegaconf import OmegaConf

from experiments.app.compose import compose_config
from experiments.app.csvfile import BadFile
from experiments.app.io import RESULTS, write_csv, write_text
from experiments.paper import figures
from experiments.paper.band_figure import draw_bands
from experiments.paper.draw import draw, zoom_limits
from experiments.paper.registry import COMPARISONS, EXPERIMENTS
from experiments.paper.stored import (
    band_facts,
    load_run,
    output_stem,
    read_bands,
    read_config,
    stop_annotation,
)
from experiments.paper.style import save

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
    "extra_model4_gpc_lam1",
    "compare_model1",
    "compare_model2",
    "compare_model3",
    "compare_model4",
}


def write_results(
    metrics: pd.DataFrame,
    trajectories: dict[str, pd.DataFrame],
    folder: Path,
    configs: dict | None = None,
):
    """Write a results folder the way ``experiments.paper.reproduce`` does."""
    write_csv(metrics, folder / "metrics.csv")
    for name, df in trajectories.items():
        write_csv(df, folder / "trajectories" / f"{name}.csv")
        if configs is not None:
            write_text(OmegaConf.to_yaml(configs[name]), folder / "configs" / f"{name}.yaml")
    return folder


@pytest.fixture(scope="module")
def paper_results(tmp_path_factory) -> Path:
    """Every paper run: metrics.csv, trajectories/ and configs/ in a temporary results folder.

    Copied from the committed ones (``make test``'s regression re-runs the paper runs and
    fails unless the code gives them again), not simulated here (that cost ~5 s of CPU on
    every pytest-xdist worker running a test of this module). No bands/: a band companion
    is drawn where a test writes bands.
    """
    folder = tmp_path_factory.mktemp("results")
    shutil.copy(RESULTS / "metrics.csv", folder / "metrics.csv")
    for name in ("trajectories", "configs"):
        shutil.copytree(RESULTS / name, folder / name)
    return folder


def synthetic_results(
    folder: Path, *, stop: int | None, plant: str = "model2", spike: float = 0.0, **settings
) -> Path:
    """One hand-made run (``fig4``): 200 samples, or stopped at ``stop``.

    Its config is the fig4 preset (fig8's for the CSTR) with ``settings``
    (dotted keys) on top; ``spike`` adds a start-up excursion to y at t = 5.
    """
    n = 200 if stop is None else stop
    t = np.arange(n)
    w = np.where((t // 50) % 2 == 0, 1.0, 0.0) if plant != "cstr" else 473.0 - 10 * ((t // 50) % 2)
    y = w * (1 - np.exp(-t / 3)) if plant != "cstr" else w - np.exp(-t / 3)
    y[t == 5] += spike
    df = pd.DataFrame({"t": t, "w": w, "y": y, "u": np.sin(t / 5)})
    cfg = compose_config(["experiment=fig8" if plant == "cstr" else "experiment=fig4"])
    for key, value in settings.items():
        OmegaConf.update(cfg, key.replace("__", "."), value)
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
    return write_results(metrics, {"fig4": df}, folder, {"fig4": cfg})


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
def test_same_csv_gives_byte_identical_files(paper_results, tmp_path, monkeypatch):
    """Two draws give the same bytes, whether drawn in this process or in two workers: two
    paper runs, the CSTR's and a comparison (test_draw_all_writes_every_figure draws every
    figure)."""
    few = ("fig3", "fig4", "fig8")
    monkeypatch.setattr(figures, "EXPERIMENTS", {k: EXPERIMENTS[k] for k in few})
    monkeypatch.setattr(figures, "COMPARISONS", {"model2": figures.COMPARISONS["model2"]})
    a = figures.draw_all(paper_results, tmp_path / "a", jobs=1)
    b = figures.draw_all(paper_results, tmp_path / "b", jobs=2)
    for pa, pb in zip(a, b, strict=True):
        assert pa.name == pb.name
        assert pa.read_bytes() == pb.read_bytes(), f"{pa.name} differs between two draws"


@pytest.mark.slow
def test_paper_figures_mark_the_stopped_runs(paper_results):
    metrics = pd.read_csv(paper_results / "metrics.csv").set_index("name")
    for name in EXPERIMENTS:
        run = load_run(name, paper_results)
        if metrics.loc[name, "unstable"]:
            assert run.stopped_at == metrics.loc[name, "unstable_at"]
            assert stop_annotation(run).startswith(f"run stopped at t = {run.stopped_at}")
        else:
            assert run.stopped_at is None and stop_annotation(run) is None


def test_one_function_per_figure_draws_from_the_csv(tmp_path):
    results = synthetic_results(tmp_path, stop=None)
    fig = figures.fig4(results)
    try:
        assert isinstance(fig, Figure)
        assert fig.get_suptitle() == f"Figure 4. {EXPERIMENTS['fig4'].caption}"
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
    run = load_run("fig4", results)
    note = stop_annotation(run)
    assert note == f"run stopped at t = {stop}: output 217.1 left the envelope [-100, 100]"
    fig = draw(run)
    try:
        ax_y, ax_u = fig.axes
        assert note in [t.get_text() for t in ax_y.texts]
        assert ax_u.get_xlim() == (0.0, 200.0)
        for ax in (ax_y, ax_u):  # a vertical line at the stop
            assert any(np.allclose(line.get_xdata(), stop) for line in ax.get_lines())
        paths = save(fig, "stopped", tmp_path / "figures")
        assert [p.name for p in paths] == ["stopped.png", "stopped.pdf"]
    finally:
        plt.close(fig)


def test_a_truncated_trajectory_of_a_run_that_did_not_stop_is_refused(tmp_path):
    """Issue 27: a trajectory cut short (its run ran to the end) is not drawn as a run that
    stopped at its last row; it is refused, naming the file and the config's samples."""
    results = synthetic_results(tmp_path, stop=None)
    df = pd.read_csv(results / "trajectories" / "fig4.csv").iloc[:60]
    write_csv(df, results / "trajectories" / "fig4.csv")
    with pytest.raises(BadFile, match=r"fig4.csv: 60 rows, but .*fig4.yaml has samples = "):
        load_run("fig4", results)


def test_cstr_figure_has_units_and_the_feed_bounds(tmp_path):
    results = synthetic_results(tmp_path, stop=None, plant="cstr")
    fig = draw(load_run("fig4", results))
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
    assert output_stem("fig3", "nlgpc", "model2") == "fig3_nlgpc_model2"
    assert output_stem("fig8", "nlgpc", "cstr") == "fig8_nlgpc_cstr"
    assert output_stem("model4_gpc", "gpc", "model4") == "extra_model4_gpc"


def test_missing_metrics_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"experiments\.paper\.reproduce"):
        figures.draw_all(tmp_path, tmp_path / "figures")


def _subtitle(fig: Figure) -> str:
    return next(t.get_text() for t in fig.texts if t.get_gid() == "subtitle")


def test_subtitle_states_tuning_noise_and_seed_from_the_runs_config(tmp_path):
    results = synthetic_results(tmp_path, stop=None)
    fig = figures.fig4(results)
    try:
        assert _subtitle(fig) == (
            "GPC, N1=2, N2=3, Nu=1, λ=0.0001; noise variance 0.001; seed 0, setpoint preview (A17)"
        )
    finally:
        plt.close(fig)
    other = synthetic_results(
        tmp_path / "b",
        stop=None,
        seed=7,
        controller__lam=0.5,
        plant__noise_var=1e-4,
        controller__preview=False,
    )
    fig = figures.fig4(other)
    try:
        assert _subtitle(fig) == (
            "GPC, N1=2, N2=3, Nu=1, λ=0.5; noise variance 0.0001; seed 7, no setpoint preview (A17)"
        )
        assert not [p for p in fig.axes[0].patches if p.get_gid() == "preview"]
    finally:
        plt.close(fig)


def test_preview_windows_are_shaded_before_each_change(tmp_path):
    fig = figures.fig4(synthetic_results(tmp_path, stop=None))
    try:
        spans = [p for p in fig.axes[0].patches if p.get_gid() == "preview"]
        assert len(spans) == 3  # changes at 50, 100, 150
        x0, x1 = (spans[0].get_x(), spans[0].get_x() + spans[0].get_width())
        assert (x0, x1) == (47.0, 50.0)  # N2 = 3 samples before the change
    finally:
        plt.close(fig)


def test_cstr_reads_its_bounds_and_sampling_interval_from_the_stored_config(tmp_path):
    results = synthetic_results(
        tmp_path, stop=None, plant="cstr", plant__u_bounds=[5000.0, 40000.0], plant__Ts_min=2.0
    )
    fig = draw(load_run("fig4", results))
    try:
        _, ax_u = fig.axes
        horizontal = {
            float(line.get_ydata()[0])
            for line in ax_u.get_lines()
            if len(set(line.get_ydata())) == 1
        }
        assert {5e3, 4e4} <= horizontal and 5e4 not in horizontal
        assert ax_u.get_xlabel() == "time [min]"
        assert ax_u.get_xlim() == (0.0, 400.0)  # 200 samples of 2 min
        assert "measurement" in _subtitle(fig)
    finally:
        plt.close(fig)


def test_a_start_up_spike_gets_a_whole_run_panel_and_the_tracking_is_zoomed(tmp_path):
    fig = figures.fig4(synthetic_results(tmp_path, stop=None, spike=20.0))
    try:
        assert len(fig.axes) == 3 and fig.axes[0].get_gid() == "startup-panel"
        lo, hi = fig.axes[1].get_ylim()
        assert lo < 0.0 and 1.0 < hi < 2.0  # the tracking range, not the spike
        assert fig.axes[0].get_ylim()[1] > 20.0
    finally:
        plt.close(fig)
    fig = figures.fig4(synthetic_results(tmp_path / "b", stop=None, spike=1.0))
    try:
        assert len(fig.axes) == 2  # a small excursion: no zoom
    finally:
        plt.close(fig)


def test_zoom_limits_rule():
    t = np.arange(100.0)
    w = np.where(t < 50, 1.0, 0.0)
    y = w.copy()
    assert zoom_limits(t, y, w, 50.0) is None
    y[3] = 3.0 + 1e-9  # 3 setpoint ranges away from a [0, 1] range: just beyond the factor
    assert zoom_limits(t, y, w, 50.0) == pytest.approx((-0.08, 1.08))
    y[3] = 3.0
    assert zoom_limits(t, y, w, 50.0) is None
    y[3] = np.inf
    assert zoom_limits(t, y, w, 50.0) is None


@pytest.mark.slow
def test_comparison_figures_put_nlgpc_and_gpc_on_the_same_axes(paper_results):
    for plant, runs in COMPARISONS.items():
        fig = figures.compare(plant, paper_results)
        try:
            labels = fig.axes[0].get_legend_handles_labels()[1]
            assert [lab.split(" (")[1].split(")")[0] for lab in labels if "λ" in lab] == [
                e.name for e in runs
            ]
            assert labels[0].startswith("NLGPC") is False  # setpoint or preview come first
            assert any(lab.startswith("NLGPC") for lab in labels)
            assert any(lab.startswith("GPC") for lab in labels)
            assert "seed 0" in _subtitle(fig)
            if plant == "model4":  # NLGPC's start-up spike would squash the tracking
                assert fig.axes[0].get_ylim()[1] < 2.0
                assert any(t.get_gid() == "zoom-note" for t in fig.axes[0].texts)
        finally:
            plt.close(fig)
    assert [e.role for e in COMPARISONS["model2"]] == ["nlgpc", "gpc", "gpc at the best λ"]
    assert [e.name for e in COMPARISONS["model1"]] == ["fig1", "fig2"]


# --- the band companions -----------------------------------------------------------------------


def _band_frame(n: int = 200, seeds: int = 50, stop_at: int | None = 40) -> pd.DataFrame:
    """A hand-made bands frame: ``seeds`` seeds, three of them gone from ``stop_at`` on."""
    t = np.arange(n)
    w = np.where((t // 50) % 2 == 0, 1.0, 0.0)
    running = np.full(n, seeds)
    if stop_at is not None:
        running[stop_at:] = seeds - 3
    return pd.DataFrame(
        {
            "t": t,
            "w": w,
            "n_running": running,
            "y_q10": w - 0.1,
            "y_q50": w,
            "y_q90": w + 0.1,
            "u_q10": np.sin(t / 5) - 0.2,
            "u_q50": np.sin(t / 5),
            "u_q90": np.sin(t / 5) + 0.2,
        }
    )


def test_band_facts_count_the_seeds_that_left_the_envelope():
    facts = band_facts(_band_frame())
    assert (facts.n_seeds, facts.n_left, facts.first_left) == (50, 3, 40)
    assert facts.sentence().startswith(
        "3 of 50 seeds left the plant's envelope (the first by t = 40)"
    )
    none = band_facts(_band_frame(stop_at=None))
    assert (none.n_left, none.first_left) == (0, None)
    assert none.sentence() == "None of the 50 seeds left the plant's envelope."


def test_band_figure_is_drawn_from_the_stored_csv(tmp_path):
    results = synthetic_results(tmp_path, stop=None)
    write_csv(_band_frame(), results / "bands" / "fig4.csv")
    q = read_bands("fig4", results)
    assert read_bands("fig1", results) is None
    run = load_run("fig4", results)
    paths = save(draw_bands(run, q), f"{run.stem}_bands", tmp_path / "figures")
    assert [p.name for p in paths] == ["fig4_gpc_model2_bands.png", "fig4_gpc_model2_bands.pdf"]
    assert paths[0].read_bytes().startswith(PNG_SIGNATURE)
    fig = draw_bands(load_run("fig4", results), _band_frame())
    try:
        assert _subtitle(fig) == (
            "GPC, N1=2, N2=3, Nu=1, λ=0.0001; noise variance 0.001\n"
            "seeds 0–49: median and 10–90 % band, seed 0 drawn over it"
        )
        assert fig._suptitle.get_text().endswith(": 50 seeds")
        note = next(t.get_text() for t in fig.axes[1].texts if t.get_gid() == "band-note")
        assert note.startswith("3 of 50 seeds left")
        band = fig.axes[0].collections[0].get_paths()[0].vertices[:, 1]
        assert band.min() == pytest.approx(-0.1) and band.max() == pytest.approx(1.1)
    finally:
        plt.close(fig)


@pytest.mark.slow
def test_draw_all_draws_a_band_companion_where_bands_are_stored(
    paper_results, tmp_path, monkeypatch
):
    """fig3 with stored bands beside fig4 without: a companion for fig3 only (every figure
    is drawn by test_draw_all_writes_every_figure; two runs show where a companion goes)."""
    few = ("fig3", "fig4")
    monkeypatch.setattr(figures, "EXPERIMENTS", {k: EXPERIMENTS[k] for k in few})
    monkeypatch.setattr(figures, "COMPARISONS", {})
    res = tmp_path / "results"
    shutil.copytree(paper_results, res)
    write_csv(_band_frame(), res / "bands" / "fig3.csv")
    names = {p.name for p in figures.draw_all(res, tmp_path / "figures")}
    stems = ("fig3_nlgpc_model2", "fig4_gpc_model2", "fig3_nlgpc_model2_bands")
    assert names == {f"{stem}.{ext}" for stem in stems for ext in ("png", "pdf")}


def test_committed_bands_cover_every_run_over_the_claims_seeds():
    """results/bands/<name>.csv: every paper run, over the seeds of claims.csv, 10 ≤ 50 ≤ 90 %."""
    from experiments.claims.assemble import read_claims_seeds

    seeds = read_claims_seeds(RESULTS)
    assert seeds is not None and len(seeds) >= 200
    for name in EXPERIMENTS:
        q = read_bands(name, RESULTS)
        assert q is not None, name
        assert band_facts(q).n_seeds == len(seeds), name
        assert len(q) == int(read_config(name, RESULTS)["samples"]), name
        ok = q["y_q10"].notna()
        assert (q.loc[ok, "y_q10"] <= q.loc[ok, "y_q50"] + 1e-12).all(), name
        assert (q.loc[ok, "y_q50"] <= q.loc[ok, "y_q90"] + 1e-12).all(), name
        w = pd.read_csv(RESULTS / "trajectories" / f"{name}.csv")["w"].to_numpy()
        np.testing.assert_array_equal(q["w"].to_numpy()[: w.size], w, err_msg=name)
