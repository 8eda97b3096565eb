"""A user's own plant through the config: plant=user, plant._target_, hydra.searchpath."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from experiments.app.build import build, run_config
from experiments.app.compose import compose_config
from experiments.app.entry import ConfigError
from experiments.app.models import user_identification
from experiments.examples.vandevusse import VanDeVussePlant, steady_state
from nlgpc.identification import fit_structure
from nlgpc.structure import ModelStructure
from tests.helpers import run_cli

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "experiments" / "examples" / "configs"
SEARCH = f"hydra.searchpath=[file://{EXAMPLE}]"

MYPLANT = '''
import numpy as np


class Tank:
    """A level tank: A dh/dt = q − k √h, Euler steps (a plant the project does not ship)."""

    envelope = (0.0, 10.0)

    def __init__(self, k=0.5, area=2.0, Ts=0.5):
        self.k, self.area, self.Ts = k, area, Ts
        self.h = self.y_rest

    @property
    def u_rest(self):
        return 1.0

    @property
    def y_rest(self):
        return (self.u_rest / self.k) ** 2

    def reset(self, rng):
        self.h = self.y_rest
        return self.h

    def step(self, u):
        for _ in range(10):
            self.h = max(self.h + self.Ts / 10 * (u - self.k * np.sqrt(self.h)) / self.area, 0.0)
        return self.h


class NoStep:
    envelope = (0.0, 1.0)
    y_rest = 0.0
    u_rest = 0.0

    def reset(self, rng):
        return 0.0
'''


@pytest.fixture
def mymodule(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """A user's module ``myplants`` importable from a folder of their own."""
    (tmp_path / "myplants.py").write_text(textwrap.dedent(MYPLANT))
    monkeypatch.syspath_prepend(str(tmp_path))
    return "myplants"


def test_vandevusse_from_a_user_config_folder_ends_ok_without_offset():
    """The how-to of docs/online.md: identified start, status ok, offset below its threshold."""
    cfg = compose_config([SEARCH, "plant=vandevusse", "estimator.start=identified"])
    assert cfg.plant.kind == "user" and cfg.plant.name == "vandevusse"
    res, row = run_config(cfg)
    assert row["status"] == "ok", row
    assert row["max_abs_offset"] < row["offset_threshold"]
    assert res.counters["fallbacks"] == 0 and res.counters["saturated"] == 0
    # the identified linear gain B1(1) has the sign the config gives the process gain
    exp = build(cfg)
    _, (B1, *_), _ = exp.controller.structure.split(exp.estimator._theta0)
    assert float(np.sum(B1)) < 0 and cfg.plant.gain_sign == -1.0


def test_the_paper_start_on_the_right_branch_also_ends_ok():
    _, row = run_config(compose_config([SEARCH, "plant=vandevusse"]))
    assert row["status"] == "ok", row


def test_left_of_the_maximum_the_first_response_has_the_other_sign():
    """Why the example runs right of c_B's maximum (docs/online.md): at the nominal point
    u = 34.3 1/h the steady-state gain is > 0 but the fitted first-sample coefficient of
    u is < 0 (an inverse response), so no sign makes the x → u rule's branch right."""
    lo, hi = steady_state(30.0)[1], steady_state(40.0)[1]
    assert hi > lo  # the steady-state gain is positive there
    cfg = compose_config(
        [SEARCH, "plant=vandevusse", "plant.args.u_rest=34.3", "plant.u_bounds=[5,70]",
         "plant.y_offset=1.117", "plant.u_offset=34.3", "plant.setpoints=[1.0,1.15]"]
    )  # fmt: skip
    y, u = user_identification(cfg, VanDeVussePlant(u_rest=34.3, noise_std=0.002))
    s = ModelStructure(nA=2, nB=(1, 1))
    theta = fit_structure(s, y, u)
    _, (B1, _), _ = s.split(theta)
    assert B1[0] < 0 < float(np.sum(B1))


def test_plant_target_on_the_command_line(mymodule: str):
    cfg = compose_config(
        ["plant=user", f"plant._target_={mymodule}.Tank", "plant.u_bounds=[0,3]",
         "plant.setpoints=[5,3]", "+plant.args.k=0.5", "plant.model_nB=[0]", "samples=120"]
    )  # fmt: skip
    exp = build(cfg)
    assert type(exp.plant).__name__ == "Tank" and exp.plant.k == 0.5
    assert exp.u_init == 1.0 and exp.y_init == 4.0
    res, row = run_config(cfg)
    assert row["plant"] == "user" and not res.unstable


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        (["plant._target_={m}.NoStep"], r"NoStep does not meet the Plant protocol .*missing step"),
        (["plant._target_={m}.Nope"], r"plant\._target_: cannot build myplants\.Nope"),
        ([], r"plant\._target_: missing; plant=user needs plant\._target_"),
        (["plant._target_={m}.Tank", "+plant.args.bogus=1"], r"cannot build myplants\.Tank"),
    ],
)
def test_a_bad_user_plant_is_one_line(mymodule: str, overrides: list[str], match: str):
    ov = [o.format(m=mymodule) for o in overrides]
    cfg = compose_config(["plant=user", "plant.u_bounds=[0,3]", "plant.setpoints=[1]", *ov])
    with pytest.raises(ConfigError, match=match) as err:
        build(cfg)
    assert "\n" not in str(err.value)


def test_the_cli_runs_a_user_config_folder(tmp_path: Path, monkeypatch, capsys):
    args = [SEARCH, "plant=vandevusse", "samples=60", f"hydra.run.dir={tmp_path / 'run'}"]
    code, _, err = run_cli(args, tmp_path, monkeypatch, capsys)
    assert code == 0, err
    traj = pd.read_csv(tmp_path / "run" / "trajectory.csv")
    assert len(traj) == 60 and traj["pole_radius"].notna().all()
    assert "x_dev" in traj.columns  # the plant's scaling: deviation variables


def test_the_tuning_how_to_picks_the_configs_model_and_ends_ok(capsys):
    """examples/vandevusse_tuning.py (docs/online.md): the identification's pick is the model
    the example config uses, the gain sign is the config's, and the loop ends ok."""
    from examples.vandevusse_tuning import main

    out = main()
    nA, deg, powers, _, _, gain, _ = out["pick"]
    cfg = compose_config([SEARCH, "plant=vandevusse"])
    assert (nA, [deg] * powers) == (cfg.plant.model_nA, list(cfg.plant.model_nB))
    assert np.sign(gain) == cfg.plant.gain_sign
    assert out["row"]["status"] == "ok"
    assert "pick (fewest parameters" in capsys.readouterr().out
