"""Regressions found in review: slow observer roots, bad fixed models, reused
estimators, plant errors and dead-zone timing with dead time."""

from __future__ import annotations

import numpy as np
import pytest

from nlgpc import (
    GPC,
    NLGPC,
    HammersteinPlant,
    Inverter,
    RLSEstimator,
    Tuning,
    compute_metrics,
    run_closed_loop,
)
from nlgpc.plants.cstr import CSTRPlant

W400 = np.where(np.arange(400) // 50 % 2 == 0, 1.0, 0.0)


@pytest.mark.parametrize("T", [(1.0, -0.98), (1.0, -1.7, 0.72)])
def test_finite_memory_equals_parallel_over_a_long_run_with_a_slow_observer(T) -> None:
    """T = 1 − 0.98 q^-1 decays over hundreds of samples: the default 1/T filter
    covers the whole run, so the two predictor forms still agree (method §5, A6)."""
    plant = HammersteinPlant.paper("model2", noise_var=1e-3)
    us = []
    for form in ("finite_memory", "parallel"):
        ctl = NLGPC(plant.structure, Tuning(T=T), Inverter((-100, 100)), predictor=form)
        r = run_closed_loop(
            plant,
            ctl,
            W400,
            rng=np.random.default_rng(3),
            bounds=(-100, 100),
            theta=plant.theta,
        )
        assert not r.unstable
        us.append(r.u)
    assert np.max(np.abs(us[0] - us[1])) < 1e-8


def test_a_short_filter_window_is_an_approximation() -> None:
    """``memory`` truncates the 1/T filter: with a slow T it visibly changes the input."""
    plant = HammersteinPlant.paper("model1", noise_var=1e-3)
    out = {}
    for memory in (None, 20):
        ctl = GPC(plant.structure, Tuning(T=(1.0, -0.98)), (-100, 100), memory=memory)
        r = run_closed_loop(
            plant,
            ctl,
            W400,
            rng=np.random.default_rng(1),
            bounds=(-100, 100),
            theta=plant.theta,
        )
        out[memory] = r.u
    assert np.max(np.abs(out[None] - out[20])) > 1e-3


@pytest.mark.parametrize("T", [(1.0, -1.0), (1.0, -1.5), (1.0, 2.0)])
def test_unstable_observer_is_rejected(T) -> None:
    with pytest.raises(ValueError, match=r"^T: must be stable"):
        Tuning(T=T)


def test_preview_must_be_boolean() -> None:
    with pytest.raises(ValueError, match=r"^preview:"):
        Tuning(preview="no")  # type: ignore[arg-type]


def test_non_finite_fixed_model_is_rejected_before_the_run() -> None:
    plant = HammersteinPlant.paper("model2")
    theta = plant.theta.copy()
    theta[0] = np.nan
    ctl = NLGPC(plant.structure, Tuning(), Inverter((-100, 100)))
    with pytest.raises(ValueError, match=r"^theta:"):
        run_closed_loop(
            plant, ctl, W400[:50], rng=np.random.default_rng(0), bounds=(-100, 100), theta=theta
        )


def test_an_estimator_reused_for_a_second_run_starts_afresh() -> None:
    plant = HammersteinPlant.paper("model2")
    s = plant.structure
    est = RLSEstimator(s.initial_theta())
    runs = []
    for _ in range(2):
        ctl = NLGPC(s, Tuning(), Inverter((-100, 100)))
        runs.append(
            run_closed_loop(
                plant,
                ctl,
                W400[:100],
                rng=np.random.default_rng(0),
                bounds=(-100, 100),
                estimator=est,
            )
        )
    assert np.array_equal(runs[0].y, runs[1].y)
    assert runs[0].counters == runs[1].counters


def test_wrong_estimator_size_is_rejected() -> None:
    plant = HammersteinPlant.paper("model2")
    ctl = NLGPC(plant.structure, Tuning(), Inverter((-100, 100)))
    with pytest.raises(ValueError, match=r"^estimator:"):
        run_closed_loop(
            plant,
            ctl,
            W400[:10],
            rng=np.random.default_rng(0),
            bounds=(-100, 100),
            estimator=RLSEstimator(np.ones(3)),
        )


def test_plant_rejecting_the_input_stops_the_run_without_an_exception() -> None:
    """A negative feed reaches the CSTR: recorded as the reason the run stopped."""
    from nlgpc import ModelStructure, Scaling

    plant = CSTRPlant()
    s = ModelStructure(nA=1, nB=(0,))
    ctl = GPC(s, Tuning(), (-5.0, 5.0))
    theta = np.array([-0.9, 5.0])  # wrong gain sign: drives Fi down through zero
    r = run_closed_loop(
        plant,
        ctl,
        np.full(50, 463.0),
        rng=np.random.default_rng(0),
        bounds=(-4e4, 6e4),
        theta=theta,
        scaling=Scaling(473.0, 1.0, 1e4, 1e4),
    )
    assert r.unstable and "rejected the input" in r.reason
    assert compute_metrics(r)["iae"] == np.inf


def test_hammerstein_reset_needs_a_generator() -> None:
    with pytest.raises(ValueError, match=r"^rng:"):
        HammersteinPlant.paper("model1").reset(42)  # type: ignore[arg-type]


def test_B_must_be_a_list_of_polynomials() -> None:
    with pytest.raises(ValueError, match=r"^B:"):
        HammersteinPlant([1.0], [0.5, 0.2])


def test_dead_zone_reads_the_input_increment_behind_the_dead_time() -> None:
    """With d = 1 the update at t is skipped when |u(t−2) − u(t−3)| < δ (method §4, A8)."""
    plant = HammersteinPlant([1.0, -0.6], [[0.4, 0.1]], d=1, noise_var=1e-3)
    s = plant.structure
    ctl = NLGPC(s, Tuning(N1=2, N2=3), Inverter((-100, 100)))
    delta = 0.05
    r = run_closed_loop(
        plant,
        ctl,
        W400[:150],
        rng=np.random.default_rng(2),
        bounds=(-100, 100),
        estimator=RLSEstimator(s.initial_theta(), dead_zone=delta),
    )
    u = np.r_[np.zeros(3), r.u]  # at rest before t = 0
    t = np.arange(r.u.size)
    du = u[t + 3 - 2] - u[t + 3 - 3]
    assert r.counters["dead_zone_skips"] == int(np.sum(np.abs(du) < delta))
    # the per-sample record says which samples they were
    np.testing.assert_array_equal(r.dead_zone, np.abs(du) < delta)
    du_wrong = u[t + 3 - 1] - u[t + 3 - 2]
    assert int(np.sum(np.abs(du_wrong) < delta)) != r.counters["dead_zone_skips"]


def test_theta_error_is_measured_at_the_end_of_the_run() -> None:
    plant = HammersteinPlant.paper("model2")
    s = plant.structure
    ctl = NLGPC(s, Tuning(), Inverter((-100, 100)))
    r = run_closed_loop(
        plant,
        ctl,
        W400[:200],
        rng=np.random.default_rng(0),
        bounds=(-100, 100),
        estimator=RLSEstimator(s.initial_theta()),
        true_theta=plant.theta,
    )
    m = compute_metrics(r)
    assert m["theta_err"] == pytest.approx(np.linalg.norm(r.theta[-1] - plant.theta))
    assert m["theta_err"] < np.linalg.norm(r.theta[0] - plant.theta)


def test_cubic_branch_respects_a_negative_gain_sign() -> None:
    """x(u) = −(u − 1)³ − u is decreasing everywhere: with gain −1 every u is admissible,
    with gain +1 none is."""
    c = np.array([[1.0, -4.0, 3.0, -1.0]]).T  # −(u−1)³ − u = 1 − 4u + 3u² − u³
    zero = np.zeros(1)
    neg = Inverter((-10.0, 10.0), gain_sign=-1.0)
    ok, a, b = neg.admissible(c, zero, *neg.limits(1))
    assert ok[0] and (a[0], b[0]) == (-10.0, 10.0)
    res = neg.solve(c, np.array([0.5]), zero)
    assert res.fallback[0] == 0 and abs(np.polyval(c[::-1, 0], res.u[0]) - 0.5) < 1e-10
    pos = Inverter((-10.0, 10.0), gain_sign=1.0)
    assert not pos.admissible(c, zero, *pos.limits(1))[0][0]


def test_loop_bounds_must_match_the_controller() -> None:
    """The bounds are given to the controller (controller units) and to the loop (plant
    units): a mismatch would clip silently and hide saturation, so it is refused."""
    plant = HammersteinPlant.paper("model1")
    ctl = NLGPC(plant.structure, Tuning(), Inverter((-1.0, 1.0)))
    with pytest.raises(ValueError, match=r"^bounds:"):
        run_closed_loop(
            plant,
            ctl,
            W400[:10],
            rng=np.random.default_rng(0),
            bounds=(-100, 100),
            theta=plant.theta,
        )
