"""controller=nmpc: the true-model nonlinear MPC yardstick (nlgpc/controllers/nmpc.py)."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.app.build import ConfigError, build, run_config
from experiments.app.compose import compose_config
from nlgpc import GPC, HammersteinPlant, Tuning, run_closed_loop
from nlgpc.controllers import NMPC

W = np.repeat([1.0, 0.0, 0.5], 30)


def _run(plant: HammersteinPlant, ctl, bounds=(-100.0, 100.0), w=W):  # type: ignore[no-untyped-def]
    return run_closed_loop(
        plant, ctl, w, rng=np.random.default_rng(0), bounds=bounds, theta=plant.theta
    )


def test_one_step_problem_is_solved_exactly() -> None:
    """N1 = N2 = Nu = 1, λ = 0, noise-free true model: the optimum puts y(t+1) on w(t+1)
    (a real root of 0.5 y + 0.5 u + 0.1 u² = w exists in the bounds every sample), so
    the output follows the previewed setpoint without error from the first sample on."""
    plant = HammersteinPlant([1.0, -0.5], [[0.5], [0.1]], noise_var=0.0)
    ctl = NMPC(plant.structure, Tuning(N1=1, N2=1, Nu=1, lam=0.0), (-100.0, 100.0))
    res = _run(plant, ctl)
    assert not res.unstable
    np.testing.assert_allclose(res.y[1:], W[1:], atol=1e-6)
    # every u is a root of the one-step equation (checked independently of the controller)
    x = 0.5 * res.y[:-1] + 0.5 * res.u[:-1] + 0.1 * res.u[:-1] ** 2
    np.testing.assert_allclose(x, W[1:], atol=1e-6)


def test_one_step_unreachable_target_gives_the_vertex() -> None:
    """With 0.2 u + 0.1 u² >= −0.1 the step from y = 1 down to 0 is out of reach for two
    samples: the exact minimiser of (0.5 y + 0.2 u + 0.1 u² − w)² is then the vertex
    u = −1 (y: 1 → 0.4 → 0.1). From y = 0.1 a root exists (u = −1 ± √0.5) and the
    multistart NMPC finds it; the local one, warm-started at the vertex, may stay there:
    J's gradient vanishes at the vertex whatever the sign of the error (a stationary
    point, a local maximum once the target is reachable), which a local method accepts."""
    plant = HammersteinPlant([1.0, -0.5], [[0.2], [0.1]], noise_var=0.0)
    tn = Tuning(N1=1, N2=1, Nu=1, lam=0.0)
    local = _run(plant, NMPC(plant.structure, tn, (-100.0, 100.0)))
    np.testing.assert_allclose(local.y[1:30], 1.0, atol=1e-6)
    np.testing.assert_allclose(local.u[29:31], -1.0, atol=1e-5)
    res = _run(plant, NMPC(plant.structure, tn, (-100.0, 100.0), starts=4))
    np.testing.assert_allclose(res.y[1:30], 1.0, atol=1e-6)
    np.testing.assert_allclose(res.u[29:31], -1.0, atol=1e-5)
    np.testing.assert_allclose(res.y[30:32], [0.4, 0.1], atol=1e-6)
    assert abs(abs(res.u[31] + 1.0) - np.sqrt(0.5)) < 1e-6
    np.testing.assert_allclose(res.y[32:60], 0.0, atol=1e-6)


def test_linear_plant_matches_the_closed_form_gpc() -> None:
    """On a noise-free linear plant with the true model, NMPC's problem (u decisions, Δu
    weight) is GPC's unconstrained quadratic problem, whose minimiser is in closed form
    (eq. 45): the two loops give the same inputs."""
    plant = HammersteinPlant([1.0, -0.8], [[0.5, 0.3]], noise_var=0.0)
    tn = Tuning(N1=1, N2=4, Nu=2, lam=0.1)
    nm = _run(plant, NMPC(plant.structure, tn, (-100.0, 100.0)))
    gp = _run(plant, GPC(plant.structure, tn, (-100.0, 100.0)))
    assert np.max(np.abs(gp.u)) < 10  # the bounds never bind, so the closed form applies
    np.testing.assert_allclose(nm.u, gp.u, atol=1e-6)
    np.testing.assert_allclose(nm.y, gp.y, atol=1e-6)


def test_bounds_hold_and_bind() -> None:
    plant = HammersteinPlant([1.0, -0.8], [[0.5, 0.3]], noise_var=0.0)
    ctl = NMPC(plant.structure, Tuning(N1=1, N2=3, Nu=1, lam=1e-4), (-0.1, 0.1))
    res = _run(plant, ctl, bounds=(-0.1, 0.1))
    assert res.u.max() <= 0.1 and res.u.min() >= -0.1
    assert np.isclose(res.u[:20], 0.1).mean() > 0.5  # the setpoint 1 needs u = 0.125


def test_warm_start_follows_the_previous_solution() -> None:
    plant = HammersteinPlant([1.0, -0.5], [[0.2], [0.1]], noise_var=0.0)
    ctl = NMPC(plant.structure, Tuning(N1=1, N2=3, Nu=2, lam=1e-3), (-100.0, 100.0))
    res = _run(plant, ctl)
    assert res.counters["fallbacks"] == 0
    assert ctl._z is not None and ctl._z.size == 2


def test_cli_runs_and_refuses_what_it_cannot_do() -> None:
    row = run_config(compose_config(["plant=model2", "controller=nmpc", "estimator=fixed"]))[1]
    assert row["controller"] == "nmpc" and row["status"] == "ok"
    with pytest.raises(ConfigError, match=r"estimator\.kind"):
        build(compose_config(["plant=model2", "controller=nmpc"]))
    with pytest.raises(ConfigError, match=r"controller\.kind: nmpc needs"):
        build(compose_config(["plant=cstr", "controller=nmpc", "estimator=fixed"]))
    with pytest.raises(ConfigError, match=r"controller\.du_max"):
        build(compose_config(["plant=model2", "controller=nmpc", "estimator=fixed",
                              "controller.du_max=0.1"]))  # fmt: skip
    with pytest.raises(ConfigError, match=r"controller\.T"):
        build(compose_config(["plant=model2", "controller=nmpc", "estimator=fixed",
                              "controller.T=[1,-0.5]"]))  # fmt: skip


@pytest.mark.parametrize("model", ["model2", "model3", "model4"])
def test_gradient_matches_finite_differences(model: str) -> None:
    plant = HammersteinPlant.paper(model, noise_var=1e-3)
    ctl = NMPC(plant.structure, Tuning(N1=2, N2=5, Nu=3, lam=0.1), (-100.0, 100.0))
    res = _run(plant, ctl)  # fills the loop's buffers with a realistic past
    assert not res.unstable
    rng = np.random.default_rng(1)
    z, wf, t = rng.normal(size=3), np.array([1.0, 1.0, 0.0, 0.0]), 40
    _, g = ctl.cost(plant.theta, t, z, wf)
    h = 1e-6
    fd = [
        (ctl.cost(plant.theta, t, z + h * e, wf)[0] - ctl.cost(plant.theta, t, z - h * e, wf)[0])
        / (2 * h)
        for e in np.eye(3)
    ]
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-8)


def test_value_is_costs_j_and_the_predictions_bit_for_bit() -> None:
    """What the step ranks its starts by (no gradient) is the J of :meth:`NMPC.cost`,
    and the predictions it returns are :meth:`NMPC.predict`'s on the cost horizon, the
    same floats (the step keeps them as the applied input's ŷ); a J that is not finite
    is inf."""
    plant = HammersteinPlant.paper("model4", noise_var=1e-3)
    ctl = NMPC(plant.structure, Tuning(N1=2, N2=5, Nu=3, lam=0.1), (-100.0, 100.0))
    _run(plant, ctl)
    rng = np.random.default_rng(2)
    wf, t = np.array([1.0, 1.0, 0.0, 0.0]), 40
    for z in rng.normal(size=(4, 3)):
        j, yhat = ctl.value(plant.theta, t, z, wf)
        assert j == ctl.cost(plant.theta, t, z, wf)[0]
        assert np.array_equal(yhat, ctl.predict(plant.theta, t, z)[1:5])
    with np.errstate(all="ignore"):
        assert ctl.value(plant.theta, t, np.array([np.nan, 0.0, 0.0]), wf)[0] == np.inf


def _reference_predict(ctl: NMPC, theta: np.ndarray, t: int, z: np.ndarray) -> np.ndarray:
    """ŷ by the model's own regressor, φ(k)ᵀθ sample by sample, on fresh buffers."""
    h, m, N2 = ctl.h, ctl.structure.max_lag + 1, ctl.tuning.N2
    k = h.index(t)
    yb = np.zeros(m + N2 + 1)
    ub = np.zeros(m + N2 + 1)
    yb[: m + 1] = h.y[k - m : k + 1]
    ub[:m] = h.u[k - m : k]
    ub[m : m + N2] = [z[min(j, z.size - 1)] for j in range(N2)]
    for i in range(1, N2 + 1):
        yb[m + i] = ctl.structure.regressor(yb, ub, m + i) @ theta
    return yb[m + 1 :]


@pytest.mark.parametrize(
    "polys",
    [
        {"A": [1, -0.6, 0.08], "B": [[0.5, 0.1], [0.2], [-0.05, 0.02]], "d": 2},
        {"A": [1, -0.5], "B": [[0.4, 0.1]], "B_bl": [0.1, -0.05], "lag": 2},
        {"A": [1, -1.2, 0.5, -0.1], "B": [[0.3], [0.1, 0.05]], "B_bl": [0.08], "lag": 0},
    ],
)
def test_predict_is_the_regressor_recursion(polys: dict) -> None:
    plant = HammersteinPlant(**polys, noise_var=1e-3)
    ctl = NMPC(plant.structure, Tuning(N1=1, N2=7, Nu=3, lam=0.1), (-2.0, 2.0))
    _run(plant, ctl, bounds=(-2.0, 2.0))
    rng = np.random.default_rng(3)
    for t in (20, 41, 77):
        z = rng.uniform(-2.0, 2.0, size=3)
        ref = _reference_predict(ctl, plant.theta, t, z)
        np.testing.assert_allclose(ctl.predict(plant.theta, t, z), ref, rtol=1e-13, atol=1e-14)


def _slsqp(ctl: NMPC, theta: np.ndarray, t: int, wf: np.ndarray, z0: np.ndarray) -> np.ndarray:
    """The scipy SLSQP solve the controller used before IPOPT: J and its adjoint
    gradient (numpy, independent of CasADi), bounded, from ``z0``."""
    from scipy.optimize import minimize

    res = minimize(
        lambda z: ctl.cost(theta, t, z, wf),
        z0,
        jac=True,
        method="SLSQP",
        bounds=[ctl.bounds] * z0.size,
        options={"maxiter": 500, "ftol": 1e-16},
    )
    return np.clip(res.x, *ctl.bounds)


@pytest.mark.parametrize(("model", "N2"), [("model2", 5), ("model3", 10), ("model4", 8)])
def test_ipopt_optimum_is_slsqps(model: str, N2: int) -> None:
    """Cross-check by a second solver: from the same start, SLSQP on the numpy cost ends
    at IPOPT's optimum (inputs within 1e-5, J no lower by more than 1e-9 relative) on
    steps of a noisy closed loop (steps and transients)."""
    plant = HammersteinPlant.paper(model, noise_var=1e-3)
    ctl = NMPC(plant.structure, Tuning(N1=1, N2=N2, Nu=N2, lam=1e-4), (-100.0, 100.0))
    _run(plant, ctl)
    for t in (5, 29, 31, 44, 62):
        wf = np.repeat(W, 1)[np.minimum(np.arange(t + 1, t + N2 + 1), W.size - 1)]
        u_prev = float(ctl.h.u[ctl.h.index(t) - 1])
        z0 = np.full(N2, u_prev)
        k, m = ctl.h.index(t), ctl.structure.max_lag + 1
        p = np.concatenate((ctl.h.y[k - m : k + 1], ctl.h.u[k - m : k], plant.theta, wf, [1e-4]))
        z_ip, capped = ctl.solve(z0, p)
        z_sq = _slsqp(ctl, plant.theta, t, wf, z0)
        j_ip = ctl.cost(plant.theta, t, z_ip, wf)[0]
        j_sq = ctl.cost(plant.theta, t, z_sq, wf)[0]
        assert not capped
        assert j_ip <= j_sq * (1 + 1e-9) + 1e-14, (t, j_ip, j_sq)
        np.testing.assert_allclose(z_ip, z_sq, atol=1e-5)


@pytest.mark.parametrize("starts", [1, 5])
def test_closed_loop_is_deterministic(starts: int) -> None:
    """Same controller settings → the same run bit for bit (the random starts' Generator
    is reseeded with the loop), twice in one process and on a fresh controller.

    The first 40 samples of the schedule (its change at t = 30 included): the random
    starts are drawn at every step, so 40 steps show the reseeding as 90 do.
    """
    plant = HammersteinPlant.paper("model2", noise_var=1e-3)
    tn = Tuning(N1=1, N2=5, Nu=5, lam=1e-4)
    ctl = NMPC(plant.structure, tn, (-100.0, 100.0), starts=starts, seed=3)
    w = W[:40]
    a, b = _run(plant, ctl, w=w), _run(plant, ctl, w=w)
    c = _run(plant, NMPC(plant.structure, tn, (-100.0, 100.0), starts=starts, seed=3), w=w)
    assert a.u.size == w.size
    assert np.array_equal(a.u, b.u) and np.array_equal(a.u, c.u)


def test_multistart_runs_every_start_and_beats_its_warm_start() -> None:
    """Multistart solves from every start (one fewer at t = 0, where the shifted and the
    held start coincide) and keeps the best: its J at the last step is not above the
    local solve's from the warm start alone."""
    plant = HammersteinPlant.paper("model3", noise_var=0.0)
    tn = Tuning(N1=1, N2=5, Nu=5, lam=1e-4)
    ms = NMPC(plant.structure, tn, (-100.0, 100.0), starts=6)
    _run(plant, ms)
    assert len(ms.log.iterations) == 6 * W.size - 1
    assert len(ms.log.step_seconds) == W.size
    t = W.size - 1
    k, m = ms.h.index(t), ms.structure.max_lag + 1
    wf = W[np.minimum(np.arange(t + 1, t + 6), W.size - 1)]
    p = np.concatenate((ms.h.y[k - m : k + 1], ms.h.u[k - m : k], plant.theta, wf, [1e-4]))
    z_local, _ = ms.solve(np.full(5, float(ms.h.u[k - 1])), p)
    assert ms.cost(plant.theta, t, ms._z, wf)[0] <= ms.cost(plant.theta, t, z_local, wf)[0]


def test_a_repeated_start_is_not_solved_again_and_changes_nothing() -> None:
    """Nu = 1: the held start is the warm start at every step, so two starts solve once
    a step, log twice (the twin's record) and run the local NMPC's loop bit for bit."""
    plant = HammersteinPlant.paper("model2", noise_var=1e-3)
    tn = Tuning(N1=2, N2=3, Nu=1, lam=1e-4)
    local = NMPC(plant.structure, tn, (-100.0, 100.0))
    twice = NMPC(plant.structure, tn, (-100.0, 100.0), starts=2)
    calls = []
    solve = twice.solve
    twice.solve = lambda z0, p: calls.append(1) or solve(z0, p)  # type: ignore[method-assign]
    a, b = _run(plant, local), _run(plant, twice)
    assert np.array_equal(a.u, b.u) and np.array_equal(a.y, b.y)
    assert len(calls) == W.size == len(local.log.iterations)
    assert len(twice.log.iterations) == len(twice.log.capped) == 2 * W.size - 1
    assert twice.log.iterations[1:3] == [local.log.iterations[1]] * 2


def test_iteration_cap_is_detected_and_flagged() -> None:
    """maxiter = 1 cannot converge from a step change: the solves stop at the cap, the log
    counts them and the loop's counters carry the ``iteration_cap`` fallback."""
    plant = HammersteinPlant.paper("model2", noise_var=0.0)
    ctl = NMPC(plant.structure, Tuning(N1=1, N2=5, Nu=5, lam=1e-4), (-100.0, 100.0), maxiter=1)
    res = _run(plant, ctl)
    assert sum(ctl.log.capped) > 0
    assert res.counters.get("fallback_iteration_cap", 0) > 0
    ok = NMPC(plant.structure, Tuning(N1=1, N2=5, Nu=5, lam=1e-4), (-100.0, 100.0))
    _run(plant, ok)
    assert sum(ok.log.capped) == 0 and len(ok.log.step_seconds) == W.size


def test_bad_settings_are_refused() -> None:
    s = HammersteinPlant.paper("model2").structure
    tn = Tuning(N1=1, N2=3, Nu=1, lam=1e-4)
    with pytest.raises(ValueError, match="starts"):
        NMPC(s, tn, (-1.0, 1.0), starts=0)
    with pytest.raises(ValueError, match="tol"):
        NMPC(s, tn, (-1.0, 1.0), tol=0.0)
    base = ["plant=model2", "controller=nmpc", "estimator=fixed"]
    with pytest.raises(ConfigError, match=r"controller\.starts"):
        build(compose_config([*base, "controller.starts=0"]))
    with pytest.raises(ConfigError, match=r"controller\.multistart_seed"):
        build(compose_config([*base, "controller.multistart_seed=-1"]))
    assert build(compose_config([*base, "controller.starts=4"])).controller.starts == 4


def test_batch_members_share_one_solve_log_and_match_their_single_runs() -> None:
    """run_batch copies the controller per member; the copies write to the template's
    log (one entry per member and step), and member i is the single run of seed i."""
    from nlgpc import run_batch

    plant = HammersteinPlant.paper("model3", noise_var=1e-3)
    tn = Tuning(N1=1, N2=4, Nu=2, lam=1e-4)
    ctl = NMPC(plant.structure, tn, (-100.0, 100.0))
    res = run_batch(
        plant, ctl, W, rngs=[np.random.default_rng(s) for s in (4, 5)], bounds=(-100, 100),
        theta=plant.theta,
    )  # fmt: skip
    assert len(ctl.log.step_seconds) == 2 * W.size == len(ctl.log.capped)
    one = run_closed_loop(
        plant, NMPC(plant.structure, tn, (-100.0, 100.0)), W, rng=np.random.default_rng(5),
        bounds=(-100.0, 100.0), theta=plant.theta,
    )  # fmt: skip
    assert np.array_equal(res.member(1).u, one.u)
