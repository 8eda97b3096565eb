"""The one RK4 integrator (nlgpc/rk4.py): closed forms, DOP853, the guard and the tape."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nlgpc import rk4
from tests.oracles import dop853


def _lotka_volterra(x: np.ndarray) -> np.ndarray:
    """A nonlinear two-state system with a curved orbit (no closed form over a sample)."""
    return np.array([1.1 * x[0] - 0.4 * x[0] * x[1], 0.1 * x[0] * x[1] - 0.4 * x[1]])


@pytest.mark.parametrize("z", [-0.7, -0.1, 0.3])
def test_one_step_of_a_linear_system_is_the_fourth_order_taylor_polynomial(z: float) -> None:
    # dx/dt = λx over h multiplies x by 1 + z + z²/2 + z³/6 + z⁴/24, z = λh
    lam, h, x0 = z / 0.25, 0.25, 3.0
    want = x0 * (1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)
    assert rk4.step(lambda x: lam * x, x0, h) == pytest.approx(want, rel=1e-15)


def test_substeps_agree_with_dop853_on_a_nonlinear_system() -> None:
    x0, T = np.array([10.0, 5.0]), 2.0
    want = dop853(_lotka_volterra, x0, T, tol=1e-13)
    got = rk4.substeps(_lotka_volterra, x0, T / 400, 400)
    assert np.max(np.abs(got - want)) < 1e-7
    assert np.max(np.abs(got - want)) > 0.0  # a different method, not a copy of it


def test_the_observed_order_is_four() -> None:
    x0, T = np.array([10.0, 5.0]), 2.0
    want = dop853(_lotka_volterra, x0, T, tol=1e-13)
    errors = [
        np.max(np.abs(rk4.substeps(_lotka_volterra, x0, T / n, n) - want)) for n in (20, 40, 80)
    ]
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert all(3.7 <= q <= 4.3 for q in orders), orders


def test_substeps_are_the_steps_one_after_another_bit_for_bit() -> None:
    x = np.array([10.0, 5.0])
    by_hand = x
    for _ in range(7):
        by_hand = rk4.step(_lotka_volterra, by_hand, 0.01)
    assert np.array_equal(rk4.substeps(_lotka_volterra, x, 0.01, 7), by_hand)


def test_the_tape_holds_each_substep_start() -> None:
    tape = np.empty(5)
    end = rk4.substeps(lambda x: -x, 1.0, 0.1, 5, tape=tape)
    factor = rk4.step(lambda x: -x, 1.0, 0.1)
    assert tape == pytest.approx(factor ** np.arange(5), rel=1e-14)
    assert end == pytest.approx(factor**5, rel=1e-14)


def test_a_guard_that_says_stop_ends_the_sample_where_it_stopped() -> None:
    calls: list[float] = []

    def guard(before: float, after: float) -> tuple[float, bool]:
        calls.append(after)
        return after, after < 1.5

    end = rk4.substeps(lambda x: x, 1.0, 0.1, 100, guard=guard)  # e^t passes 1.5 at t ≈ 0.41
    assert len(calls) == 5
    assert end == calls[-1] >= 1.5 > calls[-2]
