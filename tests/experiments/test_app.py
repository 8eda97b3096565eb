"""The Hydra app: composition, presets, outputs, and one-line errors for bad input."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest

from experiments.app.build import ConfigError, build, run_config
from experiments.app.compose import compose_config
from experiments.app.overrides import check_overrides
from experiments.paper.registry import EXPERIMENTS
from tests.helpers import cli_in_process, run_cli

ROOT = Path(__file__).resolve().parents[2]
CUSTOM = [
    "plant=custom",
    "plant.A=[1,-1.2,0.35]",
    "plant.B=[[0.5,0.2],[0.1],[0.05]]",
    "plant.d=1",
    "plant.noise_var=1e-4",
]


def test_defaults_are_table_1() -> None:
    cfg = compose_config()
    assert cfg.plant.name == "model1"
    assert cfg.controller.kind == "nlgpc"
    c = cfg.controller
    assert (c.N1, c.N2, c.Nu, c.lam, list(c.P), list(c.T)) == (2, 3, 1, 1e-4, [1.0], [1.0])
    assert cfg.estimator.P0 == 1e4
    assert cfg.plant.noise_var == 1e-3  # A1
    assert cfg.samples == 200 and cfg.period == 50


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_every_preset_builds(name: str) -> None:
    cfg = compose_config([f"experiment={name}"])
    exp = build(cfg)
    assert exp.name == name
    assert exp.w.size == 200


@pytest.mark.parametrize("name", ["model1", "model2", "model3", "model4"])
def test_plant_configs_hold_the_papers_polynomials(name: str) -> None:
    """configs/plant/<model>.yaml and nlgpc.plants.PAPER_MODELS are two copies of Table 1."""
    from nlgpc.plants import PAPER_MODELS

    pc = compose_config([f"plant={name}"]).plant
    m = PAPER_MODELS[name]
    assert list(pc.A) == list(m["A"])
    assert [list(b) for b in pc.B] == [list(b) for b in m["B"]]
    assert (None if pc.B_bl is None else list(pc.B_bl)) == (
        None if m["B_bl"] is None else list(m["B_bl"])
    )
    assert pc.bilinear_lag == 0 and pc.d == 0  # A5: ℓ = 0; all paper models have d = 0


def test_controller_structure_follows_the_plant() -> None:
    exp = build(compose_config(["plant=model3"]))
    assert exp.controller.structure == exp.plant.structure
    gpc = build(compose_config(["plant=model3", "controller=gpc", "controller.orders=plant"]))
    assert gpc.controller.structure.nB == (2,) and gpc.controller.structure.n == 1
    sel = build(compose_config(["plant=model3", "controller=gpc"]))  # A15: §8 selection
    assert sel.controller.structure.n == 1 and sel.controller.structure.nBbl is None
    over = build(compose_config(["plant=model3", "controller.model.nB=[1,1]"]))
    assert over.controller.structure.nB == (1, 1)
    assert over.true_theta is None  # structures differ: no "true θ" to compare with


def test_plant_alone_is_enough() -> None:
    """The CSTR runs with the paper's Hammerstein model; GPC takes its linear part."""
    nl = build(compose_config(["plant=cstr"]))
    assert (nl.controller.structure.nA, nl.controller.structure.nB) == (1, (0, 0))
    gpc = build(compose_config(["plant=cstr", "controller=gpc"]))
    assert gpc.controller.structure.nB == (0,)
    ints = build(compose_config(["plant=custom", "plant.A=[1,-0.5]", "plant.B=[[1,0],[0]]"]))
    assert ints.plant.structure.nB == (1, 0)


def test_custom_plant_from_the_command_line_keys() -> None:
    exp = build(compose_config(CUSTOM))
    s = exp.plant.structure
    assert (s.nA, s.nB, s.d) == (2, (1, 0, 0), 1)
    assert exp.plant.noise_var == 1e-4
    _, row = run_config(compose_config(CUSTOM))
    assert row["unstable"] == 0.0


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["plant.A=[2,1]"], "plant.A"),
        (["plant.A=[]"], "plant.A"),
        (["plant.B=[]"], "plant.B"),
        (["controller.N2=1"], "controller.N2"),
        (["controller.N1=0"], "controller.N1"),
        (["controller.Nu=5"], "controller.Nu"),
        (["controller.lam=-1"], "controller.lam"),
        (["controller.P=[0.5,1]"], "controller.P"),
        (["controller.T=[]"], "controller.T"),
        (["plant=model4", "plant.d=1"], "plant.d"),
        (["plant.u_bounds=[100,-100]"], "plant.u_bounds"),
        (["plant.u_bounds=[5,5]"], "plant.u_bounds"),
        (["estimator.forgetting=1.5"], "estimator.forgetting"),
        (["estimator.P0=0"], "estimator.P0"),
        (
            ["controller=gpc", "controller.orders=plant", "controller.model.nB=[1,1]"],
            "controller.model",
        ),
        (["plant=cstr", "plant.Ts_min=0"], "plant.Ts_min"),
        (
            ["plant=cstr", "estimator=fixed", "controller.model.nA=1", "controller.model.nB=[0]"],
            "estimator.kind",
        ),
        (["plant.noise_var=-1"], "plant.noise_var"),
        (["period=0"], "period"),
        (["+plant.foo=1"], "plant.foo"),
        (["+controller.lamda=5"], "controller.lamda"),
        (["seed=-1"], "seed"),
        (["plant=model4", "plant.bilinear_lag=-1"], "plant.bilinear_lag"),
        (["controller.T=[1,-1.5]"], "controller.T"),
        (["controller.T=[1,-1]"], "controller.T"),
        (["plant=cstr", "plant.u_bounds=[-1,50000]"], "plant.u_bounds"),
        (["plant.B=[1,2]"], "plant.B"),
        (["setpoints=[]"], "setpoints"),
    ],
)
def test_bad_values_name_their_key(overrides: list[str], key: str) -> None:
    """Values the schema's types admit but the library refuses: our one-line error."""
    with pytest.raises(ConfigError) as err:
        build(compose_config(overrides))
    msg = str(err.value)
    assert msg.startswith(key), msg
    assert "\n" not in msg


@pytest.mark.parametrize(
    ("args", "bad", "key"),
    [
        (["-m", "samples=10,0"], ["samples=0"], "samples"),
        (
            ["-m", "controller=nmpc", "estimator=fixed", "controller.starts=1,0"],
            ["controller=nmpc", "estimator=fixed", "controller.starts=0"],
            "controller.starts",
        ),
        (["plant=cstr", "plant.u_bounds=[-1,50000]"], None, "plant.u_bounds"),
        (["estimator.start=identify"], None, "estimator.start"),
    ],
)
def test_the_command_line_is_checked_with_the_runs_own_rules(
    args: list[str], bad: list[str] | None, key: str
) -> None:
    """One description of what a key allows (its schema field's check) serves the run and
    the command line: a sweep's bad value is refused before any job, in the run's words."""
    with pytest.raises(ConfigError, match=rf"^{re.escape(key)}: ") as err:
        check_overrides(args)
    with pytest.raises(ConfigError) as run_err:
        build(compose_config(bad if bad is not None else args))
    assert str(err.value) == str(run_err.value)


@pytest.mark.parametrize(
    ("args", "want"),
    [
        (["plant.foo=1"], "plant.foo: unknown key; allowed: A, B, B_bl,"),
        (
            ["controller=gpc", "controller.root_rule=newton"],
            "controller.root_rule: belongs to controller=nlgpc, not to the chosen controller=gpc",
        ),
        (["plant.A.x=1"], "plant.A.x: plant.A holds no keys"),  # was OmegaConf's traceback
        (["plant.args.x=1"], "plant.args: belongs to plant=user"),
        (["foo.bar=1"], "foo: unknown key; allowed: all_trajectories,"),
    ],
)
def test_an_unknown_key_has_one_message_wherever_it_is_found(args: list[str], want: str) -> None:
    """The command line's check and the run's (``+plant.foo=1`` gets past Hydra) word an
    unknown key alike: the option it belongs to, else what is allowed."""
    with pytest.raises(ConfigError) as err:
        check_overrides(args)
    assert str(err.value).startswith(want), err.value
    if args == ["plant.foo=1"]:
        with pytest.raises(ConfigError) as run_err:
            build(compose_config(["+plant.foo=1"]))
        assert str(run_err.value) == str(err.value)


def test_an_interpolation_that_cannot_resolve_names_its_key(monkeypatch) -> None:
    """``seed=${oc.env:UNSET}``: one line naming ``seed``, on the command line and in the run."""
    monkeypatch.delenv("NLGPC_TEST_UNSET", raising=False)
    args = ["seed=${oc.env:NLGPC_TEST_UNSET}"]
    with pytest.raises(ConfigError, match=r"^seed: .*NLGPC_TEST_UNSET") as err:
        check_overrides(args)
    with pytest.raises(ConfigError) as run_err:
        build(compose_config(args))
    assert str(run_err.value) == str(err.value) and "\n" not in str(err.value)


def test_a_user_plant_without_its_keys_is_refused_in_one_line(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    """A key the chosen option leaves at ``???`` is one line and status 2, nothing made (it
    was Hydra's many-line error, status 1, for ``plant.setpoints``)."""
    out = tmp_path / "run"
    args = ["plant=user", "plant._target_=x.Y", f"hydra.run.dir={out}"]
    code, _, err = run_cli(args, tmp_path, monkeypatch, capsys)
    assert code == 2, err
    assert (
        err.startswith("error: plant.u_bounds: missing; plant=user needs") and err.count("\n") == 1
    )
    assert not out.exists()


def test_cli_writes_the_three_files(tmp_path: Path, monkeypatch, capsys) -> None:
    out = tmp_path / "run"
    code, _, err = run_cli(
        ["experiment=fig3", f"hydra.run.dir={out}"], tmp_path, monkeypatch, capsys
    )
    assert code == 0, err
    traj = pd.read_csv(out / "trajectory.csv")
    metrics = pd.read_csv(out / "metrics.csv")
    assert {"t", "w", "y", "u"} <= set(traj.columns) and len(traj) == 200
    required = {"iae", "ise", "max_abs_offset", "tv_u", "max_abs_u", "sat_frac", "unstable"}
    assert required <= set(metrics.columns) and len(metrics) == 1
    assert "noise_var: 0.001" in (out / "config.yaml").read_text()
    assert not list(out.glob(".*.tmp"))  # written whole, then renamed


def test_cli_unstable_run_is_recorded_not_crashed(tmp_path: Path, monkeypatch, capsys) -> None:
    out = tmp_path / "run"
    code, stdout, err = run_cli(
        ["experiment=fig4", f"hydra.run.dir={out}"], tmp_path, monkeypatch, capsys
    )
    assert code == 0, err
    m = pd.read_csv(out / "metrics.csv").iloc[0]
    assert m["unstable"] == 1.0 and m["iae"] == float("inf")
    assert "status unstable at t=" in stdout


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["plant.foo=1"], "foo"),
        (["controller.N1=abc"], "N1"),
        (["plant.A=[2,1]"], "plant.A"),
        (["controller.N2=1"], "controller.N2"),
    ],
)
def test_cli_bad_input_exits_without_traceback(
    tmp_path: Path, args: list[str], needle: str, monkeypatch, capsys
) -> None:
    code, out, err = run_cli([*args, f"hydra.run.dir={tmp_path}"], tmp_path, monkeypatch, capsys)
    assert code != 0
    assert "Traceback" not in err + out
    assert needle in err
    assert not (tmp_path / "trajectory.csv").exists()


def test_same_config_same_bytes(tmp_path: Path, monkeypatch, capsys) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        args = ["experiment=fig7", "seed=5", f"hydra.run.dir={d}"]
        assert run_cli(args, tmp_path, monkeypatch, capsys)[0] == 0
    assert (a / "trajectory.csv").read_bytes() == (b / "trajectory.csv").read_bytes()
    assert (a / "metrics.csv").read_bytes() == (b / "metrics.csv").read_bytes()


@pytest.mark.slow
def test_multirun_sweep(tmp_path: Path) -> None:
    # in this process: Hydra's basic launcher runs the jobs in-process anyway
    proc = cli_in_process(
        "-m",
        "controller=gpc",
        "controller.lam=1e-2,1",
        "seed=0,1",
        f"hydra.sweep.dir={tmp_path}",
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    rows = pd.concat(pd.read_csv(p) for p in sorted(tmp_path.glob("*/metrics.csv")))
    assert len(rows) == 4
    assert sorted(rows["seed"].unique().tolist()) == [0, 1]


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["estimator.regressors=diff"], "estimator.regressors"),
        (["controller.root_rule=best"], "controller.root_rule"),
        (["controller.predictor=magic"], "controller.predictor"),
        (["controller.future_x=free"], "controller.future_x"),
        (["controller=gpc", "controller.orders=best"], "controller.orders"),
        (["plant=cstr", "plant.scaling=log"], "plant.scaling"),
        # a key of another option of the group (each option has its own schema)
        (["controller=gpc", "controller.root_rule=newton"], "controller.root_rule"),
        (["controller=gpc", "controller.predictor=parallel"], "controller.predictor"),
        (["controller.orders=plant"], "controller.orders"),
        (["controller.order_seed=3"], "controller.order_seed"),
        (["estimator=fixed", "estimator.forgetting=0.98"], "estimator.forgetting"),
        (["estimator=fixed", "estimator.dead_zone=0"], "estimator.dead_zone"),
        (["plant=cstr", "plant.noise_var=1e-3"], "plant.noise_var"),
        (["plant.Ti=400"], "plant.Ti"),
    ],
)
def test_choices_and_foreign_keys_fail_at_composition(overrides: list[str], key: str) -> None:
    """An Enum choice out of range, or a key the chosen option does not have, fails in Hydra."""
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException) as err:
        compose_config(overrides)
    assert key in str(err.value) + str(err.value.__cause__)
