"""The typed view of a run's config (experiments/app/settings.py): the one reader of keys."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from experiments.app.compose import compose_config
from experiments.app.settings import has_keys, settings, with_seed, with_values
from experiments.paper.registry import EXPERIMENTS
from experiments.paper.stored import read_config

ROOT = Path(__file__).resolve().parents[2]
CASES = [
    *([f"experiment={name}"] for name in EXPERIMENTS),
    ["plant=model1", "controller=nmpc", "estimator=fixed", "plant.noise_var=0"],
    ["plant=model4", "controller=gpc", "controller.orders=plant", "controller.du_max=0.5"],
    ["plant=cstr", "plant.noise_std=0.1", "plant.Ti_step=[80,451.0]", "seed=7"],
    ["plant=custom", "plant.A=[1,-0.5]", "plant.B=[[0.2,0.1]]", "plant.d=1", "controller.N1=2"],
    ["plant=model2", "plant.load_step=[60,0.2]", "estimator.forgetting=0.98"],
]


@pytest.mark.parametrize("overrides", CASES, ids=" ".join)
def test_each_value_is_the_configs_own(overrides: list[str]) -> None:
    cfg = compose_config(overrides)
    s = settings(cfg)
    p, c, e = cfg.plant, cfg.controller, cfg.estimator
    assert (s.seed, s.samples) == (cfg.seed, cfg.samples)
    assert (s.plant, s.plant_kind, s.controller, s.estimator) == (p.name, p.kind, c.kind, e.kind)
    assert (s.N1, s.N2, s.Nu, s.lam, s.preview) == (c.N1, c.N2, c.Nu, c.lam, c.preview)
    assert (list(s.P), list(s.T), s.du_max) == (list(c.P), list(c.T), c.du_max)
    assert s.orders == (str(c.orders) if c.kind == "gpc" else "")
    assert list(s.u_bounds) == list(p.u_bounds)
    fixed = e.kind == "fixed"
    for name in ("forgetting", "dead_zone", "P0"):
        got = getattr(s, name)
        assert math.isnan(got) if fixed else got == e[name], name
    cstr = p.kind == "cstr"
    assert s.is_cstr == cstr
    assert s.noise_var == (0.0 if cstr else p.noise_var)
    assert s.noise_std == (p.noise_std if cstr else 0.0)
    assert s.deterministic == (s.noise_var == 0 and s.noise_std == 0)
    assert s.disturbed == any(p.get(k) is not None for k in ("load_step", "drift", "Ti_step"))
    if cstr:
        assert (s.Ts_min, s.A, s.B1, s.bilinear, s.d) == (p.Ts_min, None, None, False, 0)
    else:
        assert (list(s.A), list(s.B1), s.d) == (list(p.A), list(p.B[0]), p.d)
        assert s.bilinear == (p.B_bl is not None) and s.Ts_min is None


@pytest.mark.parametrize("overrides", CASES, ids=" ".join)
def test_a_stored_config_gives_the_same_settings(overrides: list[str], tmp_path: Path) -> None:
    """The figures and the report read a run's YAML as plain containers: same view."""
    cfg = compose_config(overrides)
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / "run.yaml").write_text(OmegaConf.to_yaml(cfg, resolve=True))
    stored = settings(read_config("run", tmp_path))
    assert repr(stored) == repr(settings(cfg))  # repr: NaN equals NaN


def test_the_committed_configs_read_as_their_presets() -> None:
    for name in EXPERIMENTS:
        stored = settings(read_config(name, ROOT / "results"))
        assert repr(stored) == repr(settings(compose_config([f"experiment={name}"]))), name


def test_with_values_copies_and_with_seed_sets_in_place() -> None:
    cfg = compose_config(["experiment=fig4"])
    out = with_values(cfg, {"controller.lam": 0.5, "estimator.forgetting": 0.98})
    assert (settings(out).lam, settings(out).forgetting) == (0.5, 0.98)
    assert (settings(cfg).lam, settings(cfg).forgetting) == (1e-4, 1.0)
    assert with_seed(cfg, 9) is cfg and settings(cfg).seed == 9


def test_has_keys_names_what_a_plant_or_controller_has() -> None:
    cfg = compose_config(["plant=cstr"])
    assert has_keys(cfg, ["plant.Ts_min", "controller.root_rule"])
    assert not has_keys(cfg, ["plant.Ts_min", "plant.noise_var"])
    assert has_keys(cfg, [])
