"""Tests of ``python -m experiments.plot``: a run, an n_seeds run and a sweep each get a plot."""

from __future__ import annotations

from pathlib import Path

import pytest

from experiments.app.collect import write_summary
from experiments.app.compose import compose_config
from experiments.app.plot import (
    PlotError,
    draw_after_run,
    draw_run,
    draw_sweep,
    group_key,
    kind_of,
    main,
    plot_dir,
    swept_key,
)
from experiments.app.run import run
from experiments.app.sweep import mark_complete, write_job

PNG_MAGIC, PDF_MAGIC = b"\x89PNG\r\n\x1a\n", b"%PDF-"
SHORT = ["samples=100"]


def _run(path: Path, overrides: list[str]) -> Path:
    run(compose_config([*overrides, *SHORT]), path)
    return path


@pytest.fixture(scope="module")
def dirs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("plots")
    out = {
        "run": _run(root / "run", ["experiment=fig3"]),
        "bands": _run(root / "bands", ["experiment=fig3", "n_seeds=6"]),
    }
    sweep = root / "sweep"
    for num, (lam, seed) in enumerate([(0.3, 0), (0.3, 1), (3.0, 0), (3.0, 1)]):
        overrides = ["plant=model2", "controller=gpc", f"controller.lam={lam}", f"seed={seed}"]
        job = sweep / str(num)
        write_job(job, num, overrides)
        cfg = compose_config([*overrides, *SHORT])
        run(cfg, job)
        mark_complete(job, cfg)
    write_summary(sweep)
    out["sweep"] = sweep
    return out


@pytest.mark.parametrize("kind", ["run", "bands", "sweep"])
def test_each_kind_writes_png_and_pdf(dirs: dict[str, Path], kind: str) -> None:
    d = dirs[kind]
    assert kind_of(d) == kind
    paths = plot_dir(d)
    assert paths == [d / "plot.png", d / "plot.pdf"]
    assert (d / "plot.png").read_bytes().startswith(PNG_MAGIC)
    assert (d / "plot.pdf").read_bytes().startswith(PDF_MAGIC)
    first = [p.read_bytes() for p in paths]
    plot_dir(d)  # the same folder, the same bytes (no timestamps)
    assert [p.read_bytes() for p in paths] == first


def test_a_run_draws_y_u_x_and_the_estimates(dirs: dict[str, Path]) -> None:
    import matplotlib.pyplot as plt
    import pandas as pd
    from omegaconf import OmegaConf

    d = dirs["run"]
    traj, metrics = pd.read_csv(d / "trajectory.csv"), pd.read_csv(d / "metrics.csv")
    cfg = OmegaConf.to_container(OmegaConf.load(d / "config.yaml"))
    fig = draw_run(traj, metrics, cfg)
    labels = [a.get_ylabel() for a in fig.axes]
    assert labels == [
        "output y [–]",
        "input u [–]",
        "pseudo-input x",
        "estimates θ̂",
        "covariance P",
        "update size",
        "frozen loop ρ",
    ]
    assert fig.axes[4].get_yscale() == "log"
    rho = fig.axes[6].get_lines()[0].get_ydata()
    assert list(rho) == list(traj["pole_radius"])
    # u's bounds (±100) are far beyond u: named in the legend, not drawn to squash u
    legend = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
    assert any("-100, 100" in t for t in legend)
    plt.close(fig)
    # GPC: x is u itself, so no x panel
    gpc = dirs["sweep"] / "0"
    cfg = OmegaConf.to_container(OmegaConf.load(gpc / "config.yaml"))
    fig = draw_run(pd.read_csv(gpc / "trajectory.csv"), pd.read_csv(gpc / "metrics.csv"), cfg)
    assert "pseudo-input x" not in [a.get_ylabel() for a in fig.axes]
    plt.close(fig)


def test_a_stopped_run_is_marked_on_every_panel_by_the_one_run_plotter(
    dirs: dict[str, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The CLI plot is drawn by the paper's run plotter (experiments.paper.draw.draw_run);
    a run that left the envelope gets the stop line on every panel and the reason."""
    import matplotlib.pyplot as plt
    import pandas as pd
    from omegaconf import OmegaConf

    import experiments.app.plot as app_plot
    from experiments.paper import draw

    calls: list[int] = []

    def counted(*args, **kwargs):
        calls.append(len(kwargs["panels"]))
        return draw.draw_run(*args, **kwargs)

    monkeypatch.setattr(app_plot, "draw_plot", counted)
    d = dirs["run"]
    traj, metrics = pd.read_csv(d / "trajectory.csv"), pd.read_csv(d / "metrics.csv")
    metrics[["unstable", "unstable_at"]] = [1, 60]
    fig = draw_run(traj, metrics, OmegaConf.to_container(OmegaConf.load(d / "config.yaml")))
    try:
        assert calls == [len(fig.axes) - 2]  # y, u and the panels below
        for ax in fig.axes:
            assert any(list(line.get_xdata()) == [60.0, 60.0] for line in ax.get_lines())
        assert [t.get_text() for t in fig.axes[0].texts] == ["run stopped at t = 60"]
    finally:
        plt.close(fig)


def test_a_sweep_is_drawn_against_the_swept_key(dirs: dict[str, Path]) -> None:
    import matplotlib.pyplot as plt
    import pandas as pd

    path = dirs["sweep"] / "summary.csv"
    table = pd.read_csv(path)
    assert swept_key(table, path, "iae") == "controller.lam"  # not seed, not plant
    assert swept_key(table, path, "iae", key="seed") == "seed"
    fig = draw_sweep(table, "controller.lam", "iae")
    assert fig.axes[0].get_xlabel() == "controller.lam" and fig.axes[0].get_xscale() == "log"
    plt.close(fig)
    with pytest.raises(PlotError, match="--key: nope"):
        swept_key(table, path, "iae", key="nope")
    # --by: one colour and one median line per value of the column
    fig = draw_sweep(table, "controller.lam", "iae", by="seed")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels[:2] == ["seed = 0", "seed = 1"]
    line = next(ln for ln in fig.axes[0].get_lines() if ln.get_label() == "seed = 1")
    rows = table[table["seed"] == 1].sort_values("controller.lam")
    assert list(line.get_ydata()) == list(rows["iae"])
    plt.close(fig)
    with pytest.raises(PlotError, match="--by: nope is not a column"):
        group_key(table, path, "nope", "controller.lam")
    with pytest.raises(PlotError, match=r"--by: controller\.lam is the key drawn against"):
        group_key(table, path, "controller.lam", "controller.lam")
    assert main([str(dirs["sweep"]), "--by", "seed"]) == 0
    with pytest.raises(PlotError, match="column"):
        swept_key(table, path, "no_such_metric")


@pytest.mark.parametrize("case", ["missing", "file", "empty", "half", "garbage"])
def test_a_bad_run_dir_is_one_line_and_status_2(tmp_path: Path, capsys, case: str) -> None:
    d = tmp_path / "d"
    if case == "file":
        d.write_text("x")
    elif case != "missing":
        d.mkdir()
    if case == "half":  # a run stopped before its metrics.csv
        (d / "trajectory.csv").write_text("t,w,y,u\n0,1,0,0\n")
    if case == "garbage":
        for f in ("trajectory.csv", "metrics.csv", "config.yaml"):
            (d / f).write_bytes(b"\x00\xff\x00")
    assert main([str(d)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err
    assert not (d / "plot.png").exists() if d.is_dir() else True


def test_plot_true_draws_at_the_end_and_a_failure_is_a_warning(tmp_path: Path) -> None:
    assert compose_config(["plot=true"]).plot is True and compose_config([]).plot is False
    d = _run(tmp_path / "r", ["plant=model1"])
    lines: list[str] = []
    assert draw_after_run(d, say=lines.append) == [d / "plot.png", d / "plot.pdf"]
    assert lines == [f"plot: {d / 'plot.png'}, {d / 'plot.pdf'}"]
    lines.clear()
    assert draw_after_run(tmp_path / "nowhere", say=lines.append) == []
    assert len(lines) == 1 and lines[0].startswith("warning: plot not drawn")


def test_plot_true_on_a_sweep_draws_its_summary(dirs: dict[str, Path], capsys) -> None:
    from omegaconf import OmegaConf

    from experiments.app.callbacks import SweepCallback

    sweep = dirs["sweep"]
    for p in (sweep / "plot.png", sweep / "plot.pdf"):
        p.unlink(missing_ok=True)
    SweepCallback().on_multirun_end(OmegaConf.create({"hydra": {"sweep": {"dir": str(sweep)}}}))
    assert not (sweep / "plot.png").exists()  # plot=false (absent): no figure
    cfg = OmegaConf.create({"hydra": {"sweep": {"dir": str(sweep)}}, "plot": True})
    SweepCallback().on_multirun_end(cfg)
    assert (sweep / "plot.png").is_file() and (sweep / "plot.pdf").is_file()
    assert f"plot: {sweep / 'plot.png'}" in capsys.readouterr().out


def test_the_command_is_a_module(tmp_path: Path) -> None:
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "experiments.plot", str(tmp_path / "none")],
        capture_output=True,
        text=True,
        cwd=Path(__file__).resolve().parents[2],
    )
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and proc.stdout == ""


def test_plot_does_not_change_the_config_hash() -> None:
    """A sweep run again with plot=true reuses its complete jobs: plot is not what runs compute."""
    from experiments.app.sweep import config_hash

    assert config_hash(compose_config(["plot=true"])) == config_hash(compose_config([]))
    assert config_hash(compose_config(["seed=1"])) != config_hash(compose_config([]))


def test_a_run_whose_columns_are_not_numbers_is_refused(
    dirs: dict[str, Path], tmp_path: Path
) -> None:
    import shutil

    import pandas as pd

    d = tmp_path / "run"
    shutil.copytree(dirs["run"], d, ignore=shutil.ignore_patterns("plot.*"))
    traj = pd.read_csv(d / "trajectory.csv").astype({"y": object})
    traj.loc[3, "y"] = "oops"
    traj.to_csv(d / "trajectory.csv", index=False)
    with pytest.raises(
        PlotError, match=r"trajectory.csv: row 4 \(line 5\), column y: .oops. is not a number"
    ):
        plot_dir(d)
    assert not (d / "plot.png").exists()
