"""The registry of experiments (experiments/paper/registry.py) against presets and sweeps."""

from __future__ import annotations

import pandas as pd
import pytest

from experiments.app.compose import compose_config
from experiments.app.io import CONFIGS, RESULTS
from experiments.claims.gpc_fails_on_hammerstein import best_lambda_of_summary
from experiments.paper.registry import (
    COMPARISONS,
    EXPERIMENTS,
    GPC,
    GPC_BEST,
    NLGPC,
    REGISTRY,
)


def test_every_preset_has_an_entry_and_every_entry_a_preset():
    presets = {p.stem for p in (CONFIGS / "experiment").glob("*.yaml")}
    assert presets == set(EXPERIMENTS)
    assert len(REGISTRY) == len(EXPERIMENTS)  # no name twice


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_entry_matches_its_preset(name):
    e = EXPERIMENTS[name]
    cfg = compose_config([f"experiment={name}"])
    assert cfg.name == name
    assert cfg.plant.name == e.plant
    assert cfg.controller.kind == e.controller
    assert (e.role == NLGPC) == (e.controller == "nlgpc")
    assert e.caption and e.quote
    if e.figure is not None:
        assert e.heading == f"Figure {e.figure}. {e.caption}"
    else:
        assert e.heading.startswith("Extra run.")


def test_figure_numbers_are_the_papers_one_to_eight():
    assert sorted(e.figure for e in REGISTRY if e.figure is not None) == list(range(1, 9))


def test_comparisons_hold_one_nlgpc_and_the_gpc_runs_of_each_model():
    for plant, runs in COMPARISONS.items():
        assert [r.plant for r in runs] == [plant] * len(runs)
        assert runs[0].role == NLGPC and runs[1].role == GPC
        assert all(r.role == GPC_BEST for r in runs[2:])
    assert {e.plant for e in REGISTRY if e.role == GPC_BEST} == {"model2", "model3", "model4"}


def test_best_lambda_presets_agree_with_the_sweep():
    """The λ typed in model*_gpc_lam1.yaml is the best λ the claims' sweep found."""
    summary = pd.read_csv(RESULTS / "sweeps" / "gpc_tuning_summary.csv")
    best = [e for e in REGISTRY if e.role == GPC_BEST]
    assert {e.plant for e in best} <= set(summary["plant"])
    for e in best:
        lam = float(compose_config([f"experiment={e.name}"]).controller.lam)
        assert lam == best_lambda_of_summary(summary, e.plant), e.name


def test_best_lambda_rule_on_a_summary():
    summary = pd.DataFrame(
        {
            "plant": ["m"] * 5,
            "lam": [1e-4, 0.1, 1.0, 10.0, 1.0],
            "forgetting": [1.0, 1.0, 1.0, 1.0, 0.98],
            "orders": ["selected"] * 5,
            "median_iae_post": [1.0, 50.0, 30.0, 30.0, 10.0],
        }
    )
    # Table 1's λ (the lowest IAE here) and the forgetting variant do not count; a tie → lower λ
    assert best_lambda_of_summary(summary, "m") == 1.0
    with pytest.raises(KeyError, match="x"):
        best_lambda_of_summary(summary, "x")
