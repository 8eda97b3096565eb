"""nlgpc/bounds.py: the certified lower bounds of the limit, and the limit as a floor.

Each test rests on something independent of the relaxation: the plant's own recursion,
a closed-form optimum, a brute-force grid, a second LP formulation (the outputs
eliminated, solved by HiGHS's interior point method), weak duality at arbitrary
multipliers, and the committed results.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import linprog

from experiments.app.io import RESULTS
from experiments.studies import limit_bounds as lb
from nlgpc.bounds import Lifted, Problem, branch_and_bound, dual_bound, obbt, relax
from nlgpc.optimal import DifferenceEquation
from nlgpc.structure import ModelStructure

SEED = 25  # every test draws from a generator of its own, seeded alike


def fresh_rng() -> np.random.Generator:
    return np.random.default_rng(SEED)


# models 2 and 3 of Table 1 (eq. 59, 60), written out: A, B_1, B_2
MODEL2 = ([0.022, -0.7991], [0.029, 0.0269], [0.021, 0.003])
MODEL3 = ([0.022, -0.7991], [0.029, 0.0269, 0.0156], [0.021, 0.003, 0.0023])


def _model(a, b1, b2=None, d=0):  # type: ignore[no-untyped-def]
    bs = [b1] if b2 is None else [b1, b2]
    st = ModelStructure(nA=len(a), nB=tuple(len(b) - 1 for b in bs), d=d)
    return DifferenceEquation(st, np.concatenate([a, *bs]))


def _box(m: int, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    return np.full(m, lo), np.full(m, hi)


@pytest.mark.parametrize("coeffs", [MODEL2, MODEL3])
@pytest.mark.parametrize("d", [0, 2])
def test_lifted_outputs_are_the_plants_recursion(coeffs, d) -> None:  # type: ignore[no-untyped-def]
    """y = y_0 + H_1 u + H_2 u² equals DifferenceEquation.forward, and the LP's
    equalities hold at (u, u², y) of the recursion."""
    rng = fresh_rng()  # its own draws, whatever ran before it
    model = _model(*coeffs, d=d)
    n = 60
    L = Lifted.of(model, n)
    u = rng.uniform(-3, 3, n)
    u[L.m :] = u[L.m - 1]
    y, _ = model.forward(u)
    np.testing.assert_allclose(L.outputs(u[: L.m]), y, rtol=0, atol=1e-12)
    prob = Problem(L, model, np.ones(n), 5)
    x = np.concatenate([u[: L.m], u[: L.m] ** 2, y, np.zeros(prob.nw)])
    np.testing.assert_allclose(prob.E @ x, prob.f, rtol=0, atol=1e-12)


def test_lifted_refuses_a_bilinear_plant() -> None:
    st = ModelStructure(nA=2, nB=(1, 1), nBbl=1)
    model = DifferenceEquation(st, [0.022, -0.7991, 0.029, 0.0269, 0.023, 0.0012, 0.021, 0.003])
    with pytest.raises(ValueError, match="bilinear"):
        Lifted.of(model, 20)


def test_one_sample_bound_is_the_closed_form_optimum() -> None:
    """y(1) = b1 u + b2 u² with the target below the parabola's minimum: the true minimum
    of |w − y(1)| is f_min − w, f_min = −b1²/(4 b2); the convex relaxation is exact for
    one input, so the bound reaches it from below."""
    b1, b2, w1 = 0.5, 2.0, -1.0
    model = _model([0.0], [b1], [b2])
    L = Lifted.of(model, 2)
    prob = Problem(L, model, np.array([0.0, w1]), 1)
    true = -(b1**2) / (4 * b2) - w1
    rel = relax(prob, *_box(L.m, -10.0, 10.0))
    assert rel.bound <= true
    assert rel.bound == pytest.approx(true, abs=1e-6)


def _brute(prob: Problem, lo: float, hi: float, k: int) -> float:
    """The least exact IAE over a k-point grid of every input (an upper bound of the
    true minimum: the bound must be below it)."""
    g = np.linspace(lo, hi, k)
    U = np.array(list(itertools.product(g, repeat=prob.m)))
    H1, H2 = prob.lifted.H
    Y = prob.lifted.y0 + U @ H1.T + (U * U) @ H2.T
    iae = np.abs(prob.w[prob.first :] - Y[:, prob.first :]).sum(axis=1)
    assert prob.iae(U[np.argmin(iae)]) == pytest.approx(iae.min(), abs=1e-12)
    return float(iae.min())


def test_bounds_are_below_a_brute_force_optimum() -> None:
    """Three inputs of model 2's dynamics, a step down the plant cannot follow: every
    step's bound (plain LP, cuts, OBBT, branch and bound) lies below the least IAE of a
    61³ grid, and the branch and bound's bound never decreases."""
    a, b1, b2 = MODEL2
    model = _model(a, b1, b2)
    n = 4
    L = Lifted.of(model, n)
    w = np.array([0.0, 1.0, 0.0, 0.0])
    prob = Problem(L, model, w, 1)
    grid = _brute(prob, -6.0, 6.0, 61)
    lo, hi = _box(L.m, -6.0, 6.0)
    tg = [list(np.linspace(-6.0, 6.0, 3)) for _ in range(L.m)]
    plain = relax(prob, lo, hi, tg, rounds=1)
    cut = relax(prob, lo, hi, tg)
    lo2, hi2 = obbt(prob, lo, hi, tg, grid)
    tight = relax(prob, lo2, hi2, tg)
    bb = branch_and_bound(prob, lo2, hi2, tg, grid, gap=1e-4, max_nodes=60)
    for b in (plain.bound, cut.bound, tight.bound, *bb.bounds):
        assert b <= grid + 1e-12
    assert plain.bound <= cut.bound + 1e-9
    assert np.all(np.diff(bb.bounds) >= 0)
    assert bb.bounds[-1] > 0.5 * grid  # and it is no trivial bound


def _dense_lp(prob: Problem, lo: np.ndarray, hi: np.ndarray, tg: list[list[float]]) -> float:
    """The same relaxation with the outputs eliminated (y = y_0 + H_1 u + H_2 v, dense),
    built here from the impulse responses, solved by HiGHS's interior point method."""
    m, nw = prob.m, prob.nw
    G1, G2 = (H[prob.first :] for H in prob.lifted.H)
    r = (prob.w - prob.lifted.y0)[prob.first :]
    eye = np.eye(nw)
    rows = [np.hstack([-G1, -G2, -eye]), np.hstack([G1, G2, -eye])]
    rhs = [-r, r]
    for k in range(m):
        for a in tg[k]:
            row = np.zeros(2 * m + nw)
            row[k], row[m + k] = 2 * a, -1.0
            rows.append(row[None, :])
            rhs.append(np.array([a * a]))
        row = np.zeros(2 * m + nw)
        row[k], row[m + k] = -(lo[k] + hi[k]), 1.0
        rows.append(row[None, :])
        rhs.append(np.array([-lo[k] * hi[k]]))
    c = np.concatenate([np.zeros(2 * m), np.ones(nw)])
    vhi = np.maximum(lo**2, hi**2)
    bounds = [*zip(lo, hi, strict=True), *((0.0, v) for v in vhi), *((0.0, None),) * nw]
    res = linprog(c, A_ub=np.vstack(rows), b_ub=np.concatenate(rhs), bounds=bounds,
                  method="highs-ipm")  # fmt: skip
    assert res.status == 0
    return float(res.fun)


def test_lp_agrees_with_a_second_formulation() -> None:
    """The sparse LP (outputs as variables, dynamics as equalities) and the dense one
    (outputs eliminated), same cuts: the same optimum; the certified bound just below."""
    model = _model(*MODEL3)
    n = 40
    L = Lifted.of(model, n)
    w = np.where((np.arange(n) // 10) % 2 == 0, 1.0, 0.0)
    prob = Problem(L, model, w, 10)
    lo, hi = _box(L.m, -8.0, 8.0)
    tg = [list(np.linspace(-8.0, 8.0, 5)) for _ in range(L.m)]
    rel = relax(prob, lo, hi, [list(t) for t in tg], rounds=1)
    dense = _dense_lp(prob, lo, hi, tg)
    assert rel.objective == pytest.approx(dense, rel=1e-7, abs=1e-8)
    assert rel.bound <= rel.objective + 1e-12
    assert rel.bound == pytest.approx(rel.objective, rel=1e-6, abs=1e-7)


def test_dual_bound_holds_at_any_multipliers() -> None:
    """Weak duality: the Lagrangian value at random λ ≥ 0, μ is below the LP's optimum
    (and the certified bound at HiGHS's multipliers is the best of them)."""
    rng = fresh_rng()  # its own draws, whatever ran before it
    model = _model(*MODEL2)
    L = Lifted.of(model, 30)
    w = np.where(np.arange(30) >= 10, 1.0, 0.0)
    prob = Problem(L, model, w, 5)
    lo, hi = _box(L.m, -5.0, 5.0)
    tg = [list(np.linspace(-5.0, 5.0, 7)) for _ in range(L.m)]
    lp = prob.build(lo, hi, tg, None)
    rel = relax(prob, lo, hi, tg, rounds=1)
    for _ in range(20):
        lam = rng.exponential(0.1, lp.A.shape[0])
        mu = rng.normal(0.0, 0.5, lp.E.shape[0])
        val, err = dual_bound(lp, lam, mu)
        assert val <= rel.objective and err >= 0
        assert val <= rel.bound + 1e-9


def test_floor_problems_flag_a_controller_below_the_limit() -> None:
    """The committed table passes; a controller moved below a limit, or a lower bound
    above its upper, is one line each."""
    yard = pd.read_csv(RESULTS / "yardsticks.csv")
    assert lb.floor_problems(yard) == []
    bad = yard.copy()
    i = bad.index[(bad["model"] == "model3") & (bad["controller"] == "nmpc_local_N10")
                  & ~bad["noise"].astype(bool)][0]  # fmt: skip
    lim = lb.limits_of(yard)["model3", "whole"]
    bad.loc[i, "median_iae_whole"] = 0.96 * lim
    (line,) = lb.floor_problems(bad)
    assert "model3 whole: nmpc_local_N10" in line
    rows = pd.DataFrame(
        [
            {
                "model": "model2",
                "window": "post",
                "method": "lp",
                "upper": 1.0,
                "lower": 2.0,
                "certified": True,
            }
        ]
    )
    assert len(lb.floor_problems(yard, rows)) == 2  # not the limit, and above it


def test_gap_of_zero_limits() -> None:
    assert lb.gap_of(2.0, 1.0) == 1.0
    assert lb.gap_of(1e-9, -1e-8) == 0.0  # model 1: both zero to the solver's precision
    assert math.isinf(lb.gap_of(1.0, 0.0))


def test_report_table_of_the_bounds() -> None:
    """REPORT.md's table: per model and window the limit, each step's bound and the gap
    of the last step; model 4 labelled uncertified."""
    from experiments.report.yardsticks import bounds_lines

    rows = pd.DataFrame(
        [
            {"model": "model2", "window": "post", "method": "lp", "upper": 3.5, "lower": 3.0,
             "gap": 0.5 / 3.0, "certified": True, "starts": 30},
            {"model": "model2", "window": "post", "method": "cuts", "upper": 3.5, "lower": 3.4,
             "gap": 0.1 / 3.4, "certified": True, "starts": 30},
            {"model": "model4", "window": "post", "method": "multistart", "upper": 3.0,
             "lower": math.nan, "gap": math.nan, "certified": False, "starts": 30},
        ]
    )  # fmt: skip
    text = "\n".join(bounds_lines(rows))
    line2 = next(s for s in text.splitlines() if s.startswith("| model2"))
    line4 = next(s for s in text.splitlines() if s.startswith("| model4"))
    assert "0.02941" in line2 and "3.4" in line2
    assert "uncertified" in line4
    assert bounds_lines(None) == []
