"""Constraints beyond the paper (method §6.1): QP solvers against brute force, rate limits."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import minimize

from experiments.app.build import ConfigError, build, run_config
from experiments.app.compose import compose_config
from nlgpc.controllers import GPC, NLGPC, Inverter, Tuning
from nlgpc.controllers.base import decision_map, first_block
from nlgpc.qp import box_lsq, ineq_qp, lsq_cost, rate_constraints
from nlgpc.structure import ModelStructure
from tests.helpers import ONE, attach


def _problem(rng: np.random.Generator, m: int, n: int) -> tuple[np.ndarray, np.ndarray, float]:
    return rng.normal(size=(m, n)), rng.normal(size=m) * 3.0, float(rng.uniform(1e-3, 0.5))


def _enumerate(
    G: np.ndarray, r: np.ndarray, lam: float, C: np.ndarray, b: np.ndarray
) -> np.ndarray:
    """Exact brute force: every active set of size <= n, the feasible KKT point of least cost."""
    n = G.shape[1]
    H = G.T @ G + lam * np.eye(n)
    g = -(G.T @ r)
    best, best_J = None, np.inf
    for k in range(n + 1):
        for W in itertools.combinations(range(C.shape[0]), k):
            Cw = C[list(W)]
            K = np.block([[H, Cw.T], [Cw, np.zeros((k, k))]])
            rhs = np.concatenate([-g, b[list(W)]])
            try:
                z = np.linalg.solve(K, rhs)[:n]
            except np.linalg.LinAlgError:
                continue
            if np.all(C @ z <= b + 1e-10):
                J = lsq_cost(G, r, lam, z)
                if best_J > J:
                    best, best_J = z, J
    assert best is not None
    return best


def _lbfgs(fun, lo: np.ndarray, hi: np.ndarray):  # type: ignore[no-untyped-def]
    """scipy's bounded minimiser from the box's centre, tight tolerances."""
    opts = {"ftol": 1e-15, "gtol": 1e-12}
    bounds = list(zip(lo, hi, strict=True))
    return minimize(fun, (lo + hi) / 2, bounds=bounds, method="L-BFGS-B", options=opts)


@pytest.mark.parametrize("seed", range(8))
def test_box_lsq_equals_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    G, r, lam = _problem(rng, 5, 3)
    lo, hi = -rng.uniform(0.05, 1.0, 3), rng.uniform(0.05, 1.0, 3)
    z = box_lsq(G, r, lam, lo, hi)
    C = np.vstack([np.eye(3), -np.eye(3)])
    ref = _enumerate(G, r, lam, C, np.concatenate([hi, -lo]))
    np.testing.assert_allclose(z, ref, atol=1e-6)
    # and a scipy minimisation of the same cost from the box's centre
    res = _lbfgs(lambda v: lsq_cost(G, r, lam, v), lo, hi)
    assert lsq_cost(G, r, lam, z) <= res.fun + 1e-9


def test_box_lsq_on_a_dense_grid() -> None:
    rng = np.random.default_rng(11)
    G, r, lam = _problem(rng, 4, 2)
    lo, hi = np.array([-0.3, -0.2]), np.array([0.4, 0.25])
    z = box_lsq(G, r, lam, lo, hi)
    g1, g2 = np.meshgrid(np.linspace(lo[0], hi[0], 701), np.linspace(lo[1], hi[1], 451))
    Z = np.stack([g1.ravel(), g2.ravel()], axis=1)
    E = Z @ G.T - r
    J = (E * E).sum(axis=1) + lam * (Z * Z).sum(axis=1)
    assert lsq_cost(G, r, lam, z) <= J.min() + 1e-12  # no grid point does better
    np.testing.assert_allclose(z, Z[np.argmin(J)], atol=2e-3)  # the grid's spacing


def test_box_lsq_fixes_a_degenerate_bound() -> None:
    G, r = np.eye(2), np.array([1.0, 1.0])
    z = box_lsq(G, r, 0.0, np.array([0.5, -1.0]), np.array([0.5, 0.2]))
    np.testing.assert_allclose(z, [0.5, 0.2])


@pytest.mark.parametrize(("seed", "du"), [(s, du) for s in range(6) for du in (None, 0.3)])
def test_ineq_qp_equals_brute_force(seed: int, du: float | None) -> None:
    rng = np.random.default_rng(100 + seed)
    G, r, lam = _problem(rng, 5, 3)
    u_prev = float(rng.uniform(-0.5, 0.5))
    C, b = rate_constraints(3, u_prev, -1.0, 1.0, du)
    z = ineq_qp(G, r, lam, C, b, np.zeros(3))
    assert np.all(C @ z <= b + 1e-12)
    np.testing.assert_allclose(z, _enumerate(G, r, lam, C, b), atol=1e-6)
    cons = {"type": "ineq", "fun": lambda v: b - C @ v, "jac": lambda v: -C}
    res = minimize(lambda v: lsq_cost(G, r, lam, v), np.zeros(3), constraints=[cons],
                   method="SLSQP", options={"ftol": 1e-15, "maxiter": 500})  # fmt: skip
    assert abs(lsq_cost(G, r, lam, z) - res.fun) <= 1e-6


def test_ineq_qp_with_inactive_constraints_is_the_closed_form() -> None:
    rng = np.random.default_rng(5)
    G, r, lam = _problem(rng, 5, 3)
    z_free = np.linalg.solve(G.T @ G + lam * np.eye(3), G.T @ r)
    C, b = rate_constraints(3, 0.0, -1e6, 1e6, 1e6)
    np.testing.assert_allclose(ineq_qp(G, r, lam, C, b, np.zeros(3)), z_free, atol=1e-10)
    big = np.full(3, 1e6)
    np.testing.assert_allclose(box_lsq(G, r, lam, -big, big), z_free, atol=1e-8)


# ------------------------------------------------------------- decision maps
def test_decision_map_with_block_one_is_the_paper_map() -> None:
    """A4: decision j is the input at t + j; beyond the horizon held (or zero)."""
    held = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1], [0, 0, 1]]
    np.testing.assert_array_equal(decision_map(5, 3, 1, "held"), held)
    np.testing.assert_array_equal(decision_map(5, 3, 1, "zero"), np.eye(5, 3))
    np.testing.assert_array_equal(decision_map(3, 1, 1, "held"), [[1], [1], [1]])


def test_first_block_holds_the_first_move_until_n1() -> None:
    assert first_block(Tuning(N1=2, N2=5, Nu=2), 0) == 2
    assert first_block(Tuning(N1=2, N2=5, Nu=1), 0) == 1  # Nu = 1 untouched
    assert first_block(Tuning(N1=1, N2=5, Nu=2), 0) == 1
    S = decision_map(5, 2, 2, "held")
    np.testing.assert_array_equal(S, [[1, 0], [1, 0], [0, 1], [0, 1], [0, 1]])
    np.testing.assert_array_equal(decision_map(5, 2, 2, "delta")[:, 1], [0, 0, 1, 0, 0])


def test_too_long_a_control_horizon_after_blocking_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"^controller\.Nu: must be <= N2 − N1 \+ 1 = 2"):
        build(compose_config(["plant=model2", "controller.Nu=3"]))


# ------------------------------------------------------------- controllers in the loop
def _moves(overrides: list[str]) -> tuple[np.ndarray, dict]:
    res, row = run_config(compose_config(overrides))
    return res.u, row


@pytest.mark.parametrize("kind", ["nlgpc", "gpc"])
@pytest.mark.parametrize("extra", [["controller.Nu=2", "controller.N2=5"], []])
def test_applied_moves_respect_the_rate_limit(kind: str, extra: list[str]) -> None:
    base = ["plant=model2", f"controller={kind}", "controller.lam=0.01", "samples=120"]
    u, _ = _moves([*base, *extra, "controller.du_max=0.5"])
    cfg = compose_config(base)
    lo, hi = list(cfg.plant.u_bounds)
    du = np.abs(np.diff(np.concatenate([[0.0], u])))
    assert du.max() <= 0.5 * (1 + 1e-12)
    assert lo <= u.min() and u.max() <= hi
    u_free, _ = _moves([*base, *extra])
    assert np.abs(np.diff(np.concatenate([[0.0], u_free]))).max() > 0.5  # the limit was active


def test_cstr_rate_limit_is_in_plant_units() -> None:
    cfg = compose_config(["experiment=fig8", "controller.du_max=500", "samples=60"])
    exp = build(cfg)
    assert exp.scaling.u_scale != 1.0
    assert exp.controller.du_max == pytest.approx(500 / exp.scaling.u_scale)
    res = exp.run()
    moves = np.abs(np.diff(np.concatenate([[exp.u_init], res.u])))
    assert moves.max() <= 500 * (1 + 1e-9)
    assert moves.max() >= 499  # the limit binds (kg/h per sample)


@pytest.mark.parametrize("bad", ["0", "-0.5"])
def test_a_bad_rate_limit_is_refused(bad: str) -> None:
    with pytest.raises(ConfigError, match=r"^controller\.du_max:"):
        build(compose_config([f"controller.du_max={bad}"]))


def test_nlgpc_nu2_equals_brute_force_in_x() -> None:
    """One NLGPC step with Nu = 2 and a binding box: z equals a grid + scipy minimum."""
    s = ModelStructure(nA=2, nB=(1, 1))
    tn = Tuning(N1=1, N2=4, Nu=2, lam=1e-3)
    ctl = NLGPC(s, tn, Inverter((-0.5, 0.5)), du_max=0.1)
    theta = np.array([[-0.6, 0.1, 0.5, 0.3, 0.2, 0.1]]).T
    y, u, pad = attach(ctl, 10)
    k = pad
    y[k] = -0.2
    w = np.full(10, 3.0)
    G, f = ctl.predictions(theta, 0)
    c = s.input_polynomial(*s.split(theta)[1:], y, u, k)
    found, lo, hi = ctl.x_box(c, np.zeros(1))
    assert found[0]
    Gs, r, _ = ctl.cost.reduce(G, f, y[k : k + 1], w[1:5])
    Gs, r, lo, hi = Gs[:, :, 0], r[:, 0], lo[:, 0], hi[:, 0]
    z = box_lsq(Gs, r, tn.lam, lo, hi)
    ctl2 = NLGPC(s, tn, Inverter((-0.5, 0.5)), du_max=0.1)  # a fresh run of the same step
    y2, _, _ = attach(ctl2, 10)
    y2[k] = -0.2
    dec = ctl2.step(0, theta, w, ONE)
    assert abs(dec.u[0]) <= 0.1 + 1e-15 and dec.clipped[0]
    assert dec.model_input[0] == pytest.approx(z[0], abs=1e-12)
    res = _lbfgs(lambda v: lsq_cost(Gs, r, tn.lam, v), lo, hi)
    np.testing.assert_allclose(z, res.x, atol=1e-6)


def test_gpc_nu1_rate_limit_is_the_clip() -> None:
    s = ModelStructure(nA=1, nB=(1,))
    ctl = GPC(s, Tuning(N1=1, N2=3, Nu=1, lam=1e-3), (-5.0, 5.0), du_max=0.2)
    attach(ctl, 5)
    dec = ctl.step(0, np.array([[-0.5], [0.4], [0.2]]), np.full(5, 10.0), ONE)
    assert dec.u[0] == pytest.approx(0.2, abs=1e-15)


def test_constrained_members_run_in_the_one_loop() -> None:
    """A rate limit and Nu > 1 (the per-member box solve) run in the batch itself: each
    member is its own single run, and the limit holds for every member."""
    from experiments.app.batch import run_experiment_batch

    ov = ["experiment=fig3", "controller.du_max=0.5", "controller.N2=5", "controller.Nu=2"]
    exp = build(compose_config([*ov, "samples=80"]))
    batch = run_experiment_batch(exp, range(3))
    for i in range(3):
        exp.seed = i
        np.testing.assert_array_equal(exp.run().u, batch.member(i).u)
        assert np.abs(np.diff(np.r_[0.0, batch.member(i).u])).max() <= 0.5 * (1 + 1e-12)


def test_the_constraints_study_writes_its_table_and_figures(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from experiments.studies import constraints

    monkeypatch.setattr(constraints, "RATE_CASES", constraints.RATE_CASES[:2])
    monkeypatch.setattr(constraints, "NU_CASES", constraints.NU_CASES[:2])
    monkeypatch.setattr(constraints, "NU_RATE_CASES", constraints.NU_RATE_CASES[:1])
    table = constraints.constraints_study(tmp_path / "r", tmp_path / "f")
    on_disk = pd.read_csv(tmp_path / "r" / "constraints.csv")
    assert len(on_disk) == len(table) == 5
    assert list(on_disk["Nu"]) == [1, 1, 1, 2, 2]
    limited = on_disk[on_disk["du_max"] == 0.5]
    assert list(limited["study"]) == ["rate", "nu_rate"]
    assert (limited["max_move"] <= 0.5 * (1 + 1e-12)).all()
    assert on_disk["max_move"].iloc[0] > 0.5  # without the limit the first move is larger
    assert sorted(p.name for p in (tmp_path / "f").iterdir()) == [
        "constraints_nu.pdf",
        "constraints_nu.png",
        "constraints_rate.pdf",
        "constraints_rate.png",
    ]


def test_nlgpc_with_inactive_bounds_is_the_unconstrained_closed_form() -> None:
    s = ModelStructure(nA=2, nB=(1,))
    tn = Tuning(N1=1, N2=5, Nu=3, lam=1e-3)
    theta = np.array([[-0.6, 0.1, 0.5, 0.3]]).T
    w = np.full(10, 2.0)

    def started() -> NLGPC:
        ctl = NLGPC(s, tn, Inverter((-1e6, 1e6)), du_max=1e5)
        y, _, pad = attach(ctl, 10)
        y[pad] = 0.3
        return ctl

    ctl = started()
    G, f = ctl.predictions(theta, 0)
    z = ctl.cost.solve(
        *ctl.cost.reduce(G, f, ctl.y[ctl.pad_needed : ctl.pad_needed + 1], w[1:6])[:2]
    )
    dec = started().step(0, theta, w, ONE)
    assert not dec.clipped[0]
    assert dec.model_input[0] == pytest.approx(z[0, 0], rel=1e-12)


def test_the_blocked_first_move_reaches_row_n1_directly() -> None:
    """Method §6.1: with the initial model (a ≈ 0) the paper's map leaves x(t) ≈ unseen."""
    s = ModelStructure(nA=2, nB=(1, 1))
    theta0 = s.initial_theta(b_lead=1.0, small=1e-3)[:, None]
    tn = Tuning(N1=2, N2=3, Nu=2)
    ctl = NLGPC(s, tn, Inverter((-100.0, 100.0)))
    attach(ctl, 10)
    G, _ = ctl.predictions(theta0, 0)
    assert G[tn.N1 - 1, 0, 0] > 0.9  # x(t) = x(t+1): h0 + h1 = 1 − a1 on ŷ(t+2)
    Gx = ctl._fm.G[:, :, 0] @ (np.eye(3) - np.eye(3, k=-1))  # impulse-response matrix, x-form
    paper = Gx @ decision_map(3, 2, 1, "held")
    assert abs(paper[tn.N1 - 1, 0]) < 1e-2  # only h1 = −a1 ≈ −0.001 without the block
    _, row = run_config(compose_config(["plant=model3", "controller.Nu=2"]))
    assert row["updates"] > 0 and row["status"] != "frozen"
