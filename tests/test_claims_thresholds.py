"""The per-plant thresholds of the claims (experiments/claims/thresholds.py), by hand.

Part of ``make mutation``'s test selection (pyproject's ``[tool.mutmut]``). The
module's constants are not mutated by mutmut 3 (module level); their meaning is
pinned where they decide a row, in ``tests/test_claims_evaluate.py`` (the 1.25
band of "similar", the excursion of one setpoint range, the 25-sample settling).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from experiments.app.build import run_offset_threshold
from experiments.app.compose import compose_config
from experiments.claims.thresholds import thresholds
from nlgpc.noise import offset_noise_threshold

KEYS = {"tau_offset", "tau_paper_noise", "lambda_bias_pred", "b1_zero"}
A2 = [1.0, 0.022, -0.7991]  # models 1–4


def _lambda_bias_by_hand(lam: float, w: float) -> float:
    """Model 2's A, N1 = 2, N2 = 3, d = 0: the step response of q^-1/A at 2 and 3 samples."""
    g0, g1 = 1.0, -A2[1]
    g2 = -A2[1] * g1 - A2[2] * g0
    s = (g0 + g1) + (g0 + g1 + g2)
    kappa = lam * sum(A2) / s
    return w * kappa / (1 + kappa)


def test_nlgpc_on_model_2() -> None:
    cfg = compose_config(["plant=model2", "setpoints=[0.5,-2.0]"])
    th = thresholds(cfg)
    assert set(th) == KEYS
    assert th["tau_offset"] == run_offset_threshold(cfg)
    assert th["b1_zero"] == pytest.approx(-0.0269 / 0.029, rel=1e-12)  # B1 = 0.029 + 0.0269 q^-1
    assert th["tau_paper_noise"] == offset_noise_threshold(A2, 1e-3)
    # the largest |setpoint| (2) is the level the bias is predicted at
    assert th["lambda_bias_pred"] == pytest.approx(_lambda_bias_by_hand(1e-4, 2.0), rel=1e-9)
    lam = compose_config(["plant=model2", "controller.lam=0.5"])
    assert thresholds(lam)["lambda_bias_pred"] == pytest.approx(_lambda_bias_by_hand(0.5, 1.0))


def test_the_paper_noise_threshold_ignores_the_runs_noise() -> None:
    quiet = thresholds(compose_config(["plant=model2", "plant.noise_var=1e-6"]))
    loud = thresholds(compose_config(["plant=model2"]))
    assert quiet["tau_paper_noise"] == loud["tau_paper_noise"]
    assert quiet["tau_offset"] < loud["tau_offset"]


def test_b1_zero_is_the_real_part_of_the_largest_zero() -> None:
    th = thresholds(compose_config(["plant=model3"]))  # B1 = 0.029 + 0.0269 q^-1 + 0.0156 q^-2
    assert th["b1_zero"] == pytest.approx(-0.0269 / (2 * 0.029), rel=1e-12)  # a complex pair
    big = thresholds(compose_config(["plant=model2", "plant.B=[[0.01,0.05,0.04],[0.021,0.003]]"]))
    assert big["b1_zero"] == pytest.approx(-4.0, rel=1e-12)  # zeros −1 and −4: the larger one
    # zeros 0.789, −1.477, −0.724: the largest in modulus is not the first np.roots lists
    cubic = "plant.B=[[-0.51,-0.72,0.34,0.43],[0.021,0.003]]"
    z = thresholds(compose_config(["plant=model2", cubic]))["b1_zero"]
    assert z == pytest.approx(-1.47654092, rel=1e-8)
    assert abs(np.polyval([-0.51, -0.72, 0.34, 0.43], z)) < 1e-12
    static = thresholds(compose_config(["plant=model2", "plant.B=[[0.05],[0.02]]"]))
    assert math.isnan(static["b1_zero"])  # B1 of degree 0 has no zero


@pytest.mark.parametrize(
    "overrides",
    [
        ["plant=model4"],
        ["plant=model2", "controller=gpc"],
        ["plant=model2", "controller.Nu=2", "controller.N2=4"],
    ],
    ids=["bilinear", "gpc", "Nu=2"],
)
def test_no_bias_prediction_outside_its_derivation(overrides: list[str]) -> None:
    th = thresholds(compose_config(overrides))
    assert math.isnan(th["lambda_bias_pred"])
    assert np.isfinite(th["tau_paper_noise"]) and np.isfinite(th["b1_zero"])


def test_the_cstr_has_its_settling_band_only() -> None:
    cfg = compose_config(["plant=cstr"])
    th = thresholds(cfg)
    assert set(th) == KEYS
    assert th["tau_offset"] == run_offset_threshold(cfg) == pytest.approx(0.5)
    assert all(math.isnan(th[k]) for k in KEYS - {"tau_offset"})
