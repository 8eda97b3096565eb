"""The estimator's health columns and the frozen loop's pole modulus (method §14)."""

from __future__ import annotations

import numpy as np
import pytest

from nlgpc import (
    GPC,
    NLGPC,
    HammersteinPlant,
    Inverter,
    OnlineController,
    RLSEstimator,
    Tuning,
    run_closed_loop,
)
from nlgpc.health import covariance_health, pole_radius, pole_radius_series


def test_covariance_health_matches_numpy_on_P():
    rng = np.random.default_rng(0)
    n, S = 4, 6
    U = np.repeat(np.eye(n)[:, :, None], S, axis=2) + np.triu(rng.normal(size=(n, n, S)).T, 1).T
    U[np.tril_indices(n, -1)] = 0.0
    D = rng.uniform(0.01, 10, size=(n, S))
    trace, cond = covariance_health(U, D)
    for i in range(S):
        P = (U[:, :, i] * D[:, i]) @ U[:, :, i].T
        assert trace[i] == pytest.approx(np.trace(P), rel=1e-12)
        assert cond[i] == pytest.approx(np.linalg.cond(P), rel=1e-8)


def test_gpc_first_order_pole_is_the_hand_derived_root():
    """y(t+1) = a y(t) + b u(t), N1 = N2 = Nu = 1: Δu = −k[(1+a)y(t) − a y(t−1)],
    k = b/(b²+λ), so A Δ R + q⁻¹ B S = 1 − c(1+a) q⁻¹ + c a q⁻² with c = λ/(b²+λ)."""
    for a, b, lam in [(0.8, 0.5, 0.3), (0.95, 0.2, 2.0), (-0.5, 1.0, 0.1)]:
        c = lam / (b * b + lam)
        want = np.max(np.abs(np.roots([1.0, -c * (1 + a), c * a])))
        tn = Tuning(N1=1, N2=1, Nu=1, lam=lam)
        got = pole_radius(np.array([1.0, -a]), np.array([b]), 0, tn, lam, absolute=False)
        assert got == pytest.approx(want, rel=1e-12)


def test_nlgpc_first_order_pole_is_the_hand_derived_root():
    """A y = x(t−1), N1 = N2 = 1, x the decision: ŷ(t+1) = (1+a)y(t) − a y(t−1) + x(t) − x(t−1),
    x(t) = −f/(1+λ) with f the rest; closed with y(t+1) = a y(t) + x(t) it is the
    3-state recursion below, whose eigenvalues are computed here by hand."""
    a, lam = 0.7, 0.5
    g = 1.0 / (1.0 + lam)
    # state (y(t), y(t−1), x(t−1)); x(t) = −g[(1+a)y − a y1 − x1]; y+ = a y + x(t)
    xr = np.array([-g * (1 + a), g * a, g])
    M = np.array([[a + xr[0], xr[1], xr[2]], [1.0, 0.0, 0.0], xr])
    want = np.max(np.abs(np.linalg.eigvals(M)))
    tn = Tuning(N1=1, N2=1, Nu=1, lam=lam)
    got = pole_radius(np.array([1.0, -a]), np.ones(1), 0, tn, lam, absolute=True)
    assert got == pytest.approx(want, rel=1e-12)


def _decay_rate(e: np.ndarray, t1: int, t2: int) -> float:
    """The closed loop's decay per sample: the slope of log|e| through the error's local
    peaks (its envelope) from sample t1 to t2."""
    a = np.abs(e[t1 - 1 : t2 + 2])
    peak = np.flatnonzero((a[1:-1] >= a[:-2]) & (a[1:-1] >= a[2:])) + 1
    slope = np.polyfit(peak, np.log(a[peak]), 1)[0]
    return float(np.exp(slope))


@pytest.mark.parametrize(
    ("kind", "tuning"),
    [
        ("gpc", Tuning(N1=1, N2=4, Nu=1, lam=2.0)),
        ("gpc", Tuning(N1=2, N2=5, Nu=2, lam=3.0, P=(1.0, -0.5))),
        ("nlgpc", Tuning(N1=2, N2=3, Nu=1, lam=0.5)),
        ("nlgpc", Tuning(N1=2, N2=5, Nu=2, lam=1.0)),
    ],
)
def test_pole_radius_is_the_decay_of_the_simulated_loop(kind, tuning):
    """Independent of the matrix: the package's own controller on a noise-free plant equal
    to its model, bounds far away, after a setpoint step; the error decays as ρ^t."""
    if kind == "gpc":
        plant = HammersteinPlant([1.0, -1.5, 0.7], [[1.0, 0.5]], noise_var=0.0, samples=200)
        ctl = GPC(plant.structure, tuning, (-1e6, 1e6))
    else:  # Hammerstein: x = B1 u + B2 u², inverted exactly, so the (y, x) loop is linear
        plant = HammersteinPlant(
            [1.0, -1.5, 0.7], [[1.0, 0.3], [0.2, 0.1]], noise_var=0.0, samples=200
        )
        ctl = NLGPC(plant.structure, tuning, Inverter((-1e6, 1e6)))
    w = np.ones(150)
    res = run_closed_loop(
        plant, ctl, w, rng=np.random.default_rng(0), bounds=(-1e6, 1e6), theta=plant.theta
    )
    assert not res.unstable and res.counters["x_clips"] == 0
    rho = pole_radius_series(ctl, res.theta[:1])[0]
    assert 0.3 < rho < 1.0  # a slow enough loop to measure
    t2 = int(np.log(1e-9) / np.log(rho))  # well above round-off
    e = res.y - res.y[-1]
    assert _decay_rate(e, 15, t2) == pytest.approx(rho, abs=0.01)


def test_pole_radius_flags_an_unstable_design():
    """λ → 0 on a non-minimum-phase B (zero outside the unit circle) cancels that zero:
    the frozen loop is unstable (ρ > 1), and the simulated loop diverges."""
    plant = HammersteinPlant([1.0, -0.5], [[1.0, 1.5]], noise_var=0.0, samples=80)
    tn = Tuning(N1=1, N2=1, Nu=1, lam=1e-6)
    ctl = GPC(plant.structure, tn, (-1e9, 1e9))
    rho = pole_radius_series(ctl, plant.theta[None])[0]
    assert rho > 1.0
    res = run_closed_loop(
        plant, ctl, np.ones(60), rng=np.random.default_rng(0), bounds=(-1e9, 1e9),
        theta=plant.theta,
    )  # fmt: skip
    assert np.max(np.abs(res.u[-10:])) > 1e3


def test_the_loop_records_the_estimators_health():
    plant = HammersteinPlant.paper("model2", samples=101)
    s = plant.structure
    ctl = NLGPC(s, Tuning(), Inverter((-100, 100)))
    est = RLSEstimator(s.initial_theta())
    w = np.repeat([1.0, 0.0], 50)
    res = run_closed_loop(
        plant, ctl, w, rng=np.random.default_rng(3), bounds=(-100, 100), estimator=est
    )
    df = res.to_frame()
    assert list(df.columns[-4:]) == ["p_trace", "p_cond", "dead_zone", "dtheta"]
    np.testing.assert_array_equal(df["dead_zone"].to_numpy(), res.dead_zone.astype(int))
    steps = np.diff(np.vstack([s.initial_theta(), res.theta]), axis=0)
    np.testing.assert_allclose(df["dtheta"], np.linalg.norm(steps, axis=1), rtol=1e-12)
    assert (df["dtheta"][df["dead_zone"] == 1] == 0).all()  # a skipped update moves nothing
    # the trace and condition at sample t are the lone estimator's P after t samples
    on = OnlineController(ctl, bounds=(-100, 100), estimator=est, y_init=0.0)
    y = plant.reset(np.random.default_rng(3))
    for t in range(60):
        if t:
            y = plant.step(on.u)
        on.step(y, w[t], w[np.minimum(np.arange(t + 1, t + 4), w.size - 1)])
    assert df["p_trace"][59] == pytest.approx(np.trace(on.covariance), rel=1e-12)
    assert df["p_cond"][59] == pytest.approx(np.linalg.cond(on.covariance), rel=1e-6)
    # a batch records the condition numbers only when asked (an SVD per member and sample)
    assert np.isfinite(res.p_cond).all()


def test_fixed_model_and_nmpc_have_nan_health():
    plant = HammersteinPlant.paper("model1", samples=31)
    s = plant.structure
    ctl = NLGPC(s, Tuning(), Inverter((-100, 100)))
    res = run_closed_loop(
        plant, ctl, np.ones(30), rng=np.random.default_rng(0), bounds=(-100, 100),
        theta=plant.theta,
    )  # fmt: skip
    df = res.to_frame()
    assert df["p_trace"].isna().all() and df["p_cond"].isna().all()
    assert (df["dtheta"] == 0).all() and (df["dead_zone"] == 0).all()
    nm = pole_radius_series(object(), res.theta)
    assert np.isnan(nm).all()


def test_covariance_health_of_non_finite_factors_is_nan_not_an_error():
    U = np.repeat(np.eye(2)[:, :, None], 3, axis=2)
    D = np.array([[1.0, np.nan, 2.0], [1.0, 1.0, 0.0]])
    trace, cond = covariance_health(U, D)
    assert trace[0] == 2.0 and cond[0] == 1.0
    assert np.isnan(cond[1]) and np.isnan(cond[2])  # non-finite; singular
