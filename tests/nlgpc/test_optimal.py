"""nlgpc/optimal.py: the limit (full-horizon optimal control), its models and its solver.

Each test is independent of the solver where it can be: the models against the plants
themselves, the adjoints against finite differences, the linear limit against the exact
optimum of its linear programme, the committed limit against every committed controller.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import linprog

from experiments.app.io import RESULTS
from nlgpc import rk4
from nlgpc.optimal import (
    DifferenceEquation,
    SampledReactor,
    dynamics_of,
    iae_post,
    rhs_partials,
    rk4_tangent,
    smoothed_abs,
    solve,
    static_start,
)
from nlgpc.plants import CSTRParams, CSTRPlant, HammersteinPlant
from nlgpc.plants.cstr import rhs, rk4_step, scalar_held_rhs
from nlgpc.structure import ModelStructure

MODELS = ("model1", "model2", "model3", "model4")
W = np.where((np.arange(200) // 50) % 2 == 0, 1.0, 0.0)  # the paper's schedule, 1 ↔ 0
SEED = 20240616  # every test draws from a generator of its own, seeded alike


def fresh_rng() -> np.random.Generator:
    return np.random.default_rng(SEED)


def _plant_outputs(plant, u: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The plant's own y(0) … y(n−1) for the inputs u, noise-free (what a loop sees)."""
    y = [plant.reset(np.random.default_rng(0))]
    y += [plant.step(float(v)) for v in u[:-1]]
    return np.asarray(y)


@pytest.mark.parametrize("model", MODELS)
def test_difference_equation_is_the_plant(model: str) -> None:
    rng = fresh_rng()  # its own draws, whatever ran before it
    plant = HammersteinPlant.paper(model, noise_var=0.0)
    u = rng.uniform(-3.0, 3.0, 120)
    y, _ = DifferenceEquation.of(plant).forward(u)
    np.testing.assert_allclose(y, _plant_outputs(plant, u), rtol=0, atol=1e-13)


def test_reactor_is_the_plant_bit_for_bit() -> None:
    """The same rk4_step calls with the same sub-step: the same floats as CSTRPlant."""
    rng = fresh_rng()  # its own draws, whatever ran before it
    plant = CSTRPlant(n_sub=7, Ts_min=0.5)
    u = rng.uniform(1e4, 5e4, 60)
    y, sub = SampledReactor.of(plant).forward(u)
    np.testing.assert_array_equal(y, _plant_outputs(plant, u))
    assert sub.shape == (59, 7)


def test_reactor_tape_is_rk4_substeps_of_the_scalar_rhs_bit_for_bit() -> None:
    """The forward pass writes :func:`nlgpc.rk4.substeps` of
    :func:`~nlgpc.plants.cstr.scalar_held_rhs` out inline: the same outputs and the same
    sub-step start states on the tape, float for float."""
    rng = fresh_rng()
    plant = CSTRPlant(n_sub=5, Ts_min=0.5)
    dyn = SampledReactor.of(plant)
    u = rng.uniform(1e4, 5e4, 30)
    y, sub = dyn.forward(u)
    ref_sub = np.empty((u.size - 1, 5))
    T, ref_y = dyn.To0, [dyn.To0]
    for t in range(u.size - 1):
        T = rk4.substeps(scalar_held_rhs(float(u[t]), plant.params), T, dyn.h, 5, tape=ref_sub[t])
        ref_y.append(T)
    assert np.array_equal(y, ref_y) and np.array_equal(sub, ref_sub)
    assert dyn.forward(u[:1])[1].shape == (0, 5)


def _directional_fd(model, u: np.ndarray, q: np.ndarray, v: np.ndarray, h: float) -> float:  # type: ignore[no-untyped-def]
    """Central difference of qᵀy(u) along v."""
    return float(q @ (model.forward(u + h * v)[0] - model.forward(u - h * v)[0]) / (2 * h))


@pytest.mark.parametrize("model", MODELS)
def test_difference_equation_adjoint_matches_finite_differences(model: str) -> None:
    rng = fresh_rng()  # its own draws, whatever ran before it
    dyn = DifferenceEquation.of(HammersteinPlant.paper(model, noise_var=0.0))
    u, q = rng.uniform(-2.0, 4.0, 80), rng.standard_normal(80)
    _, tape = dyn.forward(u)
    g = dyn.adjoint(u, tape, q)
    for k in (0, 1, 17, 40, 77, 78, 79):  # single inputs, the last ones too (no effect)
        e = np.zeros(80)
        e[k] = 1.0
        assert g[k] == pytest.approx(_directional_fd(dyn, u, q, e, 1e-6), rel=1e-6, abs=1e-10)
    for _ in range(3):  # random directions: every input at once
        v = rng.standard_normal(80)
        assert g @ v == pytest.approx(_directional_fd(dyn, u, q, v, 1e-6), rel=1e-6)
    assert g[-1] == 0.0  # u(n−1) moves no output of the run


def test_difference_equation_adjoint_with_lag_dead_time_and_rest() -> None:
    """A structure the paper's models do not have: bilinear lag 1, nonzero rest values."""
    rng = fresh_rng()  # its own draws, whatever ran before it
    s, th = ModelStructure.from_polynomials([1.0, -0.6, 0.1], [[0.3, 0.2], [0.05]], [0.02, 0.01],
                                            lag=1)  # fmt: skip
    dyn = DifferenceEquation(s, th, y_rest=0.4, u_rest=-0.3)
    s_d, th_d = ModelStructure.from_polynomials([1.0, -0.5], [[0.4, 0.1], [0.1]], d=2)
    dyn_d = DifferenceEquation(s_d, th_d)
    for m in (dyn, dyn_d):
        u, q = rng.uniform(-1.0, 1.0, 40), rng.standard_normal(40)
        _, tape = m.forward(u)
        g = m.adjoint(u, tape, q)
        v = rng.standard_normal(40)
        assert g @ v == pytest.approx(_directional_fd(m, u, q, v, 1e-6), rel=1e-6)
    assert dyn_d.delay == 3


def test_linear_filter_and_sample_by_sample_recursions_agree() -> None:
    """Without a bilinear term the recursions run as the filter 1/A (lfilter); a zero
    bilinear term takes the sample-by-sample path: the same outputs and gradient, from
    rest values that are not zero."""
    rng = fresh_rng()  # its own draws, whatever ran before it
    A, B = [1.0, -0.9, 0.2], [[0.3, 0.2], [0.05, 0.01]]
    s_f, th_f = ModelStructure.from_polynomials(A, B)
    s_l, th_l = ModelStructure.from_polynomials(A, B, [0.0, 0.0])
    filt = DifferenceEquation(s_f, th_f, y_rest=0.7, u_rest=0.2)
    loop = DifferenceEquation(s_l, th_l, y_rest=0.7, u_rest=0.2)
    u, q = rng.uniform(-1.0, 2.0, 60), rng.standard_normal(60)
    (yf, tf), (yl, tl) = filt.forward(u), loop.forward(u)
    np.testing.assert_allclose(yf, yl, rtol=1e-13, atol=1e-13)
    assert yf[0] == pytest.approx(0.7 * 0.9 - 0.7 * 0.2 + 0.5 * 0.2 + 0.06 * 0.04)
    np.testing.assert_allclose(filt.adjoint(u, tf, q), loop.adjoint(u, tl, q), rtol=1e-12)


def test_rhs_partials_are_the_plants_rhs_and_its_derivatives() -> None:
    p = CSTRParams()
    T, F = np.array([455.0, 463.0, 473.0, 480.0]), np.array([1e4, 2e4, 3e4, 5e4])
    f, fT, fF = rhs_partials(T, F, p)
    np.testing.assert_allclose(f, [rhs(a, b, p) for a, b in zip(T, F, strict=True)], rtol=1e-13)
    h = 1e-4
    dT = [(rhs(a + h, b, p) - rhs(a - h, b, p)) / (2 * h) for a, b in zip(T, F, strict=True)]
    dF = [(rhs(a, b + 1.0, p) - rhs(a, b - 1.0, p)) / 2.0 for a, b in zip(T, F, strict=True)]
    np.testing.assert_allclose(fT, dT, rtol=1e-7)
    np.testing.assert_allclose(fF, dF, rtol=1e-9)


def test_rk4_tangent_matches_finite_differences_of_the_plants_rk4_step() -> None:
    p, h = CSTRParams(), 1.0 / 60 / 20
    T, F = np.array([458.0, 466.0, 473.0, 479.0]), np.array([1e4, 1.5e4, 3e4, 5e4])
    dT, dF = rk4_tangent(T, F, h, p)
    for i in range(T.size):
        a, b = float(T[i]), float(F[i])
        fd_T = (rk4_step(a + 1e-4, b, h, p) - rk4_step(a - 1e-4, b, h, p)) / 2e-4
        fd_F = (rk4_step(a, b + 1.0, h, p) - rk4_step(a, b - 1.0, h, p)) / 2.0
        assert dT[i] == pytest.approx(fd_T, rel=1e-8)
        assert dF[i] == pytest.approx(fd_F, rel=1e-6)


def test_scalar_rhs_is_rhs_bit_for_bit() -> None:
    """The forward pass's float right-hand side gives rhs's floats, numbers or arrays."""
    p, rng = CSTRParams(), np.random.default_rng(7)  # its own: the others' rng draws stay
    To = rng.uniform(300.0, 900.0, 2000)
    Fi = rng.uniform(1e4, 5e4, 2000)
    fast = [scalar_held_rhs(float(f), p)(float(t)) for t, f in zip(To, Fi, strict=True)]
    np.testing.assert_array_equal(fast, rhs(To, Fi, p))
    assert scalar_held_rhs(np.float64(2e4), p)(450.0) == rhs(450.0, 2e4, p)


def test_reactor_adjoint_matches_finite_differences() -> None:
    rng = fresh_rng()  # its own draws, whatever ran before it
    plant = CSTRPlant()
    dyn = SampledReactor.of(plant)
    n = 40
    u = rng.uniform(1.2e4, 3e4, n)
    q = rng.standard_normal(n)
    _, tape = dyn.forward(u)
    g = dyn.adjoint(u, tape, q)
    for k in (0, 5, 20, 38):
        e = np.zeros(n)
        e[k] = 1.0
        assert g[k] == pytest.approx(_directional_fd(dyn, u, q, e, 1.0), rel=1e-6)
    v = rng.standard_normal(n) * 1e3
    assert g @ v == pytest.approx(_directional_fd(dyn, u, q, v, 1e-3), rel=1e-6)
    assert g[-1] == 0.0


def test_smoothed_abs_is_bracketed_and_tightens_to_the_iae() -> None:
    rng = fresh_rng()  # its own draws, whatever ran before it
    e = np.concatenate([rng.standard_normal(500) * 10.0 ** rng.uniform(-8, 1, 500), [0.0]])
    iae = float(np.abs(e).sum())
    gaps = []
    for eps in (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6):
        s, ds = smoothed_abs(e, eps)
        assert np.all(s <= np.abs(e)) and np.all(s >= np.abs(e) - eps)
        assert np.all(np.abs(ds) <= 1.0)
        gaps.append(iae - float(s.sum()))
        assert 0.0 <= gaps[-1] <= e.size * eps
        h = 1e-4 * np.sqrt(e * e + eps * eps)  # a step on the scale of the kink
        fd = (smoothed_abs(e + h, eps)[0] - smoothed_abs(e - h, eps)[0]) / (2 * h)
        np.testing.assert_allclose(ds, fd, rtol=1e-6, atol=1e-9)
    assert all(b < a for a, b in itertools.pairwise(gaps))  # tighter every stage
    assert gaps[-1] < 1e-3
    s0, d0 = smoothed_abs(e, 0.0)
    np.testing.assert_array_equal(s0, np.abs(e))
    np.testing.assert_array_equal(d0, np.sign(e))


def test_model1_with_preview_is_deadbeat() -> None:
    """Model 1 is linear with a stable inverse: the schedule known, the inputs can put
    y(t) on w(t) at every sample, |u| ≤ 100 allowing; the limit finds it."""
    plant = HammersteinPlant.paper("model1", noise_var=0.0)
    dyn = dynamics_of(plant)
    lim = solve(dyn, W, 50, (-100.0, 100.0), {"rest": np.zeros(200)})
    assert lim.iae < 1e-6
    assert np.all(np.abs(lim.u) <= 100.0)
    assert iae_post(W, _plant_outputs(plant, lim.u), 50) < 1e-6  # the plant agrees
    assert all(s.status == 0 for s in lim.runs[0].stages)


def test_linear_limit_is_the_exact_optimum_of_its_linear_programme() -> None:
    """On the linear model 1 with |u| ≤ 2 (no deadbeat) the IAE is convex in u and the
    exact minimum is an LP: min Σ s, −s ≤ w − G u ≤ s, |u| ≤ 2 (G from unit impulses)."""
    n, first, bound = 80, 20, 2.0
    w = np.where((np.arange(n) // 20) % 2 == 0, 1.0, 0.0)
    plant = HammersteinPlant.paper("model1", noise_var=0.0)
    G = np.column_stack([_plant_outputs(plant, np.eye(n)[k]) for k in range(n)])[first:]
    m = n - first
    c = np.concatenate([np.zeros(n), np.ones(m)])
    A = np.block([[-G, -np.eye(m)], [G, -np.eye(m)]])
    b = np.concatenate([-w[first:], w[first:]])
    bounds = [(-bound, bound)] * n + [(0, None)] * m
    lp = linprog(c, A_ub=A, b_ub=b, bounds=bounds, method="highs")
    assert lp.status == 0 and lp.fun > 1.0  # the bound binds: far from deadbeat
    dyn = dynamics_of(plant)
    lim = solve(dyn, w, first, (-bound, bound), {"rest": np.zeros(n)})
    assert lim.iae == pytest.approx(lp.fun, rel=1e-6)
    assert lim.iae >= lp.fun - 1e-9  # never below the true minimum


def test_cstr_limit_respects_the_fi_bounds_and_rests_on_the_lower_one() -> None:
    """A short schedule 473 → 463 → 473 K: the feed stays in [1e4, 5e4] kg/h, the plant
    accepts it, and on the way up (heating: less feed) it sits on its lower bound."""
    plant = CSTRPlant()
    w = np.repeat([473.0, 463.0, 473.0], [10, 15, 15])
    dyn = dynamics_of(plant)
    lo, hi = 1e4, 5e4
    lim = solve(dyn, w, 10, (lo, hi), {"static": static_start(dyn, w, (lo, hi))})
    assert lim.u.min() >= lo and lim.u.max() <= hi
    assert np.all(lim.u[24:30] == lo)  # the slow rise to 473 K: Fi on its lower bound
    y = _plant_outputs(plant, lim.u)
    np.testing.assert_array_equal(y, lim.y)
    assert lim.iae == pytest.approx(iae_post(w, y, 10), rel=1e-12)
    assert lim.iae < iae_post(w, _plant_outputs(plant, static_start(dyn, w, (lo, hi))), 10)


def test_best_found_is_the_lowest_over_starts_and_stages() -> None:
    plant = HammersteinPlant.paper("model2", noise_var=0.0)
    dyn = dynamics_of(plant)
    w, n = W[:80], 80
    lim = solve(dyn, w, 20, (-100.0, 100.0), {"rest": np.zeros(n), "two": np.full(n, 2.0)},
                stages=(1e-1, 1e-3))  # fmt: skip
    assert lim.iae == min(r.iae for r in lim.runs)
    assert lim.start in {"rest", "two"}
    for r in lim.runs:
        assert r.iae <= r.iae_start
        assert r.iae == min([r.iae_start, *(s.iae for s in r.stages)])
        assert [s.eps for s in r.stages] == [1e-1, 1e-3]  # ε in the setpoint span's units
    v = [r.iae for r in lim.runs]
    assert lim.gap == pytest.approx((max(v) - min(v)) / min(v))


def test_static_start_holds_each_level_in_steady_state() -> None:
    for model in MODELS:
        plant = HammersteinPlant.paper(model, noise_var=0.0)
        dyn = dynamics_of(plant)
        for level in (0.0, 1.0, 0.5):
            u = dyn.steady_input(level, (-100.0, 100.0))
            assert plant.steady_state_output(u) == pytest.approx(level, abs=1e-12)
        u = static_start(dyn, W, (-100.0, 100.0))
        assert u[49] == dyn.steady_input(0.0, (-100.0, 100.0))  # one sample ahead of t = 50
        assert u[48] == dyn.steady_input(1.0, (-100.0, 100.0))
    reactor = dynamics_of(CSTRPlant())
    assert reactor.steady_input(473.0, (1e4, 5e4)) == pytest.approx(10071.33, rel=1e-6)
    assert reactor.steady_input(457.0, (1e4, 5e4)) == 5e4  # clipped to the bounds


def test_bad_input_is_refused_with_one_line() -> None:
    dyn = dynamics_of(HammersteinPlant.paper("model1", noise_var=0.0))
    good = {"rest": np.zeros(200)}
    with pytest.raises(ValueError, match=r"^bounds\[0\]: must be finite"):
        solve(dyn, W, 50, (-math.inf, 1.0), good)
    with pytest.raises(ValueError, match=r"^first: must be < len"):
        solve(dyn, W, 200, (-1.0, 1.0), good)
    with pytest.raises(ValueError, match=r"^starts: 'short' must be 200 finite inputs"):
        solve(dyn, W, 50, (-1.0, 1.0), {"short": np.zeros(10)})
    with pytest.raises(ValueError, match=r"^starts: needs at least one"):
        solve(dyn, W, 50, (-1.0, 1.0), {})
    with pytest.raises(ValueError, match=r"^stages: must be a non-empty decreasing"):
        solve(dyn, W, 50, (-1.0, 1.0), good, stages=(1e-3, 1e-2))
    with pytest.raises(ValueError, match=r"^plant: the limit is computed for the undisturbed"):
        dynamics_of(HammersteinPlant.paper("model2", load_step=[10, 0.1]))
    with pytest.raises(ValueError, match=r"^plant: the limit is computed for the undisturbed"):
        dynamics_of(CSTRPlant(Ti_step=(10, 458.0)))
    with pytest.raises(ValueError, match=r"^plant: must be a HammersteinPlant or a CSTRPlant"):
        dynamics_of(object())


def test_committed_limit_is_below_every_controller_on_every_model() -> None:
    """The committed limit against every committed noise-free controller row: it is the
    best found without any of them (NLGPC's input is only a start), so this checks the
    solver. The same for the whole-run limit and the whole run's IAE."""
    y = pd.read_csv(RESULTS / "yardsticks.csv")
    free = y[~y["noise"].astype(bool)]
    models = set(free["model"])
    assert models == {*MODELS, "cstr"}
    for model in models:
        m = free[free["model"] == model].set_index("controller")
        lim = float(m.loc["optimal", "median_iae_post"])
        others = m.drop(index=["optimal"])["median_iae_post"].astype(float)
        assert np.all(lim <= others + 1e-9), model
        # the whole-run limit against every controller's whole-run IAE (its measure)
        whole = float(m.loc["optimal_whole", "median_iae_whole"])
        rest = m.drop(index=["optimal_whole"])["median_iae_whole"].astype(float)
        assert np.all(whole <= rest + 1e-9), model
        assert float(m.loc["optimal", "ratio_to_optimal"]) == 1.0
        assert (m.drop(index=["optimal"])["ratio_to_optimal"].astype(float) >= 1.0).all(), model
    assert float(free.set_index(["model", "controller"]).loc[("model1", "optimal"),
                                                          "median_iae_post"]) < 1e-6  # fmt: skip


def test_screened_starts_carried_on_repeat_the_whole_run_bit_for_bit() -> None:
    """A two-phase multistart: screened starts run the first stage, the ``keep`` best go
    on; a start carried on has the same stages as the same start run whole (so the
    regression's re-run of a best start alone reproduces it).

    The inputs are bounded by ±2 (not ±100): the limit is then far from deadbeat, the four
    starts end the first stage at distinct IAEs, and each solve takes a fraction of a
    second (within ±100 the random starts wander for tens of seconds); the bit-for-bit
    claim does not depend on the bounds. The starts come from a generator of their own, so
    they do not depend on the order the tests run in.
    """
    st = ModelStructure(nA=2, nB=(1, 1))
    model = DifferenceEquation(st, [0.022, -0.7991, 0.029, 0.0269, 0.021, 0.003])
    w = np.where((np.arange(40) // 10) % 2 == 0, 1.0, 0.0)
    rng = np.random.default_rng(20240616)
    starts = {f"s{i}": rng.uniform(-2, 2, w.size) for i in range(4)}
    stages = (1e-1, 1e-2, 1e-3)
    bounds = (-2.0, 2.0)
    lim = solve(model, w, 10, bounds, starts, stages=stages, screened=list(starts), keep=2)
    runs = {r.name: r for r in lim.runs}
    carried = [n for n, r in runs.items() if len(r.stages) == len(stages)]
    assert len(carried) == 2 and all(len(r.stages) in (1, 3) for r in runs.values())
    first = sorted(runs, key=lambda n: runs[n].stages[0].iae)
    assert set(carried) == set(first[:2])  # the best by the first stage's exact IAE
    assert runs[first[1]].stages[0].iae < runs[first[2]].stages[0].iae  # no tie at the cut
    for name in carried:
        alone = solve(model, w, 10, bounds, {name: starts[name]}, stages=stages)
        assert alone.runs[0].stages == runs[name].stages
        np.testing.assert_array_equal(alone.runs[0].u, runs[name].u)
    with pytest.raises(ValueError, match="screened"):
        solve(model, w, 10, bounds, starts, stages=stages, screened=["nope"])
