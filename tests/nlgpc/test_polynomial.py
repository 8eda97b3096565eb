"""Tests of nlgpc.polynomial: the Diophantine identities multiplied back (method §5, §8).

Every identity is checked by multiplying the solution back and comparing with
the left-hand side, for many random polynomials, together with the degrees
method §5 states.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import polynomial as npoly
from scipy.signal import lfilter

from nlgpc.polynomial import (
    DELTA,
    derivative,
    diophantine_E_F,
    diophantine_G_H,
    divide,
    dot,
    gpc_G_Gamma,
    horner,
    is_stable,
    polymul,
    series,
)
from nlgpc.prediction import CarimaPredictor

HYP = settings(max_examples=150, deadline=None, database=None, derandomize=True)

coef = st.floats(min_value=-1.5, max_value=1.5, allow_nan=False, allow_infinity=False)


def monic(max_deg: int) -> st.SearchStrategy[np.ndarray]:
    """Random monic polynomial of degree 0 … max_deg."""
    return st.lists(coef, min_size=0, max_size=max_deg).map(lambda c: np.array([1.0, *c]))


def poly(max_deg: int) -> st.SearchStrategy[np.ndarray]:
    """Random polynomial of degree 0 … max_deg."""
    return st.lists(coef, min_size=1, max_size=max_deg + 1).map(np.array)


def padd(*polys: np.ndarray) -> np.ndarray:
    """Sum of polynomials of different lengths."""
    out = np.zeros(max(p.size for p in polys))
    for p in polys:
        out[: p.size] += p
    return out


def shift(p: np.ndarray, k: int) -> np.ndarray:
    """q^-k · p."""
    return np.concatenate([np.zeros(k), p])


def assert_poly_equal(a: np.ndarray, b: np.ndarray, scale: float = 1.0) -> None:
    """a == b as polynomials (trailing zeros ignored), relative to ``scale``."""
    n = max(a.size, b.size)
    diff = padd(a, -padd(b, np.zeros(n)))
    tol = 1e-10 * max(1.0, scale)
    assert np.abs(diff).max() <= tol, f"largest difference {np.abs(diff).max():.3g} > {tol:.3g}"


def _scale(*polys: np.ndarray) -> float:
    return max(float(np.abs(p).max()) for p in polys if p.size)


# --- eq. 13: T = E_i ΔA + q^-i F_i ------------------------------------------------------


@HYP
@given(A=monic(4), T=monic(3), i=st.integers(1, 8))
def test_diophantine_E_F_multiplies_back(A: np.ndarray, T: np.ndarray, i: int) -> None:
    E, F = diophantine_E_F(T, A, i)
    nA, nT = A.size - 1, T.size - 1
    assert E.size - 1 == i - 1
    assert F.size - 1 == max(nT - i, nA)
    D = polymul(DELTA, A)
    lhs = padd(polymul(E, D), shift(F, i))
    assert_poly_equal(lhs, T, _scale(E, F, D))


@HYP
@given(A=monic(4), T=monic(3), i=st.integers(1, 8))
def test_F_at_one_equals_T_at_one(A: np.ndarray, T: np.ndarray, i: int) -> None:
    # method §5: for D = ΔA, F_i(1) = T(1), so a constant model error is removed.
    _, F = diophantine_E_F(T, A, i)
    assert abs(F.sum() - T.sum()) <= 1e-10 * max(1.0, float(np.abs(F).sum()))


def test_diophantine_E_F_known_case() -> None:
    # A = 1 - 0.5 q^-1, T = 1, i = 1: ΔA = 1 - 1.5 q^-1 + 0.5 q^-2, E_1 = 1,
    # F_1 = 1.5 - 0.5 q^-1 (the one-step predictor y(t+1) = 1.5 y(t) - 0.5 y(t-1)).
    E, F = diophantine_E_F([1.0], [1.0, -0.5], 1)
    np.testing.assert_allclose(E, [1.0], atol=1e-15)
    np.testing.assert_allclose(F, [1.5, -0.5], atol=1e-15)


# --- eq. 21: 1 = G'_i A + q^-(i-d) H_i -------------------------------------------------


@HYP
@given(A=monic(4), d=st.integers(0, 3), j=st.integers(1, 8))
def test_diophantine_G_H_multiplies_back(A: np.ndarray, d: int, j: int) -> None:
    i = d + j  # i >= d + 1
    G, H = diophantine_G_H(A, i, d)
    nA = A.size - 1
    assert G.size - 1 == i - d - 1
    assert H.size == max(nA, 1)  # deg H_i = nA - 1 (a single zero when nA = 0)
    lhs = padd(polymul(G, A), shift(H, i - d))
    assert_poly_equal(lhs, np.array([1.0]), _scale(G, H, A))
    # G'_i holds the impulse response of 1/A
    imp = np.zeros(i - d)
    imp[0] = 1.0
    np.testing.assert_allclose(G, lfilter([1.0], A, imp), rtol=1e-12, atol=1e-12)


def test_diophantine_G_H_rejects_step_inside_dead_time() -> None:
    with pytest.raises(ValueError, match=r"^i:"):
        diophantine_G_H([1.0, -0.5], 2, d=2)


# --- Clarke's identity: E_i B = G_i T + q^-k Γ_i ---------------------------------------


@HYP
@given(A=monic(4), T=monic(3), B=poly(3), i=st.integers(1, 8), d=st.integers(0, 3))
def test_gpc_G_Gamma_multiplies_back(
    A: np.ndarray, T: np.ndarray, B: np.ndarray, i: int, d: int
) -> None:
    E, _ = diophantine_E_F(T, A, i)
    k = i - d
    G, Gam = gpc_G_Gamma(E, B, T, k)
    EB = polymul(E, B)
    if k <= 0:
        # every input term is past: no G, Γ_i = q^-(-k) E_i B
        assert G.size == 0
        np.testing.assert_array_equal(Gam[:-k], 0.0)
        np.testing.assert_allclose(Gam[-k:], EB, rtol=0, atol=0)
        return
    assert G.size == k
    lhs = padd(polymul(G, T), shift(Gam, k))
    assert_poly_equal(lhs, EB, _scale(G, Gam, T, EB))
    # G_i is the step response of B/A whatever T is (k <= i)
    step = lfilter(B, A, np.ones(k))
    np.testing.assert_allclose(G, step, rtol=1e-9, atol=1e-9 * max(1.0, _scale(step)))


# --- series and divide ------------------------------------------------------------------


@HYP
@given(num=poly(4), den=monic(4), k=st.integers(1, 12))
def test_series_is_the_impulse_response(num: np.ndarray, den: np.ndarray, k: int) -> None:
    imp = np.zeros(k)
    imp[0] = 1.0
    ref = lfilter(num, den, imp)
    got = series(num, den, k)
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10 * max(1.0, _scale(ref)))


@HYP
@given(A=monic(4), B=poly(3), k=st.integers(1, 12))
def test_series_of_B_over_delta_A_is_the_step_response(
    A: np.ndarray, B: np.ndarray, k: int
) -> None:
    ref = lfilter(B, A, np.ones(k))
    got = series(B, polymul(DELTA, A), k)
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10 * max(1.0, _scale(ref)))


@HYP
@given(num=poly(6), den=monic(4), k=st.integers(0, 8))
def test_divide_round_trips(num: np.ndarray, den: np.ndarray, k: int) -> None:
    Q, R = divide(num, den, k)
    assert Q.size == k
    assert R.size == max(num.size - k, den.size - 1, 1)
    lhs = padd(polymul(Q, den) if k else np.zeros(1), shift(R, k))
    assert_poly_equal(lhs, num, _scale(Q, R, den, num))


# --- the recursion of CarimaPredictor.set_model -----------------------------------------


@HYP
@given(
    A=monic(4),
    # the observer T is stable (the config refuses another): T = 1 − q^-1 makes the
    # predictor's filter state (lfilter_zi) singular; Hypothesis drew it only after other
    # test files had run (seen after test_provenance.py; why is not known)
    T=monic(3).filter(is_stable),
    B=poly(3),
    d=st.integers(0, 3),
    extra=st.integers(1, 5),
)
def test_carima_recursion_equals_long_division(
    A: np.ndarray, T: np.ndarray, B: np.ndarray, d: int, extra: int
) -> None:
    N2 = d + extra
    p = CarimaPredictor(N2, d, T)
    p.set_model(A, B)
    nF = p.Fm.shape[1]
    for i in range(1, N2 + 1):
        E, F = diophantine_E_F(T, A, i)
        sc = _scale(E, F)
        assert np.abs(p.E[:i] - E).max() <= 1e-10 * max(1.0, sc), f"E_{i}"
        Fpad = padd(F, np.zeros(nF))
        assert Fpad.size == nF, f"F_{i} longer than the predictor's F storage"
        assert np.abs(p.Fm[i - 1] - Fpad).max() <= 1e-10 * max(1.0, sc), f"F_{i}"
        _, Gam = gpc_G_Gamma(E, B, T, i - d)
        Gpad = padd(Gam, np.zeros(p.Gm.shape[1]))
        assert np.abs(p.Gm[i - 1] - Gpad).max() <= 1e-9 * max(1.0, _scale(Gam)), f"Γ_{i}"
    # forced-response matrix: the step response of B/A, delayed by d
    step = lfilter(B, A, np.ones(N2))
    for i in range(1, N2 + 1):
        for m in range(N2 - d):
            expect = step[i - d - 1 - m] if i - d - 1 - m >= 0 else 0.0
            assert abs(p.G[i - 1, m] - expect) <= 1e-9 * max(1.0, _scale(step))


# --- impulse and step responses, the one stability test (method §5, §13) ----------------------


def test_impulse_response_equals_the_series_and_the_closed_form() -> None:
    from nlgpc.polynomial import impulse_response

    A = [1.0, -1.2, 0.35]  # roots 0.7 and 0.5
    np.testing.assert_allclose(impulse_response(A, 30), series([1.0], A, 30), rtol=1e-13)
    k = np.arange(30)
    closed = (0.7 ** (k + 1) - 0.5 ** (k + 1)) / (0.7 - 0.5)
    np.testing.assert_allclose(impulse_response(A, 30), closed, rtol=1e-12)
    with pytest.raises(ValueError, match="A: must be stable"):
        impulse_response([1.0, -1.0], 10)


def test_step_response_of_a_first_order_lag_with_dead_time() -> None:
    from nlgpc.polynomial import step_response

    # y(t) = 0.5 y(t-1) + 0.25 u(t-d-1): steady-state gain 0.5, s_k = 0.5 (1 - 0.5^(k-d))
    s = step_response([0.25], [1.0, -0.5], 20, d=2)
    k = np.arange(20)
    expect = np.where(k > 2, 0.5 * (1 - 0.5 ** (k - 2)), 0.0)
    np.testing.assert_allclose(s, expect, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize(
    ("A", "stable"),
    [([1.0], True), ([1.0, -0.99], True), ([1.0, -1.0], False), ([1.0, 0.0, 1.01], False)],
)
def test_is_stable(A, stable) -> None:
    from nlgpc.polynomial import is_stable

    assert is_stable(A) is stable


def test_series_stays_hand_written_where_lfilter_does_not_fit() -> None:
    """Why :func:`series` is not :func:`scipy.signal.lfilter` (its docstring says so)."""
    B = np.array([1.0, 0.5])
    dens = np.stack([polymul(DELTA, [1.0, -1.5, 0.7]), polymul(DELTA, [1.0, -1.2, 0.5])], axis=1)
    imp = np.r_[1.0, np.zeros(19)]
    # a batch: one denominator per member; lfilter takes one
    with pytest.raises(ValueError, match="1d"):
        lfilter(B, dens, imp)
    both = series(B, dens, 20)
    for i in range(2):  # each member is its own series, bit for bit
        assert np.array_equal(both[:, i], series(B, dens[:, i], 20))
    # one member: the same numbers to round-off, not the same bits
    one = series(B, dens[:, 0], 20)
    ref = lfilter(B, dens[:, 0], imp)
    np.testing.assert_allclose(one, ref, rtol=1e-13, atol=1e-13)
    assert not np.array_equal(one, ref)


def test_impulse_response_is_lfilters_bit_for_bit() -> None:
    """The recursion replaces scipy.signal.lfilter (an import of ~1.6 s every run paid for
    its offset threshold): the same operations in the same order, so the same bits, for
    random stable A of order 1–6 (real and complex roots) and the paper's A."""
    from nlgpc.polynomial import impulse_response

    rng = np.random.default_rng(2026)
    cases = [np.array([1.0, 0.022, -0.7991]), np.array([1.0, -1.5, 0.7]), np.array([1.0])]
    for _ in range(300):
        roots: list[complex] = []
        for _ in range(int(rng.integers(1, 4))):
            r = rng.uniform(0.05, 0.97) * np.exp(1j * rng.uniform(-np.pi, np.pi))
            roots += [r.real] if rng.random() < 0.5 else [r, r.conjugate()]
        cases.append(np.real(np.poly(roots)))
    for a in cases:
        assert impulse_response(a, 0).shape == (0,)  # lfilter refuses an empty signal
        for n in (1, 2, 7, 5000):
            imp = np.zeros(n)
            imp[0] = 1.0
            assert np.array_equal(impulse_response(a, n), lfilter([1.0], a, imp)), a


# ------------------------------------------------ evaluation helpers: numpy's own forms


def test_dot_is_numpys_inner_product_per_member() -> None:
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(6, 4)), rng.normal(size=(6, 4))
    assert dot(a, b) == pytest.approx(np.einsum("js,js->s", a, b), rel=1e-13)
    assert float(dot(a[:, 0], b[:, 0])) == pytest.approx(float(np.dot(a[:, 0], b[:, 0])))
    # ascending j, one member at a time: a member's number is its own single sum
    assert dot(a, b)[2] == dot(a[:, 2], b[:, 2])


def test_horner_is_polyval_per_member_and_on_numbers() -> None:
    rng = np.random.default_rng(6)
    c, u = rng.normal(size=(4, 5)), rng.normal(size=5)
    want = [npoly.polyval(u[s], c[:, s]) for s in range(5)]
    assert np.array_equal(horner(c, u), want)  # the same scheme: the same floats
    assert float(horner(c[:, 1], 0.3)) == npoly.polyval(0.3, c[:, 1])
    grid = rng.normal(size=(5, 3))  # several points per member: c[j] broadcast as (S, 1)
    want_grid = [[npoly.polyval(grid[s, k], c[:, s]) for k in range(3)] for s in range(5)]
    assert np.array_equal(horner(c[:, :, None], grid), want_grid)


def test_derivative_is_polyder_per_member() -> None:
    c = np.array([[1.0, 2.0], [3.0, -1.0], [0.5, 4.0], [2.0, 0.0]])
    got = derivative(c)
    for s in range(2):
        assert np.array_equal(got[:, s], npoly.polyder(c[:, s]))
