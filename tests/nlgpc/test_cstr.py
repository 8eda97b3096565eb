"""Tests of the adiabatic CSTR (eq. 75 of Katende & Jutan 1996; method §2.2)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from nlgpc.plants.base import Plant
from nlgpc.plants.cstr import (
    CSTRParams,
    CSTRPlant,
    feed_minimum,
    rhs,
    rk4_sample,
    rk4_step,
    steady_state_feed,
    steady_states,
)
from tests.oracles import dop853

P = CSTRParams()
MIN = 1.0 / 60.0  # one minute in hours


def reference(To: float, Fi: float, t_hours: float, tol: float = 1e-12) -> float:
    """Tight DOP853 solution of eq. 75 from ``To`` over ``t_hours`` with Fi constant."""
    return float(dop853(lambda x: rhs(x[0], Fi, P), [To], t_hours, tol)[0])


# ---------------------------------------------------------------- closed forms


def test_rhs_is_zero_at_steady_state_and_matches_eq75() -> None:
    To, Fi = 470.0, 1.2e4
    by_hand = (
        Fi * 0.85 * (456.0 - To) + 2.265e9 * 231.5 * 785.0 * math.exp(-20456.0 / (1.9872 * To))
    ) / (166.7 * 0.85)
    assert rhs(To, Fi, P) == pytest.approx(by_hand, rel=1e-14)
    assert abs(rhs(To, steady_state_feed(To, P), P)) < 1e-9


def test_rk4_step_is_exact_for_the_linear_part() -> None:
    # With k0 = tiny the balance is linear, dTo/dt' = −(Fi/M)(To − Ti), and one
    # RK4 step multiplies the deviation by the 4th-order Taylor polynomial of e^{-z}.
    p = CSTRParams(k0=1e-300)
    To, Fi, h = 480.0, 2e4, 0.5 * MIN
    z = Fi / p.M * h
    expected = p.Ti + (To - p.Ti) * (1 - z + z**2 / 2 - z**3 / 6 + z**4 / 24)
    assert rk4_step(To, Fi, h, p) == pytest.approx(expected, rel=1e-14)


# ------------------------------------------------ integration: two formulations


@pytest.mark.parametrize("To", [463.0, 473.0, 478.0])
@pytest.mark.parametrize("Fi", [1e4, 1.5e4, 3e4, 5e4])
def test_one_sample_agrees_with_dop853(To: float, Fi: float) -> None:
    # n_sub = 10 (h = 0.1 min, half the default 20) is within 1e-6 K only for Fi <= 1e4:
    # the error grows like (h Fi/M)^4 and measures 1.6e-4 K at Fi = 3e4 and
    # 5.1e-4 K at Fi = 5e4 (the upper bound). n_sub = 60 is within 1e-6 K everywhere.
    want = reference(To, Fi, 1.0 * MIN)
    for n_sub, tol in ((10, 1e-3), (60, 1e-6)):
        got = rk4_sample(To, Fi, 1.0 * MIN, n_sub, P)
        assert abs(got - want) < tol, f"n_sub={n_sub}: |RK4 − DOP853| = {abs(got - want):.3g} K"
    if Fi <= 1e4:
        assert abs(rk4_sample(To, Fi, 1.0 * MIN, 10, P) - want) < 1e-6


def test_observed_order_of_accuracy_is_four() -> None:
    # From 483 K (just below the unstable steady state at Fi = 1e4) the solution
    # curves over Ts = 4 min; n_sub = 1 is not yet asymptotic (ratio 3.59), so
    # start at 2 sub-steps. The reference is far tighter than the smallest error.
    To, Fi, Ts = 483.0, 1e4, 4.0 * MIN
    want = reference(To, Fi, Ts, tol=1e-13)
    errors = [abs(rk4_sample(To, Fi, Ts, n, P) - want) for n in (2, 4, 8, 16)]
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(3)]
    assert errors[-1] > 1e-10  # still far above the reference's own error
    assert all(3.6 <= q <= 4.4 for q in orders), f"observed orders {orders}"


def test_plant_step_equals_the_pure_core() -> None:
    plant = CSTRPlant(Ts_min=2.0, n_sub=7, To0=470.0)
    y = plant.reset(np.random.default_rng(0))
    assert y == 470.0
    for Fi in (1.2e4, 2e4, 1.1e4):
        expected = rk4_sample(plant.state, Fi, 2.0 * MIN, 7, P)
        assert plant.step(Fi) == expected  # same arithmetic, bit for bit


# ---------------------------------------------------------- facts of the paper


def test_feed_minimum_is_where_the_paper_says() -> None:
    # Katende & Jutan (1996), §3.2: "Here Fi passes through a minimum at
    # To = 478.2 K" for Ti = 456 K; method §2.2: Fi_min ≈ 9.77e3 kg/h.
    To_min, Fi_min = feed_minimum(P)
    assert To_min == pytest.approx(478.2, abs=0.1)
    assert Fi_min == pytest.approx(9.77e3, rel=0.005)
    # the closed form solves (To − Ti) = To² R/ΔE ...
    assert To_min - P.Ti == pytest.approx(To_min**2 * P.R / P.dE, rel=1e-12)
    # ... and is a minimum of steady_state_feed: every neighbour is larger
    for d in (1e-3, 0.1, 1.0, 5.0):
        assert steady_state_feed(To_min - d, P) > Fi_min
        assert steady_state_feed(To_min + d, P) > Fi_min


def test_steady_state_feeds_quoted_in_the_method() -> None:
    # method §2.2: 473 K needs Fi ≈ 1.007e4 kg/h, 463 K needs Fi ≈ 1.529e4 kg/h.
    assert steady_state_feed(473.0, P) == pytest.approx(1.007e4, abs=0.5e1)
    assert steady_state_feed(463.0, P) == pytest.approx(1.529e4, abs=0.5e1)


def test_steady_states_quoted_in_the_method() -> None:
    # method §2.2: at Fi = 1e4 the stable steady state is ≈ 473.6 K, the unstable ≈ 483.7 K.
    pair = steady_states(1e4, P)
    assert pair is not None
    stable, unstable = pair
    assert stable == pytest.approx(473.6, abs=0.05)
    assert unstable == pytest.approx(483.7, abs=0.05)
    for To in pair:
        assert steady_state_feed(To, P) == pytest.approx(1e4, rel=1e-12)
    # the upper root is unstable: a small push either way grows
    d = 1e-3
    assert rhs(unstable + d, 1e4, P) > 0 > rhs(unstable - d, 1e4, P)
    assert rhs(stable + d, 1e4, P) < 0 < rhs(stable - d, 1e4, P)


def test_no_steady_state_below_fi_min() -> None:
    _, Fi_min = feed_minimum(P)
    assert steady_states(0.999 * Fi_min, P) is None
    assert steady_states(5000.0, P) is None
    lo, hi = steady_states(Fi_min, P)  # type: ignore[misc]
    assert lo == hi


def test_steady_states_bracket_the_minimum_for_large_feeds() -> None:
    To_min, _ = feed_minimum(P)
    for Fi in (1.01e4, 5e4, 1e6):
        stable, unstable = steady_states(Fi, P)  # type: ignore[misc]
        assert P.Ti < stable < To_min < unstable
        assert steady_state_feed(stable, P) == pytest.approx(Fi, rel=1e-10)
        assert steady_state_feed(unstable, P) == pytest.approx(Fi, rel=1e-10)


# --------------------------------------------------------------- the plant


def test_plant_implements_the_protocol() -> None:
    plant = CSTRPlant()
    assert isinstance(plant, Plant)
    assert plant.envelope == (300.0, 600.0)


def test_steady_state_is_a_fixed_point() -> None:
    plant = CSTRPlant(To0=473.0)
    assert plant.initial_input == steady_state_feed(473.0, P)
    assert plant.steady_state_input(473.0) == plant.initial_input
    plant.reset(np.random.default_rng(1))
    ys = [plant.step(plant.initial_input) for _ in range(50)]
    assert max(abs(y - 473.0) for y in ys) < 1e-8


def test_process_gain_is_negative_at_473() -> None:
    def next_To(Fi: float) -> float:
        plant = CSTRPlant(To0=473.0)
        plant.reset(np.random.default_rng(2))
        return plant.step(Fi)

    F0 = steady_state_feed(473.0, P)
    assert next_To(F0 + 1000.0) < next_To(F0) < next_To(F0 - 50.0)


def test_runaway_is_detected_without_overflow_or_warning() -> None:
    plant = CSTRPlant(To0=473.0)
    plant.reset(np.random.default_rng(3))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(all="raise"):
            ys = []
            for _ in range(30):
                ys.append(plant.step(5000.0))  # below Fi_min ≈ 9.77e3: no steady state
                if plant.runaway:
                    break
            assert plant.runaway
            assert plant.runaway_sample == len(ys) <= 10
            y_out = ys[-1]
            assert math.isfinite(y_out) and y_out > 600.0
            assert all(300.0 <= y <= 600.0 for y in ys[:-1])
            assert plant.state == y_out
            # later steps return the same value, whatever the input
            assert plant.step(5000.0) == y_out
            assert plant.step(3e4) == y_out
            assert plant.runaway_sample == len(ys)
    # reset clears the flag
    assert plant.reset(np.random.default_rng(3)) == 473.0
    assert not plant.runaway and plant.runaway_sample is None


def _feed_putting_first_stage_at(T_stage: float, To: float, h: float) -> float:
    """Fi for which the RK4 stage To + h/2·k1 equals ``T_stage`` (rhs is affine in Fi)."""
    slope = rhs(To, 1.0, P) - rhs(To, 0.0, P)
    return (2.0 * (T_stage - To) / h - rhs(To, 0.0, P)) / slope


@pytest.mark.parametrize(
    ("Fi", "finite"),
    [
        (1e7, True),  # h·Fi/M ≈ 4e3: the step explodes to ≈ 3.5e17 K, still finite
        # an RK4 stage lands at −5 K, where exp(−ΔE/(R To)) overflows: reported as inf
        (_feed_putting_first_stage_at(-5.0, 473.0, 4.0 * MIN), False),
    ],
)
def test_unstable_rk4_step_is_flagged_not_raised(Fi: float, finite: bool) -> None:
    # A far too large feed makes explicit RK4 unstable (h·Fi/M ≫ 2.8).
    plant = CSTRPlant(Ts_min=4.0, n_sub=1, To0=473.0)
    plant.reset(np.random.default_rng(4))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        y = plant.step(Fi)
    assert plant.runaway and plant.runaway_sample == 1
    assert not 300.0 <= y <= 600.0
    assert math.isfinite(y) is finite
    assert finite or y == math.inf
    assert plant.step(1e4) == y


# ------------------------------------------------------------ measurement noise


def run(seed: int, noise_std: float, n: int = 20) -> tuple[list[float], list[float]]:
    """Measured and true To over ``n`` samples of a small input sequence."""
    plant = CSTRPlant(n_sub=2, noise_std=noise_std)
    ys = [plant.reset(np.random.default_rng(seed))]
    xs = [plant.state]
    for k in range(n):
        ys.append(plant.step(1.1e4 if k % 10 < 5 else 1.3e4))
        xs.append(plant.state)
    return ys, xs


def test_no_noise_is_independent_of_the_seed() -> None:
    ys0, xs0 = run(0, 0.0)
    ys1, _ = run(12345, 0.0)
    assert ys0 == ys1 == xs0


def test_noise_is_seeded_and_reproducible() -> None:
    a, xa = run(7, 0.5)
    b, xb = run(7, 0.5)
    c, _ = run(8, 0.5)
    assert a == b  # bit-identical
    assert a != c
    assert xa == xb  # noise does not enter the state
    assert a != xa


def test_noise_has_the_stated_std() -> None:
    sigma = 0.3
    plant = CSTRPlant(n_sub=1, noise_std=sigma)
    rng = np.random.default_rng(11)
    e = [plant.reset(rng) - plant.state]
    for _ in range(3000):
        e.append(plant.step(plant.initial_input) - plant.state)
    e_arr = np.asarray(e)
    assert np.std(e_arr) == pytest.approx(sigma, rel=0.05)
    assert abs(np.mean(e_arr)) < 4 * sigma / math.sqrt(e_arr.size)


# ------------------------------------------------------------------ validation


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"Ts_min": 0.0}, "Ts_min"),
        ({"Ts_min": -1.0}, "Ts_min"),
        ({"n_sub": 0}, "n_sub"),
        ({"n_sub": 2.5}, "n_sub"),
        ({"noise_std": -0.1}, "noise_std"),
        ({"envelope": (600.0, 300.0)}, "envelope"),
        ({"To0": 700.0}, "To0"),
        ({"To0": 450.0}, "To0"),  # below Ti: no steady state, no initial input
    ],
)
def test_plant_rejects_bad_arguments(kwargs: dict[str, object], name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name}: "):
        CSTRPlant(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize("field", ["V", "M", "Cp", "minus_dH", "k0", "dE", "R", "Ti"])
def test_params_reject_non_positive_values(field: str) -> None:
    with pytest.raises(ValueError, match=rf"^{field}: "):
        CSTRParams(**{field: -1.0})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=rf"^{field}: "):
        CSTRParams(**{field: 0.0})  # type: ignore[arg-type]


def test_other_argument_checks() -> None:
    with pytest.raises(ValueError, match=r"^To: "):
        steady_state_feed(456.0, P)
    with pytest.raises(ValueError, match=r"^n_sub: "):
        rk4_sample(473.0, 1e4, MIN, 0, P)
    with pytest.raises(ValueError, match=r"^Fi: "):
        steady_states(float("nan"), P)
    plant = CSTRPlant()
    with pytest.raises(RuntimeError):
        plant.step(1e4)
    with pytest.raises(ValueError, match=r"^rng: "):
        plant.reset(42)  # type: ignore[arg-type]
    plant.reset(np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"^u: "):
        plant.step(-1.0)
