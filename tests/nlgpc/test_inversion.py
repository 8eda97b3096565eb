"""Tests of the x → u step (method §7, eq. 53–57, ambiguity A14): nlgpc.controllers.inversion."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pytest
from numpy.polynomial import polynomial as npoly

from nlgpc import NLGPC, HammersteinPlant, Inverter, Tuning, run_closed_loop
from nlgpc.controllers.inversion import FALLBACKS, by_degree
from tests.oracles import gain_sign_oracle

BOUNDS = (-100.0, 100.0)


class One(NamedTuple):
    """One member's x → u step, with the fallback as its word."""

    u: float
    x: float
    clipped: bool
    fallback: str


def solve(inv: Inverter, c: np.ndarray, x: float, u_prev: float) -> One:
    """The vectorised rule for a batch of one member."""
    r = inv.solve(np.asarray(c, dtype=float)[:, None], np.array([x]), np.array([u_prev]))
    code = int(r.fallback[0])
    why = FALLBACKS[code - 1] if code else ""
    return One(float(r.u[0]), float(r.x[0]), bool(r.clipped[0]), why)


def interval(inv: Inverter, c: np.ndarray, u_prev: float) -> tuple[float, float] | None:
    """The admissible interval of one member, None without one."""
    c1 = np.asarray(c, dtype=float)[:, None]
    ok, a, b = inv.admissible(c1, np.array([u_prev]), *inv.limits(1))
    return (float(a[0]), float(b[0])) if ok[0] else None


# Model 2 (Table 1) at steady state: B1(1) u + B2(1) u² = A(1) y.
A1 = 1.0 + 0.0220 - 0.7991  # 0.2229
B1_1 = 0.0290 + 0.0269  # 0.0559
B2_1 = 0.0210 + 0.0030  # 0.0240
C_MODEL2 = np.array([0.0, B1_1, B2_1])
VERTEX = -B1_1 / (2 * B2_1)  # -1.1646: dx/du changes sign here
ROOT_RIGHT = (-B1_1 + np.sqrt(B1_1**2 + 4 * B2_1 * A1)) / (2 * B2_1)  # ≈ 2.098
ROOT_WRONG = (-B1_1 - np.sqrt(B1_1**2 + 4 * B2_1 * A1)) / (2 * B2_1)  # ≈ -4.427


def test_model2_roots_are_the_papers() -> None:
    # method §7: for model 2, y = 1 is reached at u ≈ 2.1 and at u ≈ −4.4.
    assert pytest.approx(2.1, abs=0.01) == ROOT_RIGHT
    assert pytest.approx(-4.43, abs=0.01) == ROOT_WRONG


# --- the default gain-sign rule ------------------------------------------------------------


@pytest.mark.parametrize("u_prev", [-50.0, -3.0, 0.0, 1.0, 60.0])
def test_gain_sign_picks_the_right_root_for_model2(u_prev: float) -> None:
    inv = Inverter(BOUNDS)
    res = solve(inv, C_MODEL2, A1, u_prev)
    assert res.u == pytest.approx(ROOT_RIGHT, abs=1e-10)
    assert res.fallback == "" and not res.clipped
    assert res.x == pytest.approx(A1, abs=1e-12)


def test_negative_gain_sign_takes_the_mirror_branch() -> None:
    inv = Inverter(BOUNDS, gain_sign=-1)
    assert interval(inv, C_MODEL2, 0.0) == pytest.approx((-100.0, VERTEX))
    res = solve(inv, C_MODEL2, A1, 0.0)
    assert res.u == pytest.approx(ROOT_WRONG, abs=1e-10)
    assert res.u < VERTEX


@pytest.mark.parametrize("u_prev", [-80.0, VERTEX - 1, VERTEX + 1, 80.0])
def test_admissible_interval_of_a_quadratic(u_prev: float) -> None:
    # positive gain: u > −b1/(2 b2), whichever side u(t−1) is on
    a, b = interval(Inverter(BOUNDS), C_MODEL2, u_prev)
    assert a == pytest.approx(VERTEX, abs=1e-12)
    assert b == 100.0


def test_x_below_the_minimum_is_clipped_to_the_branch_edge() -> None:
    inv = Inverter(BOUNDS)
    x_min = npoly.polyval(VERTEX, C_MODEL2)  # smallest x the model can produce
    res = solve(inv, C_MODEL2, x_min - 0.5, 2.0)
    assert res.clipped
    assert res.u == pytest.approx(VERTEX, abs=1e-12)
    assert res.x == pytest.approx(x_min, abs=1e-12)
    # just above the minimum: no clip, a root on the admissible branch
    res = solve(inv, C_MODEL2, x_min + 1e-3, 2.0)
    assert not res.clipped and res.u > VERTEX


def test_target_beyond_the_bound_gives_the_bound() -> None:
    inv = Inverter((-2.0, 3.0))
    x_max = npoly.polyval(3.0, C_MODEL2)
    res = solve(inv, C_MODEL2, x_max + 10.0, 0.0)
    assert res.clipped and res.u == 3.0
    assert res.x == pytest.approx(x_max, abs=1e-14)
    lin = solve(Inverter((-1.0, 1.0)), np.array([0.0, 2.0]), 5.0, 0.0)
    assert lin.clipped and lin.u == 1.0 and lin.x == 2.0
    lin = solve(Inverter((-1.0, 1.0)), np.array([0.0, 2.0]), -5.0, 0.0)
    assert lin.clipped and lin.u == -1.0 and lin.x == -2.0


def test_cubic_with_two_monotone_intervals() -> None:
    # x = u³ − 3u: increasing on [−3, −1] and [1, 3], decreasing between.
    c = np.array([0.0, -3.0, 0.0, 1.0])
    inv = Inverter((-3.0, 3.0))
    assert interval(inv, c, -2.0) == pytest.approx((-3.0, -1.0))
    assert interval(inv, c, 2.5) == pytest.approx((1.0, 3.0))
    assert interval(inv, c, 0.4) == pytest.approx((1.0, 3.0))  # nearest
    assert interval(inv, c, -0.4) == pytest.approx((-3.0, -1.0))
    # x = 0: the roots are −√3, 0, √3; the interval holding u(t−1) decides
    assert solve(inv, c, 0.0, -2.0).u == pytest.approx(-np.sqrt(3.0), abs=1e-10)
    assert solve(inv, c, 0.0, 2.5).u == pytest.approx(np.sqrt(3.0), abs=1e-10)
    assert solve(inv, c, 0.0, 0.4).u == pytest.approx(np.sqrt(3.0), abs=1e-10)
    # on [−3, −1] x reaches at most 2: a larger target clips at the local maximum u = −1
    res = solve(inv, c, 2.5, -2.0)
    assert res.clipped and res.u == pytest.approx(-1.0, abs=1e-12)


def test_monotone_cubic_with_an_inflection_is_one_interval() -> None:
    # x = (u − 1)³: dx/du = 3(u − 1)² ≥ 0 vanishes at u = 1 without changing sign, so the
    # whole bound interval is monotone and any target in its image is reached (no clip).
    c = npoly.polypow([-1.0, 1.0], 3)
    inv = Inverter((-3.0, 3.0))
    assert interval(inv, c, 0.0) == pytest.approx((-3.0, 3.0))
    res = solve(inv, c, 1.0, 0.0)  # root u = 2, on the other side of the inflection
    assert not res.clipped
    assert res.u == pytest.approx(2.0, abs=1e-9)


@pytest.mark.parametrize("rule", ["gain_sign", "nearest"])
@pytest.mark.parametrize("c2", [1e-6, 1e-9, 1e-12, 1e-15])
def test_nearly_linear_quadratic_is_solved_accurately(rule: str, c2: float) -> None:
    # A tiny b_02 (an estimate passing near zero): the companion-matrix root of the
    # small branch is off by ~eps·c1/c2 unless refined; the applied u must reach x.
    c = np.array([0.3, 1.0, c2])
    res = solve(Inverter(BOUNDS, rule=rule), c, 0.8, 0.0)
    assert res.fallback == "" and not res.clipped
    assert abs(res.x - 0.8) <= 1e-13
    assert res.u == pytest.approx(0.5, abs=1e-6)


def test_no_admissible_branch_uses_the_closest_x() -> None:
    # the model's gain is negative everywhere but the process gain is known positive
    inv = Inverter((-1.0, 1.0))
    c = np.array([0.0, -1.0])
    assert interval(inv, c, 0.0) is None
    res = solve(inv, c, 0.5, 0.0)
    assert res.fallback == "no_branch"
    assert res.u == pytest.approx(-0.5, abs=1e-12)
    res = solve(inv, c, 5.0, 0.0)  # x = −u is at most 1
    assert res.fallback == "no_branch" and res.u == -1.0 and res.x == 1.0


def test_linear_inversion_is_exact() -> None:
    rng = np.random.default_rng(4)
    for _ in range(200):
        c0, c1 = rng.normal(), rng.uniform(0.01, 3.0)
        sign = rng.choice([-1.0, 1.0])
        u_true = rng.uniform(-90, 90)
        c = np.array([c0, sign * c1])
        x = c0 + sign * c1 * u_true
        res = solve(Inverter(BOUNDS, gain_sign=sign), c, x, rng.uniform(-90, 90))
        assert abs(res.u - u_true) <= 1e-12 * (1 + abs(u_true)) / c1
        assert not res.clipped and res.fallback == ""


# --- the nearest rule -----------------------------------------------------------------------


def test_nearest_takes_the_root_closest_to_u_prev() -> None:
    inv = Inverter(BOUNDS, rule="nearest")
    assert solve(inv, C_MODEL2, A1, 0.0).u == pytest.approx(ROOT_RIGHT, abs=1e-10)
    res = solve(inv, C_MODEL2, A1, -3.0)  # closer to the wrong-branch root: nearest takes it
    assert res.u == pytest.approx(ROOT_WRONG, abs=1e-10) and res.fallback == ""


@pytest.mark.parametrize(("sign", "expect"), [(1.0, ROOT_RIGHT), (-1.0, ROOT_WRONG)])
def test_nearest_tie_goes_to_the_right_sign_branch(sign: float, expect: float) -> None:
    inv = Inverter(BOUNDS, rule="nearest", gain_sign=sign)
    mid = 0.5 * (ROOT_RIGHT + ROOT_WRONG)  # equidistant from both roots
    assert solve(inv, C_MODEL2, A1, mid).u == pytest.approx(expect, abs=1e-10)


def test_nearest_without_a_real_root_falls_back() -> None:
    inv = Inverter(BOUNDS, rule="nearest")
    c = np.array([1.0, 0.0, 1.0])  # x = 1 + u² ≥ 1
    res = solve(inv, c, 0.0, 0.5)
    assert res.fallback == "no_root"
    assert res.clipped and res.u == pytest.approx(0.0, abs=1e-12)  # the default rule's edge
    # real roots that lie outside the bounds count as none
    res = solve(Inverter((-1.0, 1.0), rule="nearest"), c, 10.0, 0.5)  # roots ±3
    assert res.fallback == "no_root" and res.u == 1.0


# --- the Newton rule ------------------------------------------------------------------------


def test_newton_converges_to_the_admissible_root() -> None:
    inv = Inverter(BOUNDS, rule="newton")
    res = solve(inv, C_MODEL2, A1, 1.0)
    assert res.fallback == ""
    assert res.u == pytest.approx(ROOT_RIGHT, abs=1e-9)


def test_newton_on_the_wrong_root_falls_back() -> None:
    inv = Inverter(BOUNDS, rule="newton")
    res = solve(inv, C_MODEL2, A1, -6.0)  # converges to ≈ −4.43, the wrong-sign root
    assert res.fallback == "newton"
    assert res.u == pytest.approx(ROOT_RIGHT, abs=1e-10)


def test_newton_that_diverges_falls_back() -> None:
    c = np.array([1.0, 0.0, 1.0])  # x = 1 + u²: no root for x = 0; Newton wanders
    inv = Inverter(BOUNDS, rule="newton", newton_maxiter=30)
    res = solve(inv, c, 0.0, 0.7)
    assert res.fallback == "newton"
    res = solve(inv, c, 0.0, 0.0)  # zero derivative at the start
    assert res.fallback == "newton"


# --- the realised x ------------------------------------------------------------------------


@pytest.mark.parametrize("rule", ["gain_sign", "nearest", "newton"])
def test_realised_x_is_the_polynomial_at_the_applied_u(rule: str) -> None:
    rng = np.random.default_rng(5)
    for _ in range(100):
        n = int(rng.integers(1, 4))
        c = rng.normal(size=n + 1)
        inv = Inverter((-5.0, 5.0), rule=rule, gain_sign=rng.choice([-1.0, 1.0]))
        res = solve(inv, c, float(rng.normal(scale=3.0)), float(rng.uniform(-5, 5)))
        assert -5.0 <= res.u <= 5.0
        assert res.x == npoly.polyval(res.u, c)


# --- many members at once, against the brute-force rule ------------------------------------


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_members_follow_the_brute_force_rule(n: int) -> None:
    """The gain-sign rule for 300 random polynomials at once (closed form for n <= 2,
    eigenvalues for n >= 3) against the dense-grid oracle: the interval, the clip and the
    input, member by member; no interval ⇔ the closest-x fallback."""
    rng = np.random.default_rng(n)
    S, lo, hi = 300, -2.0, 2.0
    c = rng.standard_normal((n + 1, S))
    c[1] = np.abs(c[1]) + 0.1 * (rng.uniform(size=S) < 0.8)  # mostly the right gain sign
    c[1, :20] *= -1.0  # some with the wrong sign at u = 0
    x = rng.uniform(-3, 3, S)
    u_prev = rng.uniform(-1.5, 1.5, S)
    inv = Inverter((lo, hi))
    res = inv.solve(c, x, u_prev)
    ok, a, b = inv.admissible(c, u_prev, *inv.limits(S))
    step = (hi - lo) / 200000
    for i in range(S):
        ref = gain_sign_oracle(c[:, i], float(x[i]), float(u_prev[i]), lo, hi, 1.0)
        if ref is None:
            assert not ok[i] and FALLBACKS[res.fallback[i] - 1] == "no_branch", i
            continue
        ra, rb, ru, rclip = ref
        assert ok[i] and res.fallback[i] == 0, i
        assert abs(a[i] - ra) <= 2 * step and abs(b[i] - rb) <= 2 * step, i
        edge = min(abs(res.u[i] - a[i]), abs(res.u[i] - b[i])) <= 3 * step
        # at an end of the interval the grid's own end is one step off; inside, bisection
        assert res.u[i] == pytest.approx(ru, abs=3 * step if edge else 1e-9), i
        if not edge:
            assert bool(res.clipped[i]) == rclip, i
        assert res.x[i] == npoly.polyval(res.u[i], c[:, i]), i
    assert (~ok).any()  # the no-interval case occurred


def test_a_vanishing_leading_coefficient_is_the_lower_degree() -> None:
    """A cubic whose c3 is exactly 0 is the quadratic it is, for every rule."""
    quad = np.array([[0.0, 0.0559, 0.0240]]).T
    cubic = np.vstack([quad, [[0.0]]])
    for rule in ("gain_sign", "nearest", "newton"):
        inv = Inverter(BOUNDS, rule=rule)
        args = (np.array([A1]), np.array([1.0]))
        r2, r3 = inv.solve(quad, *args), inv.solve(cubic, *args)
        assert r3.u[0] == pytest.approx(r2.u[0], abs=1e-12)
        assert r3.u[0] == pytest.approx(ROOT_RIGHT, abs=1e-10)
        assert r3.fallback[0] == r2.fallback[0]


def test_by_degree_solves_each_member_at_its_true_degree_in_member_order() -> None:
    """A batch of quartics, some with c4 = 0 and some with c4 = c3 = 0: every member's
    result is bitwise that of its own polynomial trimmed to its degree, in member order."""
    rng = np.random.default_rng(3)
    c = rng.normal(size=(5, 9))
    c[4, [1, 4, 5, 8]] = 0.0
    c[3, [4, 8]] = 0.0
    seen: list[int] = []

    def solve(cc: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        seen.append(cc.shape[0] - 1)
        return k * 1.0, cc.sum(axis=0)

    deg, total = by_degree(c, (np.arange(9),), solve, 2)
    assert list(deg) == list(range(9)) and sorted(seen) == [2, 3, 4]
    assert list(total) == [float(c[:, i].sum()) for i in range(9)]
    for rule in ("gain_sign", "nearest"):
        inv = Inverter(BOUNDS, rule=rule)
        x, up = rng.normal(size=9), rng.normal(size=9) * 0.1
        batch = inv.solve(c, x, up)
        for i in range(9):
            n = 2 if i in (4, 8) else 3 if i in (1, 5) else 4
            one = inv.solve(c[: n + 1, i : i + 1], x[i : i + 1], up[i : i + 1])
            assert (batch.u[i], batch.fallback[i]) == (one.u[0], one.fallback[0]), (rule, i)


# --- inside the controller -----------------------------------------------------------------


def test_unreachable_setpoint_is_clipped_and_counted() -> None:
    # model 2 cannot go below y ≈ −0.146 at steady state (u at the vertex)
    plant = HammersteinPlant.paper("model2", noise_var=0.0)
    ctl = NLGPC(plant.structure, Tuning(), Inverter(BOUNDS))
    w = np.full(60, -1.0)
    res = run_closed_loop(
        plant, ctl, w, rng=np.random.default_rng(0), bounds=BOUNDS, theta=plant.theta
    )
    assert not res.unstable
    assert res.counters["x_clips"] >= 50
    # clipped, u sits at the vertex of the x(u) polynomial of eq. 54, c1 u + c2 u² + r(t),
    # with c1 = b_01, c2 = b_02: the smallest x reachable at this sample
    u_edge = -0.0290 / (2 * 0.0210)
    assert np.abs(res.u[10:] - u_edge).max() <= 1e-12
    y_edge = (B1_1 * u_edge + B2_1 * u_edge**2) / A1  # the plant settles there
    assert res.y[-1] == pytest.approx(y_edge, abs=1e-3)
    # the recorded x is the realised x, not the unconstrained optimum
    _, Bs, _ = plant.structure.split(plant.theta)
    u_hist = np.r_[0.0, res.u]
    for t in range(1, 60):
        x_t = sum(
            float(Bj @ (u_hist[t + 1 - Bj.size + 1 : t + 2][::-1] ** j))
            for j, Bj in enumerate(Bs, start=1)
        )
        assert res.x[t] == pytest.approx(x_t, abs=1e-12)


def _halvings(p: np.ndarray, a: float, b: float) -> float:
    """The 200-halving bisection that ``_brent_root`` replaced (an independent reference)."""
    fa = npoly.polyval(a, p)
    lo, hi = a, b
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        fm = npoly.polyval(mid, p)
        if (fm > 0) == (fa > 0):
            lo, fa = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_hidden_root_by_brentq_is_the_brent_root() -> None:
    from nlgpc.controllers.inversion import _brent_root

    rng = np.random.default_rng(7)
    for _ in range(300):
        roots = np.sort(rng.uniform(-3.0, 3.0, 3))
        if np.min(np.diff(roots)) < 0.3:  # well separated: one root, p monotone on [a, b]
            continue
        p = npoly.polyfromroots(roots) * rng.uniform(0.1, 10.0)
        a, b = float(roots[0] - 0.5), float(0.5 * (roots[0] + roots[1]))
        got = _brent_root(p, a, b)
        assert got == pytest.approx(_halvings(p, a, b), rel=1e-13, abs=1e-15)
        assert got == pytest.approx(roots[0], rel=1e-12, abs=1e-13)


def test_hidden_root_without_a_sign_change_is_the_better_end() -> None:
    from nlgpc.controllers.inversion import _brent_root

    p = np.array([-1.0, 0.0, 0.0, 1.0])  # u³ − 1: root at 1
    assert _brent_root(p, 1.0 + 1e-12, 2.0) == 1.0 + 1e-12  # both ends positive: the nearer one
    assert _brent_root(p, -1.0, 1.0 - 1e-12) == 1.0 - 1e-12  # both negative: the nearer one
    assert _brent_root(p, 1.0, 3.0) == 1.0 and _brent_root(p, 0.0, 1.0) == 1.0  # a zero at an end
