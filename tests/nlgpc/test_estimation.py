"""Tests of nlgpc.estimation: UD-form RLS against its closed forms (method §4)."""

from __future__ import annotations

import numpy as np
import pytest

from nlgpc.estimation import RLSEstimator, Update, ud_update
from tests.oracles import bierman_update, covariance_update

# Paper model parameters (method §2.1, Table 1): A = 1 + 0.0220 q^-1 - 0.7991 q^-2.
A_COEF = [0.0220, -0.7991]


def _ud_to_p(U: np.ndarray, D: np.ndarray) -> np.ndarray:
    return (U * D) @ U.T


def _simulate_arx(model: int, n_samples: int, rng: np.random.Generator, *, offset: float = 0.0):
    """Noise-free paper model ``model`` (1-4) under a random uniform input in [-2, 2].

    Returns the regressors Φ (one row per sample, zero initial conditions), the
    outputs y and the true θ. Model 1 is returned with an optional constant
    output offset ``c``: ``y(t) = φ(t)^T θ + c``.
    """
    u = rng.uniform(-2.0, 2.0, n_samples)
    y = np.zeros(n_samples)
    p = np.zeros(n_samples)  # bilinear signal p(t) = u(t-1) y(t-1)  (A5: ℓ = 0)
    rows = []

    def lag(sig: np.ndarray, t: int, k: int) -> float:
        return float(sig[t - k]) if t >= k else 0.0

    for t in range(n_samples):
        y1, y2 = lag(y, t, 1), lag(y, t, 2)
        u1, u2, u3 = lag(u, t, 1), lag(u, t, 2), lag(u, t, 3)
        if model == 1:
            phi = [-y1, -y2, u1, u2]
            theta = [*A_COEF, 0.0290, 0.0269]
        elif model == 2:
            phi = [-y1, -y2, u1, u2, u1**2, u2**2]
            theta = [*A_COEF, 0.0290, 0.0269, 0.0210, 0.0030]
        elif model == 3:
            phi = [-y1, -y2, u1, u2, u3, u1**2, u2**2, u3**2]
            theta = [*A_COEF, 0.0290, 0.0269, 0.0156, 0.0210, 0.0030, 0.0023]
        else:
            p[t] = u1 * y1
            phi = [-y1, -y2, u1, u2, u1**2, u2**2, p[t], lag(p, t, 1)]
            theta = [*A_COEF, 0.0290, 0.0269, 0.0230, 0.0012, 0.0210, 0.0030]
        y[t] = np.dot(phi, theta) + offset
        rows.append(phi)
    return np.array(rows), y, np.array(theta)


def _paper_theta0(theta: np.ndarray, lead_idx: list[int]) -> np.ndarray:
    """A10: the leading coefficient of each input power is 1, all others 1e-3."""
    theta0 = np.full(theta.size, 1e-3)
    theta0[lead_idx] = 1.0
    return theta0


# --- two formulations agree ------------------------------------------------------------


@pytest.mark.parametrize("lam", [1.0, 0.98])
@pytest.mark.parametrize("n", [1, 3, 6, 12])
def test_ud_update_equals_covariance_form(n: int, lam: float) -> None:
    rng = np.random.default_rng(100 + n)
    U, D, theta_ud = np.eye(n), np.full(n, 10.0), rng.standard_normal(n)
    P, theta_cov = np.eye(n) * 10.0, theta_ud.copy()
    for _ in range(200):
        phi, y = rng.standard_normal(n), float(rng.standard_normal())
        U, D, theta_ud = ud_update(U, D, theta_ud, phi, y, lam)
        P, theta_cov = covariance_update(P, theta_cov, phi, y, lam)
        P_ud = _ud_to_p(U, D)
        scale = np.abs(P).max()
        assert np.abs(P_ud - P).max() <= 1e-10 * scale
        assert np.abs(theta_ud - theta_cov).max() <= 1e-10
    # U stays unit upper triangular
    assert np.array_equal(np.diag(U), np.ones(n))
    assert np.array_equal(np.tril(U, -1), np.zeros((n, n)))


def test_ud_update_does_not_mutate_inputs() -> None:
    rng = np.random.default_rng(7)
    n = 4
    U = np.triu(rng.standard_normal((n, n)), 1) + np.eye(n)
    D = rng.uniform(0.5, 2.0, n)
    theta, phi = rng.standard_normal(n), rng.standard_normal(n)
    copies = [a.copy() for a in (U, D, theta, phi)]
    U2, D2, theta2 = ud_update(U, D, theta, phi, 0.3, 0.99)
    for a, c in zip((U, D, theta, phi), copies, strict=True):
        assert np.array_equal(a, c)
    assert not np.array_equal(D2, D) and not np.array_equal(theta2, theta)
    P = _ud_to_p(U, D)
    P_ref, theta_ref = covariance_update(P, theta, phi, 0.3, 0.99)
    assert np.allclose(_ud_to_p(U2, D2), P_ref, rtol=0, atol=1e-12)
    assert np.allclose(theta2, theta_ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("n", [1, 4, 8])
def test_members_update_is_each_members_bierman_update(n: int) -> None:
    """S estimates at once (members on the last axis, one forgetting factor each) equal
    Bierman's update written for one estimate with matrix products, member by member."""
    rng = np.random.default_rng(20 + n)
    S = 7
    U = np.triu(rng.standard_normal((S, n, n)), 1) + np.eye(n)
    D = rng.uniform(0.5, 2.0, (S, n))
    theta, phi, y = rng.standard_normal((S, n)), rng.standard_normal((S, n)), rng.standard_normal(S)
    ff = rng.uniform(0.95, 1.0, S)
    Ub, Db, thb = ud_update(np.moveaxis(U, 0, 2), D.T, theta.T, phi.T, y, ff)
    for i in range(S):
        Ui, Di, thi = bierman_update(U[i], D[i], theta[i], phi[i], float(y[i]), float(ff[i]))
        np.testing.assert_allclose(Ub[:, :, i], Ui, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(Db[:, i], Di, rtol=1e-13)
        np.testing.assert_allclose(thb[:, i], thi, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("incremental", [False, True])
def test_members_follow_the_scalar_estimator_including_rejections(incremental: bool) -> None:
    """Applied, dead-zone, warm-up and rejected updates, the counters and the first trouble
    of each member are those of the loop-by-loop estimator (tests/oracles.py)."""
    from nlgpc.estimation import RLSMembers
    from tests.oracles import ScalarRLS

    rng = np.random.default_rng(4)
    n, S, T = 3, 6, 60
    est = RLSEstimator(np.zeros(n), dead_zone=0.2, D_max=1e6, incremental=incremental)
    members = RLSMembers(est, None, S)
    oracles = [ScalarRLS(np.zeros(n), dead_zone=0.2, D_max=1e6, incremental=incremental)
               for _ in range(S)]  # fmt: skip
    for t in range(T):
        phi = rng.standard_normal((n, S)) * np.where(t % 17 == 5, 1e5, 1.0)
        y, du = rng.standard_normal(S), rng.uniform(-1, 1, S)
        if t == 30:
            phi[0, 2] = np.nan
        status = members.update(phi, y, du, np.ones(S, dtype=bool))
        for i in range(S):
            assert status[i] == oracles[i].apply(phi[:, i], float(y[i]), float(du[i])), (t, i)
    for i, o in enumerate(oracles):
        np.testing.assert_allclose(members.theta[:, i], o.theta, rtol=1e-9)
        assert members.trouble[i] == o.trouble
        assert (members.n_updates[i], members.n_dead_zone[i], members.n_rejected[i]) == (
            o.updates,
            o.skips,
            o.rejected,
        )
    assert members.n_rejected.sum() > 0 and members.n_dead_zone.sum() > 0


def test_inactive_members_keep_their_state_uncounted() -> None:
    from nlgpc.estimation import RLSMembers

    est = RLSEstimator(np.zeros(2), dead_zone=0.0)
    m = RLSMembers(est, None, 3)
    active = np.array([True, False, True])
    status = m.update(np.ones((2, 3)), np.ones(3), np.ones(3), active)
    assert list(status) == [Update.APPLIED, Update.INACTIVE, Update.APPLIED]  # not REJECTED
    inc = RLSMembers(RLSEstimator(np.zeros(2), incremental=True), None, 2)
    first = inc.update(np.ones((2, 2)), np.ones(2), np.ones(2), np.array([True, False]))
    assert list(first) == [Update.WARM_UP, Update.INACTIVE]
    np.testing.assert_array_equal(m.theta[:, 1], [0.0, 0.0])
    assert list(m.n_updates) == [1, 0, 1] and list(m.n_rejected) == [0, 0, 0]


def test_estimator_equals_pure_function() -> None:
    rng = np.random.default_rng(3)
    n = 5
    theta0 = rng.standard_normal(n)
    est = RLSEstimator(theta0, P0=50.0, forgetting=0.99, dead_zone=0.0)
    U, D, theta = np.eye(n), np.full(n, 50.0), theta0.copy()
    for _ in range(100):
        phi, y = rng.standard_normal(n), float(rng.standard_normal())
        assert est.update(phi, y, du=0.0)
        U, D, theta = ud_update(U, D, theta, phi, y, 0.99)
    assert np.array_equal(est.theta, theta)
    assert np.array_equal(est.U, U) and np.array_equal(est.D, D)
    assert np.array_equal(est.covariance, _ud_to_p(U, D))
    assert est.n_updates == 100 and est.n_rejected == 0 and est.trouble is None


# --- closed forms -------------------------------------------------------------------------


def test_rls_equals_regularised_batch_least_squares() -> None:
    rng = np.random.default_rng(11)
    n, N, P0 = 4, 100, 1e4
    theta0 = rng.standard_normal(n)
    Phi = rng.standard_normal((N, n))
    y = Phi @ np.array([1.0, -0.5, 0.25, 2.0]) + 0.1 * rng.standard_normal(N)
    est = RLSEstimator(theta0, P0=P0, forgetting=1.0, dead_zone=0.0)
    for t in range(N):
        est.update(Phi[t], y[t], du=1.0)
    # theta_batch = (Φ^T Φ + I/P0)^-1 (Φ^T y + theta0/P0): RLS is exactly this regularised LS
    info = Phi.T @ Phi + np.eye(n) / P0
    theta_batch = np.linalg.solve(info, Phi.T @ y + theta0 / P0)
    assert np.abs(est.theta - theta_batch).max() < 1e-8
    # and its covariance is the inverse information matrix
    assert np.allclose(est.covariance, np.linalg.inv(info), rtol=1e-8, atol=1e-12)
    # with a diffuse prior the plain least-squares solution is within the prior's pull
    theta_ls = np.linalg.lstsq(Phi, y, rcond=None)[0]
    assert np.abs(est.theta - theta_ls).max() < 1e-4


@pytest.mark.parametrize(
    ("model", "lead_idx"),
    [(1, [2]), (2, [2, 4]), (3, [2, 5]), (4, [2, 4])],
)
def test_recovers_paper_model_from_noise_free_data(model: int, lead_idx: list[int]) -> None:
    # model 1's B zero (−0.928) nearly cancels A's pole (−0.905): its regression is the
    # worst conditioned, so it gets more data for the prior's pull to fall below 1e-6
    n = 3000 if model == 1 else 300
    Phi, y, theta_true = _simulate_arx(model, n, np.random.default_rng(20 + model))
    # P0 = 1e8 (not the paper's 1e4) so the prior's pull, ~1/(P0 λmin(Φ^TΦ)), is below 1e-6.
    est = RLSEstimator(_paper_theta0(theta_true, lead_idx), P0=1e8, dead_zone=0.0)
    for t in range(len(y)):
        est.update(Phi[t], y[t], du=1.0)
    err = np.abs(est.theta - theta_true).max()
    assert err < 1e-6, f"max |theta - theta_true| = {err:.3g}"
    assert est.n_updates == len(y)


# --- numerical robustness -----------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ud_stays_positive_definite_where_covariance_form_does_not(seed: int) -> None:
    # Nearly collinear regressors: one strongly excited direction plus a 1e-3 perturbation,
    # forgetting 0.98 and a diffuse prior P0 = 1e8. In exact arithmetic P stays SPD;
    # the covariance form's round-off in the poorly excited directions is amplified by
    # 1/λ every sample and it goes badly indefinite (seeds 0-9 all do, by ~1e15 or more).
    rng = np.random.default_rng(seed)
    n, N, lam, P0 = 3, 3000, 0.98, 1e8
    base = rng.standard_normal(n)
    Phi = base * rng.standard_normal((N, 1)) + 1e-3 * rng.standard_normal((N, n))
    theta_true = np.ones(n)
    y = Phi @ theta_true + 1e-3 * rng.standard_normal(N)

    U, D, theta_ud = np.eye(n), np.full(n, P0), np.zeros(n)
    P, theta_cov = np.eye(n) * P0, np.zeros(n)
    for t in range(N):
        U, D, theta_ud = ud_update(U, D, theta_ud, Phi[t], y[t], lam)
        P, theta_cov = covariance_update(P, theta_cov, Phi[t], y[t], lam)

    def rel_asym(M: np.ndarray) -> float:
        return float(np.abs(M - M.T).max() / np.abs(M).max())

    # UD: all D > 0, U D U^T symmetric to round-off and positive definite
    assert np.all(D > 0)
    P_ud = _ud_to_p(U, D)
    assert rel_asym(P_ud) < 1e-14
    assert np.linalg.eigvalsh(P_ud).min() > 0

    # covariance form: lost positive definiteness (or went non-finite) on the same data
    if np.all(np.isfinite(P)):
        min_eig = np.linalg.eigvalsh(0.5 * (P + P.T)).min()
        assert min_eig < 0, f"covariance form stayed PD (min eig {min_eig:.3g})"
        assert rel_asym(P) > 1e-6  # seeds 0-9: 3e-4 to 9e-2
    # and the UD estimate is the better one
    assert np.abs(theta_ud - theta_true).max() < np.abs(theta_cov - theta_true).max()

    # the stateful estimator takes the same run without rejecting anything
    est = RLSEstimator(np.zeros(n), P0=P0, forgetting=lam, dead_zone=0.0)
    for t in range(N):
        est.update(Phi[t], y[t], du=1.0)
    assert est.n_rejected == 0 and est.trouble is None
    assert np.array_equal(est.theta, theta_ud)


def test_non_finite_data_rejected_without_exception() -> None:
    rng = np.random.default_rng(5)
    est = RLSEstimator(np.zeros(3), dead_zone=0.0)
    for _ in range(5):
        est.update(rng.standard_normal(3), float(rng.standard_normal()), du=1.0)
    before = (est.theta, est.U, est.D)
    for phi, y, du in [
        ([np.nan, 0.0, 1.0], 0.5, 1.0),
        ([1.0, np.inf, 1.0], 0.5, 1.0),
        ([1.0, 0.0, 1.0], np.nan, 1.0),
        ([1.0, 0.0, 1.0], 0.5, np.nan),
    ]:
        assert est.update(phi, y, du) is False
    assert est.n_rejected == 4 and est.n_updates == 5
    assert est.trouble is not None and "call 6" in est.trouble and "non-finite" in est.trouble
    for a, b in zip(before, (est.theta, est.U, est.D), strict=True):
        assert np.array_equal(a, b)
    # the estimator keeps working afterwards
    assert est.update([1.0, 0.0, 1.0], 0.5, 1.0)


def test_overflowing_update_rejected() -> None:
    est = RLSEstimator(np.zeros(2), dead_zone=0.0)
    # phi^T P phi overflows to inf: the result would be non-finite
    assert est.update([1e200, 1e200], 1.0, du=1.0) is False
    assert est.n_rejected == 1 and est.trouble is not None
    assert np.array_equal(est.theta, np.zeros(2)) and np.array_equal(est.D, [1e4, 1e4])


def test_covariance_blow_up_sets_trouble() -> None:
    # Only the first parameter is ever excited and λ = 0.9: D_2 grows by 1/0.9 per update
    # (1e4 -> 1e12 after ~175 updates), the classic estimator wind-up.
    est = RLSEstimator([0.0, 0.0], P0=1e4, forgetting=0.9, dead_zone=0.0)
    applied = [est.update([1.0, 0.0], 2.0, du=1.0) for _ in range(300)]
    n_ok = int(np.ceil(np.log(1e12 / 1e4) / np.log(1 / 0.9))) - 1
    assert sum(applied) == est.n_updates == n_ok
    assert est.n_rejected == 300 - n_ok
    assert est.trouble is not None and "blow-up" in est.trouble
    assert f"call {n_ok + 1}" in est.trouble
    assert est.D.max() <= est.D_max and np.all(np.isfinite(est.covariance))
    assert est.theta[0] == pytest.approx(2.0)
    # trouble keeps the first event only
    first = est.trouble
    est.update([np.nan, 0.0], 0.0, du=1.0)
    assert est.trouble == first


# --- dead zone, incremental regressors, forgetting ----------------------------------------


def test_dead_zone_skips_and_counts() -> None:
    rng = np.random.default_rng(9)
    n, N, dz = 3, 200, 0.1
    est = RLSEstimator(np.zeros(n), dead_zone=dz)
    du = rng.uniform(-0.3, 0.3, N)
    du[::17] = 0.0
    du[5] = dz  # exactly on the threshold: |du| < dz is False, so it updates
    for t in range(N):
        before = est.theta
        applied = est.update(rng.standard_normal(n), float(rng.standard_normal()), du[t])
        assert applied == (abs(du[t]) >= dz)
        if applied:
            assert not np.array_equal(est.theta, before)
        else:
            assert np.array_equal(est.theta, before)
    n_skip = int(np.sum(np.abs(du) < dz))
    assert 0 < n_skip < N
    assert est.n_skipped_dead_zone == n_skip and est.n_updates == N - n_skip


def test_dead_zone_zero_never_skips() -> None:
    rng = np.random.default_rng(10)
    est = RLSEstimator(np.zeros(2), dead_zone=0.0)
    assert all(est.update(rng.standard_normal(2), 1.0, du=0.0) for _ in range(50))
    assert est.n_skipped_dead_zone == 0 and est.n_updates == 50


def test_incremental_removes_constant_offset() -> None:
    Phi, y, theta_true = _simulate_arx(1, 300, np.random.default_rng(31), offset=0.5)
    theta0 = _paper_theta0(theta_true, [2])
    pos = RLSEstimator(theta0, P0=1e8, dead_zone=0.0)
    inc = RLSEstimator(theta0, P0=1e8, dead_zone=0.0, incremental=True)
    for t in range(len(y)):
        pos.update(Phi[t], y[t], du=1.0)
        inc.update(Phi[t], y[t], du=1.0)
    assert inc.n_skipped_warmup == 1 and inc.n_updates == len(y) - 1
    assert pos.n_skipped_warmup == 0
    err_inc = np.abs(inc.theta - theta_true).max()
    err_pos = np.abs(pos.theta - theta_true).max()
    assert err_inc < 1e-6, f"incremental error {err_inc:.3g}"
    assert err_pos > 1e-2, f"positional error {err_pos:.3g} (expected bias from the offset)"


def test_incremental_differences_consecutive_samples_through_dead_zone() -> None:
    rng = np.random.default_rng(12)
    n, N, dz = 3, 60, 0.1
    Phi, y = rng.standard_normal((N, n)), rng.standard_normal(N)
    du = rng.uniform(-0.3, 0.3, N)
    est = RLSEstimator(np.zeros(n), P0=100.0, dead_zone=dz, incremental=True)
    U, D, theta = np.eye(n), np.full(n, 100.0), np.zeros(n)
    for t in range(N):
        est.update(Phi[t], y[t], du[t])
        if t > 0 and abs(du[t]) >= dz:
            U, D, theta = ud_update(U, D, theta, Phi[t] - Phi[t - 1], y[t] - y[t - 1], 1.0)
    assert est.n_skipped_dead_zone > 0
    assert np.allclose(est.theta, theta, rtol=0, atol=1e-12)
    assert np.allclose(est.D, D, rtol=0, atol=1e-12)


def test_forgetting_tracks_parameter_jump() -> None:
    rng = np.random.default_rng(13)
    n, n_before, n_after = 2, 200, 200
    theta_a, theta_b = np.array([1.0, -1.0]), np.array([2.0, 0.5])
    jump = np.abs(theta_b - theta_a).max()
    Phi = rng.standard_normal((n_before + n_after, n))
    theta_t = np.vstack([np.tile(theta_a, (n_before, 1)), np.tile(theta_b, (n_after, 1))])
    y = np.sum(Phi * theta_t, axis=1) + 0.01 * rng.standard_normal(len(Phi))
    errs = {}
    for lam in (1.0, 0.98):
        est = RLSEstimator(np.zeros(n), forgetting=lam, dead_zone=0.0)
        for t in range(len(y)):
            est.update(Phi[t], y[t], du=1.0)
        errs[lam] = np.abs(est.theta - theta_b).max()
    # λ = 1 still weights the old regime by ~1/2; λ = 0.98 by ~0.98^200 ≈ 0.02
    assert errs[0.98] < 0.05 * jump, errs
    assert errs[1.0] > 0.3 * jump, errs


# --- validation and reset -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"P0": 0.0}, "P0"),
        ({"P0": -1.0}, "P0"),
        ({"forgetting": 0.0}, "forgetting"),
        ({"forgetting": 1.5}, "forgetting"),
        ({"dead_zone": -1e-3}, "dead_zone"),
        ({"D_max": 0.0}, "D_max"),
        ({"incremental": "yes"}, "incremental"),
        ({"theta0": []}, "theta0"),
        ({"theta0": [1.0, np.nan]}, "theta0"),
        ({"theta0": [[1.0, 2.0]]}, "theta0"),
        ({"theta0": 1.0}, "theta0"),
    ],
)
def test_invalid_arguments_raise(kwargs: dict, name: str) -> None:
    args = {"theta0": [1.0, 0.0], **kwargs}
    with pytest.raises(ValueError, match=rf"^{name}: "):
        RLSEstimator(**args)


def test_wrong_phi_length_raises() -> None:
    est = RLSEstimator([1.0, 0.0])
    with pytest.raises(ValueError, match=r"^phi: "):
        est.update([1.0, 2.0, 3.0], 0.0, du=1.0)


def test_reset_restores_initial_state() -> None:
    rng = np.random.default_rng(14)
    theta0 = np.array([1.0, 1e-3, 1e-3])
    est = RLSEstimator(theta0, P0=1e4, dead_zone=0.1, incremental=True)
    for _ in range(30):
        est.update(rng.standard_normal(3), float(rng.standard_normal()), rng.uniform(-0.3, 0.3))
    est.update([np.nan, 0.0, 0.0], 0.0, 1.0)
    assert est.n_updates > 0 and est.n_skipped_dead_zone > 0 and est.n_rejected > 0
    est.reset()
    assert np.array_equal(est.theta, theta0)
    assert np.array_equal(est.covariance, 1e4 * np.eye(3))
    assert (est.n_updates, est.n_skipped_dead_zone, est.n_skipped_warmup, est.n_rejected) == (
        0,
        0,
        0,
        0,
    )
    assert est.trouble is None
    # incremental warm-up starts again after reset
    assert est.update([1.0, 0.0, 0.0], 0.0, 1.0) is False and est.n_skipped_warmup == 1


def test_theta_property_is_a_copy() -> None:
    est = RLSEstimator([1.0, 2.0])
    th = est.theta
    th[0] = 99.0
    assert est.theta[0] == 1.0


# --- the loop's interface: the estimator builds φ and Δu itself and says what it did ----------


def test_observe_builds_the_regressor_and_reports_each_outcome() -> None:
    from nlgpc.estimation import Update
    from nlgpc.structure import History, ModelStructure

    s = ModelStructure(nA=1, nB=(0,), d=1)  # y(t) = −a1 y(t−1) + b u(t−2)
    est = RLSEstimator(s.initial_theta(), dead_zone=0.1, incremental=True)
    est.start(s)
    h = History(10, s.max_lag)
    k = h.index(3)
    h.y[k - 1], h.u[k - 2], h.u[k - 3] = 0.5, 1.0, 0.0  # Δu(t−d−1) = 1
    assert est.observe(h.y, h.u, k) is Update.WARM_UP  # incremental: first sample stored
    assert est.observe(h.y, h.u, k) is Update.APPLIED
    h.u[k - 3] = 0.95  # |Δu| = 0.05 < dead zone
    assert est.observe(h.y, h.u, k) is Update.DEAD_ZONE
    h.y[k] = np.nan
    assert est.observe(h.y, h.u, k) is Update.REJECTED
    assert (est.n_skipped_warmup, est.n_updates, est.n_skipped_dead_zone, est.n_rejected) == (
        1,
        1,
        1,
        1,
    )


def test_start_rejects_a_structure_of_another_size() -> None:
    from nlgpc.structure import ModelStructure

    est = RLSEstimator([1.0, 0.0])
    with pytest.raises(ValueError, match=r"^estimator: must estimate the controller's 3"):
        est.start(ModelStructure(nA=1, nB=(1,)))
