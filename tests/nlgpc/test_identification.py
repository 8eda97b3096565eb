"""Tests of nlgpc.identification: ARX fits and the CARMA order selection (method §8, A15)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.signal import lfilter

from nlgpc.identification import (
    arx_regressors,
    fit_arx,
    free_run,
    identification_input,
    operating_range,
    select_orders,
    simulate_open_loop,
)
from nlgpc.plants import PAPER_MODELS, HammersteinPlant
from nlgpc.structure import History, ModelStructure

# Model 1 (method §2.1, Table 1): A = 1 + 0.0220 q^-1 − 0.7991 q^-2, B = 0.0290 + 0.0269 q^-1.
THETA_MODEL1 = np.array([0.0220, -0.7991, 0.0290, 0.0269])
GAIN_MODEL1 = 0.0559 / 0.2229  # B(1)/A(1) ≈ 0.2508 (method §2.1)


def _model1_data(noise_var: float = 0.0, seed: int = 0, samples: int = 400):
    plant = HammersteinPlant.paper("model1", noise_var=noise_var)
    rng = np.random.default_rng(seed)
    u = identification_input(rng, samples, -1.0, 5.0)
    return u, simulate_open_loop(plant, u, rng)


def _run_lengths(u: np.ndarray) -> np.ndarray:
    change = np.flatnonzero(np.diff(u) != 0.0) + 1
    edges = np.concatenate([[0], change, [u.size]])
    return np.diff(edges)


# ------------------------------------------------------------ closed forms
def test_fit_arx_recovers_model1_noise_free():
    u, y = _model1_data()
    theta = fit_arx(y, u, 2, 1)
    np.testing.assert_allclose(theta, THETA_MODEL1, rtol=0, atol=1e-8)


def test_free_run_reproduces_model1_noise_free():
    u, y = _model1_data()
    yhat = free_run(THETA_MODEL1, 2, 1, u, y)
    np.testing.assert_allclose(yhat, y, rtol=0, atol=1e-12)
    yfit = free_run(fit_arx(y, u, 2, 1), 2, 1, u, y)
    np.testing.assert_allclose(yfit, y, rtol=0, atol=1e-9)


def test_free_run_matches_lfilter():
    """A ŷ = q^-(d+1) B u from rest, as scipy.signal.lfilter computes it."""
    rng = np.random.default_rng(3)
    u = rng.uniform(-1.0, 1.0, 200)
    a, b, d = np.array([-0.5, 0.1, 0.05]), np.array([0.3, -0.2]), 2
    ref = lfilter(np.concatenate([np.zeros(d + 1), b]), np.concatenate([[1.0], a]), u)
    theta = np.concatenate([a, b])
    np.testing.assert_allclose(free_run(theta, 3, 1, u, ref, d=d), ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fit_arx(ref, u, 3, 1, d=d), theta, rtol=0, atol=1e-10)


def test_arx_regressors_match_model_structure():
    """The vectorised Φ equals ModelStructure.regressor row by row (θ layout shared with GPC)."""
    u, y = _model1_data(noise_var=1e-3, samples=60)
    nA, nB, d = 3, 2, 1
    Phi = arx_regressors(y, u, nA, nB, d)
    s = ModelStructure(nA, (nB,), d=d)
    h = History(u.size, s.max_lag)
    h.y[h.pad : h.pad + u.size], h.u[h.pad : h.pad + u.size] = y, u
    L = max(nA, d + 1 + nB)
    for row, t in enumerate(range(L, u.size)):
        np.testing.assert_array_equal(Phi[row], s.regressor(h.y, h.u, h.index(t)))


def test_simulate_open_loop_is_plant_stepping():
    plant = HammersteinPlant.paper("model2")
    u = np.linspace(-1.0, 2.0, 30)
    y = simulate_open_loop(plant, u, np.random.default_rng(7))
    ref = [plant.reset(np.random.default_rng(7))]
    ref += [plant.step(float(v)) for v in u[:-1]]
    np.testing.assert_array_equal(y, ref)


# ------------------------------------------------------------ input design
def test_identification_input_levels_and_holds():
    u = identification_input(np.random.default_rng(1), 2000, -0.5, 2.0, min_hold=3, max_hold=9)
    assert u.shape == (2000,)
    assert u.min() >= -0.5 and u.max() <= 2.0
    runs = _run_lengths(u)
    assert runs[:-1].min() >= 3 and runs.max() <= 9  # the last run may be cut
    assert set(runs[:-1]) == set(range(3, 10))
    again = identification_input(np.random.default_rng(1), 2000, -0.5, 2.0, min_hold=3, max_hold=9)
    np.testing.assert_array_equal(u, again)


def test_operating_range_model1_is_linear_gain():
    u_lo, u_hi = operating_range(HammersteinPlant.paper("model1"), -0.2, 1.2)
    np.testing.assert_allclose([u_lo, u_hi], np.array([-0.2, 1.2]) / GAIN_MODEL1, rtol=1e-12)
    np.testing.assert_allclose([u_lo, u_hi], np.array([-0.2, 1.2]) / 0.2508, rtol=1e-4)


def test_operating_range_model2_hits_outputs():
    plant = HammersteinPlant.paper("model2")
    u_lo, u_hi = operating_range(plant, -0.1, 1.2)
    assert u_lo < 0.0 < u_hi
    assert abs(plant.steady_state_output(u_lo) - -0.1) < 1e-8
    assert abs(plant.steady_state_output(u_hi) - 1.2) < 1e-8
    # on the right-gain branch: above the vertex u = −B1(1)/(2 B2(1))
    assert u_lo > -0.0559 / (2 * 0.0240)


def test_operating_range_model2_clips_at_branch_start():
    """Model 2 never settles below −0.146: −0.2 is clipped to the vertex of its curve."""
    plant = HammersteinPlant.paper("model2")
    u_lo, _ = operating_range(plant, -0.2, 1.2)
    vertex = -0.0559 / (2 * 0.0240)
    assert abs(u_lo - vertex) < 1e-6
    with pytest.raises(ValueError, match=r"^y_low: "):
        operating_range(plant, -0.2, 1.2, clip=False)


def test_operating_range_model4_stops_before_pole():
    """Model 4's steady state y = N(u)/(A(1) − B_bl(1) u) has a pole at u ≈ 9.29."""
    plant = HammersteinPlant.paper("model4")
    u_lo, u_hi = operating_range(plant, -0.1, 5.0)
    assert u_hi < 0.2229 / 0.0240
    assert abs(plant.steady_state_output(u_lo) - -0.1) < 1e-8
    assert abs(plant.steady_state_output(u_hi) - 5.0) < 1e-8


# ------------------------------------------------------------ order selection
def _check_rule(table: pd.DataFrame, tolerance: float = 0.02) -> None:
    assert table["selected"].sum() == 1
    sel = table[table["selected"]].iloc[0]
    best = table["score"].min()
    within = table[table["score"] <= (1 + tolerance) * best]
    assert sel.name in within.index
    assert sel["n_params"] == within["n_params"].min()
    assert sel["score"] == within[within["n_params"] == sel["n_params"]]["score"].min()


def test_select_orders_model1_noise_free_picks_true_order():
    """The true order fits exactly; every lower order leaves an error ≫ rounding."""
    best, table = select_orders(
        HammersteinPlant.paper("model1", noise_var=0.0), np.random.default_rng(0)
    )
    assert best == (2, 1)
    lower = table[table["n_params"] < 4]
    assert lower["score"].min() > 1e-5
    assert table.loc[table["selected"], "score"].iloc[0] < 1e-12


def test_select_orders_uses_the_plant_dead_time():
    """Model 1 with d = 2: the candidates carry the delay, so the true order fits exactly;
    fitted with d = 0 instead, the same order cannot."""
    A, B = PAPER_MODELS["model1"]["A"], PAPER_MODELS["model1"]["B"]
    plant = HammersteinPlant(A, B, d=2, noise_var=0.0)
    best, table = select_orders(plant, np.random.default_rng(0))
    assert best == (2, 1)
    assert table.loc[table["selected"], "score"].iloc[0] < 1e-12
    _, table0 = select_orders(plant, np.random.default_rng(0), d=0)
    assert table0.set_index(["nA", "nB"]).loc[(2, 1), "score"] > 1e-3


def test_select_orders_model1_noisy_picks_true_order():
    best, table = select_orders(HammersteinPlant.paper("model1"), np.random.default_rng(0))
    assert best == (2, 1)
    _check_rule(table)


@pytest.mark.parametrize("model", ["model2", "model3"])
def test_select_orders_table_hammerstein(model):
    plant = HammersteinPlant.paper(model)
    best, table = select_orders(plant, np.random.default_rng(0))
    assert len(table) == 16
    assert list(table.columns) == ["nA", "nB", "n_params", "fit_rms", "score", "selected"]
    assert np.all(np.isfinite(table["score"])) and np.all(table["score"] > 0)
    assert np.all(table["n_params"] == table["nA"] + table["nB"] + 1)
    _check_rule(table)
    sel = table[table["selected"]].iloc[0]
    assert best == (sel["nA"], sel["nB"])
    best2, table2 = select_orders(plant, np.random.default_rng(0))
    assert best2 == best
    pd.testing.assert_frame_equal(table, table2)
    _, table3 = select_orders(plant, np.random.default_rng(1))
    assert not np.allclose(table["score"], table3["score"])


# ------------------------------------------------------------ argument checks
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"nA_range": ()}, "nA_range"),
        ({"nB_range": []}, "nB_range"),
        ({"nA_range": (1, -1)}, r"nA_range\[1\]"),
        ({"samples": 10}, "samples"),
        ({"tolerance": -0.01}, "tolerance"),
        ({"y_range": (1.2, -0.2)}, "y_range"),
    ],
)
def test_select_orders_rejects(kwargs, name):
    with pytest.raises(ValueError, match=f"^{name}: "):
        select_orders(HammersteinPlant.paper("model1"), np.random.default_rng(0), **kwargs)


def test_other_functions_reject():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match=r"^high: "):
        identification_input(rng, 10, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"^min_hold: "):
        identification_input(rng, 10, 0.0, 1.0, min_hold=0)
    with pytest.raises(ValueError, match=r"^max_hold: "):
        identification_input(rng, 10, 0.0, 1.0, min_hold=5, max_hold=4)
    with pytest.raises(ValueError, match=r"^rng: "):
        identification_input(0, 10, 0.0, 1.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^y: "):
        fit_arx(np.zeros(5), np.zeros(5), 2, 2)
    with pytest.raises(ValueError, match=r"^u: "):
        fit_arx(np.zeros(50), np.zeros(49), 2, 1)
    with pytest.raises(ValueError, match=r"^theta: "):
        free_run(np.zeros(3), 2, 1, np.zeros(10), np.zeros(10))
    with pytest.raises(ValueError, match=r"^y_high: "):
        operating_range(HammersteinPlant.paper("model1"), 1.0, 0.0)
