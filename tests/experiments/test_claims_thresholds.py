"""The per-plant thresholds of the claims (experiments/claims/thresholds.py), by hand.

Part of ``make mutation``'s test selection (pyproject's ``[tool.mutmut]``). The
module's constants are not mutated by mutmut 3 (module level); their meaning is
pinned where they decide a row, in ``tests/experiments/test_claims_evaluate.py`` (the 1.25
band of "similar", the excursion of one setpoint range, the 25-sample settling),
and their values here. The open-loop threshold of every offset window (X2 of
method §11.1) is checked against a second formulation of the noise in a window
mean: the autocovariance of ξ/A from the discrete Lyapunov equation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import solve_discrete_lyapunov

from experiments.app.build import run_offset_threshold
from experiments.app.compose import compose_config
from experiments.claims.analysis import WINDOWS
from experiments.claims.thresholds import (
    CSTR_SETTLE_FRACTION,
    EXCURSION_RANGES,
    MORE_ACTIVE_RATIO,
    SIMILAR_FACTOR,
    tau_for_window,
    thresholds,
)
from nlgpc.noise import offset_noise_threshold

# Every plant's keys; a difference-equation plant also has the λ-bias prediction's and the
# paper's-noise thresholds of every window (C5λ), the CSTR only its band
CSTR_KEYS = {
    "tau_offset",
    "tau_paper_noise",
    "lambda_bias_pred",
    "b1_zero",
    "setpoint_span",
    "tau_band",
    *(f"tau_w{w}" for w in WINDOWS),
}
KEYS = CSTR_KEYS | {f"tau_paper_w{w}" for w in WINDOWS}
A2 = [1.0, 0.022, -0.7991]  # models 1–4


def _lambda_bias_by_hand(lam: float, w: float) -> float:
    """Model 2's A, N1 = 2, N2 = 3, d = 0: the step response of q^-1/A at 2 and 3 samples."""
    g0, g1 = 1.0, -A2[1]
    g2 = -A2[1] * g1 - A2[2] * g0
    s = (g0 + g1) + (g0 + g1 + g2)
    kappa = lam * sum(A2) / s
    return w * kappa / (1 + kappa)


def _window_noise_by_lyapunov(A: list[float], noise_var: float, window: int) -> float:
    """3 standard errors of a ``window``-sample mean of v = ξ/A (A of degree 2).

    The state (v(t), v(t−1)) has the transition F and stationary covariance P with
    P = F P Fᵀ + σ² e₁e₁ᵀ; the autocovariance is γ(k) = (F^k P)₀₀, and the mean of
    ``window`` samples has variance (w γ(0) + 2 Σ_{k=1}^{w−1} (w − k) γ(k)) / w².
    """
    F = np.array([[-A[1], -A[2]], [1.0, 0.0]])
    P = solve_discrete_lyapunov(F, noise_var * np.diag([1.0, 0.0]))
    gam = [(np.linalg.matrix_power(F, k) @ P)[0, 0] for k in range(window)]
    var = (window * gam[0] + 2 * sum((window - k) * gam[k] for k in range(1, window))) / window**2
    return 3.0 * math.sqrt(var)


def test_the_constants_of_the_claims_thresholds() -> None:
    """The values method §11 and the claims table state (their use: test_claims_evaluate)."""
    assert SIMILAR_FACTOR == 1.25
    assert MORE_ACTIVE_RATIO == 1.0
    assert EXCURSION_RANGES == 1.0
    assert CSTR_SETTLE_FRACTION == 0.5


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
    assert th["setpoint_span"] == 2.5 and th["tau_band"] == 0.0


def test_every_window_has_its_own_open_loop_threshold() -> None:
    """X2: the noise a w-sample mean keeps, 3 standard errors, at least 1 % of the span;
    a longer window averages more noise away. The default window's is the run's own."""
    cfg = compose_config(["plant=model2"])
    th = thresholds(cfg)
    assert th["tau_w10"] == th["tau_offset"] == run_offset_threshold(cfg)
    for w in WINDOWS:
        by_hand = _window_noise_by_lyapunov(A2, 1e-3, w)
        assert by_hand > 0.01  # the noise part, above the 1 % floor of the 0 ↔ 1 span
        assert th[f"tau_w{w}"] == pytest.approx(by_hand, rel=1e-6), w
        assert th[f"tau_paper_w{w}"] == pytest.approx(by_hand, rel=1e-6), w
        assert tau_for_window(cfg, w) == th[f"tau_w{w}"]
    assert th["tau_w5"] > th["tau_w10"] > th["tau_w20"]
    assert th["tau_paper_w10"] == th["tau_paper_noise"]


def test_the_window_thresholds_at_another_noise_and_span() -> None:
    """``noise_var`` replaces the plant's noise; the 1 % floor of the span takes over for a
    quiet plant; a single setpoint level's span is its size, at least 1."""
    loud = compose_config(["plant=model2"])
    quiet = compose_config(["plant=model2", "plant.noise_var=1e-6"])
    assert tau_for_window(loud, 5, noise_var=1e-6) == tau_for_window(quiet, 5)
    assert tau_for_window(quiet, 5, noise_var=1e-3) == tau_for_window(loud, 5)
    assert _window_noise_by_lyapunov(A2, 1e-6, 5) < 0.01  # below the floor: the floor counts
    for setpoints, span in (("[0.5,-2.0]", 2.5), ("[-3.0]", 3.0), ("[0.2]", 1.0)):
        cfg = compose_config(["plant=model2", "plant.noise_var=1e-6", f"setpoints={setpoints}"])
        th = thresholds(cfg)
        assert th["setpoint_span"] == span, setpoints
        for w in WINDOWS:
            assert th[f"tau_w{w}"] == pytest.approx(0.01 * span), (setpoints, w)
            assert tau_for_window(cfg, w) == pytest.approx(0.01 * span), (setpoints, w)
            # the paper's noise (1e-3) whatever the run's, and no floor: C5λ's threshold
            assert th[f"tau_paper_w{w}"] == pytest.approx(_window_noise_by_lyapunov(A2, 1e-3, w))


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
    assert set(th) == KEYS


def test_the_cstr_has_its_settling_band_only() -> None:
    cfg = compose_config(["plant=cstr"])
    th = thresholds(cfg)
    assert set(th) == CSTR_KEYS
    assert th["tau_offset"] == run_offset_threshold(cfg) == pytest.approx(0.5)
    assert th["tau_band"] == 1.0 and th["setpoint_span"] == 10.0  # 463 ↔ 473 K
    for w in WINDOWS:  # the 5 % band of the 10 K step, whatever the window
        assert th[f"tau_w{w}"] == pytest.approx(0.5) == tau_for_window(cfg, w)
    assert all(math.isnan(th[k]) for k in ("tau_paper_noise", "lambda_bias_pred", "b1_zero"))


def test_the_cstr_measurement_noise_can_exceed_its_band() -> None:
    """3 standard errors of a w-sample mean of the measurement noise σ, when above 0.5 K."""
    cfg = compose_config(["plant=cstr", "plant.noise_std=1.0"])
    th = thresholds(cfg)
    for w in WINDOWS:
        assert th[f"tau_w{w}"] == pytest.approx(3.0 / math.sqrt(w)) == tau_for_window(cfg, w)
    assert th["tau_offset"] == th["tau_w10"]
    small = thresholds(compose_config(["plant=cstr", "plant.noise_std=0.1"]))
    assert all(small[f"tau_w{w}"] == pytest.approx(0.5) for w in WINDOWS)  # 0.3/√5 < 0.5
