"""The noise floor (nlgpc/floor.py): closed form against a Monte Carlo of the MV
predictor built another way (the Diophantine split, filtered by scipy), and a bound that
closed loops respect."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from nlgpc import HammersteinPlant, Tuning, run_batch
from nlgpc.controllers import NMPC
from nlgpc.floor import iae_floor, prediction_error_coefficients, prediction_error_std


@pytest.mark.parametrize(
    ("A", "C", "d"),
    [([1.0, -1.5, 0.7], [1.0, 0.3], 2), ([1.0, -0.8], [1.0], 1), ([1.0, -1.2, 0.5], [1.0], 0)],
)
def test_closed_form_matches_a_monte_carlo_of_the_mv_predictor(A, C, d) -> None:  # type: ignore[no-untyped-def]
    """v = (C/A) ξ; the MV predictor v̂(t) = (G/C) v(t−d−1) from ``C = F A + q^-(d+1) G``
    (F, G by lfilter's impulse response and a polynomial product, not the module's
    series); its error's variance and mean |·| over 400 000 samples match σ_e² and
    σ_e √(2/π) within 1.5 %, and the error is Σ f_i ξ(t−i) sample by sample."""
    sigma2, n = 1e-3, 400_000
    xi = np.random.default_rng(7).normal(0.0, math.sqrt(sigma2), n)
    v = lfilter(C, A, xi)
    imp = np.zeros(d + 1)
    imp[0] = 1.0
    F = lfilter(C, A, imp)
    rest = np.zeros(max(len(C), len(A) + d))
    rest[: len(C)] += C
    rest[: len(A) + d] -= np.convolve(F, A)
    assert np.allclose(rest[: d + 1], 0.0)
    G = rest[d + 1 :]
    vhat = np.zeros(n)
    vhat[d + 1 :] = lfilter(G, C, v)[: n - d - 1]
    eps = (v - vhat)[1000:]
    np.testing.assert_allclose(prediction_error_coefficients(A, d, C), F, rtol=1e-12)
    s_e = prediction_error_std(A, d, sigma2, C)
    assert np.var(eps) == pytest.approx(s_e**2, rel=0.015)
    assert np.mean(np.abs(eps)) == pytest.approx(s_e * math.sqrt(2 / math.pi), rel=0.015)
    direct = sum(F[i] * xi[1000 - i : n - i] for i in range(d + 1))
    np.testing.assert_allclose(eps, direct, atol=1e-10)
    assert iae_floor(A, d, sigma2, 150, C) == pytest.approx(150 * s_e * math.sqrt(2 / math.pi))


def test_without_dead_time_the_floor_is_the_white_noise() -> None:
    """d = 0: ε(t) = ξ(t) whatever A; the issue's number, 150 σ √(2/π) ≈ 3.79."""
    assert prediction_error_std([1.0, -1.8, 0.9], 0, 1e-3) == pytest.approx(math.sqrt(1e-3))
    assert iae_floor([1.0, -0.5], 0, 1e-3, 150) == pytest.approx(3.7847, abs=1e-4)


def test_noisy_true_model_nmpc_does_not_beat_the_floor() -> None:
    """The floor bounds every causal controller: the mean IAE of 4 seeds of NMPC on the
    true model (post-start-up window) is above it (and within a factor 2: the bound is
    not loose on a model NMPC controls well).

    4 seeds suffice: each seed's IAE alone lies between 1.7 and 2.0 floors (seeds 0-11),
    so the mean's margin to either bound does not rest on averaging many seeds.
    """
    plant = HammersteinPlant.paper("model2", noise_var=1e-3)
    w = np.repeat([0.0, 1.0, 0.0, 1.0], 50)
    ctl = NMPC(plant.structure, Tuning(N1=1, N2=5, Nu=5, lam=1e-4), (-100.0, 100.0))
    res = run_batch(
        plant, ctl, w, rngs=[np.random.default_rng(s) for s in range(4)], bounds=(-100, 100),
        theta=plant.theta,
    )  # fmt: skip
    e = np.abs(w[50:, None] - res.y[50:])
    A = [1.0, *plant.theta[: plant.structure.nA]]
    floor = iae_floor(A, plant.structure.d, 1e-3, 150)
    assert floor < float(e.sum(axis=0).mean()) < 2 * floor


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match="d"):
        prediction_error_std([1.0, -0.5], -1, 1e-3)
    with pytest.raises(ValueError, match="noise_var"):
        prediction_error_std([1.0, -0.5], 0, -1.0)
    with pytest.raises(ValueError, match="n_samples"):
        iae_floor([1.0, -0.5], 0, 1e-3, -3)
    with pytest.raises(ValueError, match="A"):
        prediction_error_coefficients([2.0, -0.5], 0)
