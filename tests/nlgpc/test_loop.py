"""Tests of the closed loop (method §9), its Result and the per-run metrics (method §13)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nlgpc import (
    GPC,
    NLGPC,
    CSTRPlant,
    HammersteinPlant,
    Inverter,
    ModelStructure,
    Result,
    RLSEstimator,
    Scaling,
    StepRecord,
    Tuning,
    compute_metrics,
    run_closed_loop,
)
from nlgpc.metrics import OffsetWindow, segments
from nlgpc.plants.cstr import feed_minimum

BOUNDS = (-100.0, 100.0)
W = np.r_[np.ones(50), np.zeros(50), np.ones(50), np.zeros(50)]


class ConstantController:
    """A trivial controller holding one input (controller units): for runaway tests."""

    def __init__(self, u: float, bounds: tuple[float, float] = BOUNDS) -> None:
        self.structure = ModelStructure(nA=1, nB=(0,))
        self.tuning = Tuning()
        self.pad_needed = 5
        self.bounds = bounds  # controller units
        self.u_c = u

    def reset(self, history) -> None:
        self.yhat = np.zeros(self.tuning.N2 - self.tuning.N1 + 1)

    def step(self, t: int, theta, w) -> StepRecord:
        return StepRecord(self.u_c, self.u_c, self.yhat)


def _adaptive_run(seed: int) -> Result:
    plant = HammersteinPlant.paper("model2", noise_var=1e-3)
    s = plant.structure
    ctl = NLGPC(s, Tuning(), Inverter(BOUNDS))
    est = RLSEstimator(s.initial_theta())
    return run_closed_loop(
        plant,
        ctl,
        W,
        rng=np.random.default_rng(seed),
        bounds=BOUNDS,
        estimator=est,
        true_theta=plant.theta,
    )


# --- reproducibility ------------------------------------------------------------------------


def test_same_seed_gives_bit_identical_runs() -> None:
    a, b = _adaptive_run(11).to_frame(), _adaptive_run(11).to_frame()
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_another_seed_gives_other_noise() -> None:
    a, b = _adaptive_run(11), _adaptive_run(12)
    assert a.y[0] != b.y[0]  # y(0) is pure noise
    assert np.abs(a.y - b.y).max() > 1e-3


# --- instability is detected and recorded ----------------------------------------------------


def _assert_flagged(res: Result, m: dict[str, float]) -> None:
    assert res.unstable
    assert res.unstable_at >= 0 and res.unstable_at < res.samples
    assert res.reason
    assert res.y.size == res.unstable_at  # the run stops where it left the envelope
    assert m["iae"] == np.inf and m["ise"] == np.inf
    assert m["unstable"] == 1.0 and m["unstable_at"] == res.unstable_at
    nan_keys = [k for k, v in m.items() if not isinstance(v, str) and np.isnan(v)]
    assert nan_keys in ([], ["theta_err"])


def test_wrong_sign_model_diverges_and_is_flagged() -> None:
    # GPC with model 1's structure and the gain sign flipped, on model 2: positive feedback
    plant = HammersteinPlant.paper("model2", noise_var=1e-3)
    m1 = HammersteinPlant.paper("model1")
    theta = m1.theta.copy()
    theta[2:] *= -1.0
    ctl = GPC(m1.structure, Tuning(), BOUNDS)
    res = run_closed_loop(plant, ctl, W, rng=np.random.default_rng(0), bounds=BOUNDS, theta=theta)
    m = compute_metrics(res)
    _assert_flagged(res, m)
    assert "envelope" in res.reason
    assert np.isnan(m["theta_err"])  # no true θ given


def test_cstr_runaway_below_the_feed_minimum_is_recorded() -> None:
    plant = CSTRPlant()
    _, fi_min = feed_minimum(plant.params)
    scaling = Scaling(y_offset=473.0, u_offset=1e4, u_scale=1e4)  # A12
    fi = 0.9 * fi_min  # no steady state: the reactor runs away
    ctl = ConstantController(float(scaling.u_to(fi)), bounds=(-1.0, 4.0))
    res = run_closed_loop(
        plant,
        ctl,
        np.full(200, 473.0),
        rng=np.random.default_rng(0),
        bounds=(0.0, 5e4),  # the lower bound relaxed below Fi_min
        theta=np.zeros(2),
        scaling=scaling,
        u_init=plant.initial_input,
    )
    m = compute_metrics(res)
    _assert_flagged(res, m)
    alone = CSTRPlant()  # the same feed held on the plant by itself: where it runs away
    alone.reset(np.random.default_rng(0))
    while not alone.runaway:
        alone.step(fi)
    assert res.unstable_at == alone.runaway_sample
    assert "envelope" in res.reason
    np.testing.assert_allclose(res.u, fi, rtol=1e-12)  # plant units in the Result
    assert np.all(np.diff(res.y) > 0)  # heating up all the way


def test_cstr_at_the_lower_bound_does_not_run_away() -> None:
    # inside the stated bounds a runaway is impossible (method §2.2)
    plant = CSTRPlant()
    scaling = Scaling(y_offset=473.0, u_offset=1e4, u_scale=1e4)
    res = run_closed_loop(
        plant,
        ConstantController(0.0, bounds=(0.0, 4.0)),  # Fi = 1e4, the lower bound
        np.full(200, 473.0),
        rng=np.random.default_rng(0),
        bounds=(1e4, 5e4),
        theta=np.zeros(2),
        scaling=scaling,
        u_init=plant.initial_input,
    )
    assert not res.unstable and res.y.size == 200
    assert res.y[-1] == pytest.approx(473.6, abs=0.1)  # the stable steady state at 1e4 kg/h
    assert res.counters["saturated"] == 200


def test_non_finite_input_is_caught() -> None:
    plant = HammersteinPlant.paper("model1", noise_var=0.0)
    res = run_closed_loop(
        plant,
        ConstantController(float("nan")),
        W,
        rng=np.random.default_rng(0),
        bounds=BOUNDS,
        theta=np.zeros(2),
    )
    assert res.unstable and res.unstable_at == 0 and "non-finite" in res.reason
    # a run stopped at t = 0 has no samples: its metrics are still explicit, not NaN
    _assert_flagged(res, compute_metrics(res))
    assert segments(res.w) == []


# --- Result and Scaling -------------------------------------------------------------------------


def test_to_frame_columns_and_rows() -> None:
    res = _adaptive_run(3)
    df = res.to_frame()
    names = HammersteinPlant.paper("model2").structure.param_names
    expect = ["t", "w", "y", "u", "x", "yhat_2", "yhat_3"] + [f"theta_{n}" for n in names]
    expect += ["p_trace", "p_cond", "dead_zone", "dtheta"]  # the estimator's health (§14)
    assert list(df.columns) == expect
    assert len(df) == W.size
    np.testing.assert_array_equal(df["t"], np.arange(W.size))
    np.testing.assert_array_equal(df["y"], res.y)
    np.testing.assert_array_equal(df["yhat_3"], res.yhat[:, 1])
    np.testing.assert_array_equal(df["theta_b2_0"], res.theta[:, names.index("b2_0")])
    assert not df.isna().to_numpy().any()


def test_scaling_round_trips() -> None:
    sc = Scaling(y_offset=473.0, y_scale=2.5, u_offset=1e4, u_scale=1e4)
    rng = np.random.default_rng(0)
    v = rng.uniform(-1e5, 1e5, 50)
    np.testing.assert_allclose(sc.u_from(sc.u_to(v)), v, rtol=1e-14, atol=1e-9)
    np.testing.assert_allclose(sc.y_to(473.0 + 2.5 * v), v, rtol=1e-12)
    assert sc.u_to(1e4) == 0.0 and sc.u_to(2e4) == 1.0
    with pytest.raises(ValueError, match=r"^y_scale:"):
        Scaling(y_scale=0.0)
    with pytest.raises(ValueError, match=r"^u_scale:"):
        Scaling(u_scale=-1.0)


def test_loop_records_plant_units() -> None:
    plant = CSTRPlant()
    scaling = Scaling(y_offset=473.0, u_offset=1e4, u_scale=1e4)
    ctl = ConstantController(0.5, bounds=(0.0, 4.0))
    res = run_closed_loop(
        plant,
        ctl,
        np.full(20, 473.0),
        rng=np.random.default_rng(0),
        bounds=(1e4, 5e4),
        theta=np.zeros(2),
        scaling=scaling,
        u_init=plant.initial_input,
    )
    np.testing.assert_array_equal(res.u, 1.5e4)  # plant units
    np.testing.assert_array_equal(res.x, 0.5)  # controller units
    assert res.y[0] == 473.0 and res.y[-1] < 473.0  # more feed: cooler


def test_loop_rejects_bad_arguments() -> None:
    plant = HammersteinPlant.paper("model1")
    s = plant.structure
    ctl = NLGPC(s, Tuning(), Inverter(BOUNDS))
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match=r"^estimator:"):
        run_closed_loop(plant, ctl, W, rng=rng, bounds=BOUNDS)
    with pytest.raises(ValueError, match=r"^estimator:"):
        run_closed_loop(
            plant, ctl, W, rng=rng, bounds=BOUNDS, theta=plant.theta,
            estimator=RLSEstimator(s.initial_theta()),
        )  # fmt: skip
    with pytest.raises(ValueError, match=r"^theta:"):
        run_closed_loop(plant, ctl, W, rng=rng, bounds=BOUNDS, theta=np.zeros(3))
    with pytest.raises(ValueError, match=r"^w:"):
        run_closed_loop(plant, ctl, [], rng=rng, bounds=BOUNDS, theta=plant.theta)
    with pytest.raises(ValueError, match=r"^bounds"):
        run_closed_loop(plant, ctl, W, rng=rng, bounds=(1.0, -1.0), theta=plant.theta)


def test_saturation_is_counted() -> None:
    plant = HammersteinPlant.paper("model1", noise_var=0.0)
    bounds = (-0.5, 0.5)  # far too narrow for a unit setpoint (gain 0.25)
    res = run_closed_loop(
        plant,
        GPC(plant.structure, Tuning(), bounds),
        W,
        rng=np.random.default_rng(0),
        bounds=bounds,
        theta=plant.theta,
    )
    assert res.u.min() >= -0.5 and res.u.max() <= 0.5
    n_sat = int(np.sum((res.u <= -0.5) | (res.u >= 0.5)))
    assert n_sat > 50
    assert res.counters["saturated"] == n_sat
    assert compute_metrics(res)["sat_frac"] == pytest.approx(n_sat / W.size)


# --- metrics on hand-made results -------------------------------------------------------------


def _result(w, y, u=None, *, bounds=(-1.0, 1.0), horizon=(2, 3), unstable_at=-1) -> Result:
    n = len(y)
    u = np.zeros(n) if u is None else np.asarray(u, dtype=float)
    return Result(
        t=np.arange(n),
        w=np.asarray(w, dtype=float)[:n],
        y=np.asarray(y, dtype=float),
        u=u,
        x=u.copy(),
        yhat=np.zeros((n, horizon[1] - horizon[0] + 1)),
        theta=np.zeros((n, 1)),
        param_names=["a1"],
        horizon=horizon,
        samples=len(w),
        unstable=unstable_at >= 0,
        unstable_at=unstable_at,
        reason="hand-made" if unstable_at >= 0 else "",
        bounds=bounds,
    )


def test_iae_and_ise_closed_forms() -> None:
    rng = np.random.default_rng(0)
    w = np.repeat([1.0, 0.0, 1.0], 20)
    e = rng.normal(size=w.size)
    m = compute_metrics(_result(w, w - e))
    assert m["iae"] == pytest.approx(np.abs(e).sum(), rel=1e-14)
    assert m["ise"] == pytest.approx((e**2).sum(), rel=1e-14)


def test_segments_and_offset_windows() -> None:
    w = np.r_[np.ones(50), np.zeros(50), np.ones(50)]
    assert segments(w) == [(0, 50), (50, 100), (100, 150)]
    win = OffsetWindow.for_loop(N2=3, d=0, preview=True)
    assert win.span(0, 50, 150) == (38, 48)
    assert win.span(100, 150, 150) == (140, 150)  # the last segment runs to the end
    t = np.arange(150.0)
    e = 1e-3 * t  # distinct error per sample: each window's mean identifies the window
    res = _result(w, w - e)

    def offsets(stops):
        return [1e-3 * (s - 5.5) for s in stops]  # mean of t over [s − 10, s)

    # N2 = 3, d = 0, preview: each window ends N2 − d − 1 = 2 samples before the change
    m = compute_metrics(res, d=0, preview=True)
    expect = offsets([48, 98, 150])
    assert m["max_abs_offset"] == pytest.approx(max(expect), rel=1e-12)
    assert m["mean_abs_offset"] == pytest.approx(np.mean(expect), rel=1e-12)
    # d = 1: one sample before the change
    m = compute_metrics(res, d=1, preview=True)
    assert m["mean_abs_offset"] == pytest.approx(np.mean(offsets([49, 99, 150])), rel=1e-12)
    # no preview: right up to the change
    m = compute_metrics(res, d=0, preview=False)
    assert m["mean_abs_offset"] == pytest.approx(np.mean(offsets([50, 100, 150])), rel=1e-12)


def test_overshoot_and_settling() -> None:
    w = np.r_[np.zeros(50), np.ones(50)]
    y = w.copy()
    k = np.arange(50)
    y[50:] = 1.0 + 0.2 * 0.4**k  # 20 % overshoot, inside the 5 % band from k = 2 on
    m = compute_metrics(_result(w, y))
    assert m["max_overshoot"] == pytest.approx(0.2, rel=1e-12)
    assert m["max_settling"] == 2.0


def test_sat_frac_and_input_metrics() -> None:
    w = np.zeros(10)
    u = np.array([1.0, -1.0, 0.3, 1.0 - 1e-12, 0.0, 0.2, -0.5, 0.9, -1.0, 0.1])
    m = compute_metrics(_result(w, w, u))
    assert m["sat_frac"] == pytest.approx(4 / 10)  # ±1 and 1 − 1e-12 (within tolerance)
    assert m["max_abs_u"] == 1.0
    assert m["tv_u"] == pytest.approx(np.abs(np.diff(u)).sum())


def test_unstable_hand_made_result_has_infinite_errors() -> None:
    w = np.r_[np.ones(50), np.zeros(50)]
    res = _result(w, np.ones(30), unstable_at=30)
    m = compute_metrics(res)
    _assert_flagged(res, m)
    assert m["samples_run"] == 30.0
