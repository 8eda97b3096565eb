"""nlgpc/controllers/roots.py: evaluation, derivative, companion roots, Newton polish and
which roots are real and in the bounds (a root on a bound is in: it is the applied input)."""

from __future__ import annotations

import numpy as np
import pytest

from nlgpc.controllers.roots import companion_roots, derivative, horner, polish, real_in


def _cols(*polys: list[float]) -> np.ndarray:
    return np.array(polys, dtype=float).T  # one column per member


def test_horner_and_derivative_against_numpy() -> None:
    c = _cols([1.0, -2.0, 0.5, 3.0], [0.0, 1.0, 0.0, -1.0])
    u = np.array([0.7, -1.3])
    for s in range(2):
        assert horner(c, u)[s] == pytest.approx(np.polynomial.polynomial.polyval(u[s], c[:, s]))
        np.testing.assert_allclose(derivative(c)[:, s], np.polynomial.polynomial.polyder(c[:, s]))


def test_companion_roots_as_polyroots_per_member() -> None:
    c = _cols([2.0, -3.0, 1.0], [-6.0, 11.0, -6.0], [1.0, 0.0, 1.0])[:, :2]
    c3 = _cols([-6.0, 11.0, -6.0, 1.0])  # (u-1)(u-2)(u-3)
    np.testing.assert_allclose(companion_roots(c3)[0], [1.0, 2.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(companion_roots(c)[0], np.polynomial.polynomial.polyroots(c[:, 0]))
    lin = _cols([3.0, -1.5])
    assert companion_roots(lin)[0, 0] == pytest.approx(2.0)
    bad = _cols([1.0, np.nan, 1.0], [2.0, -3.0, 1.0])
    r = companion_roots(bad)
    assert np.isnan(r[0]).all() and np.allclose(np.sort(r[1].real), [1.0, 2.0])


def test_polish_moves_a_root_within_its_bounds_and_only_downhill() -> None:
    c = _cols([2.0, -3.0, 1.0], [2.0, -3.0, 1.0], [-6.0, 11.0, -6.0])  # roots 1, 2 | 1, 2 | 2, 3
    u = np.array([1.0 + 1e-6, 1.9, 2.6])
    a, b = np.array([0.0, 1.95, 2.0]), np.array([1.5, 3.0, 2.2])
    out = polish(c, u, a, b)
    assert out[0] == pytest.approx(1.0, abs=1e-14)
    assert 1.95 <= out[1] <= 3.0  # the step kept in [a, b]
    assert out[2] <= 2.2
    np.testing.assert_array_equal(polish(c, out, a, b), out)  # a polished root stays


def test_real_in_keeps_a_real_root_on_either_bound() -> None:
    r = np.array([[0.5 + 0j, 1.0 + 0j, 2.0 + 0j, 2.0 + 1e-3j, 3.0 + 0j, -0.1 + 0j]])
    lo, hi = np.array([[0.5]]), np.array([[2.0]])
    got = real_in(r, lo, hi, 1e-9)
    # on lo and on hi: in (the bound is a feasible input); beside them or complex: out
    np.testing.assert_array_equal(got[0], [True, True, True, False, False, False])
    assert real_in(np.array([[2.0 + 1e-10j]]), lo, hi, 1e-9)[0, 0]  # |imag| <= rel (1 + |re|)
