"""The thresholds that come from theory: the noise a steady-state offset must beat,
and the steady-state error NLGPC's weight on x predicts (method §11, §13).

The closed forms themselves live in the library (they are facts about the plant,
not about the claims); this module holds the constants of the claims' thresholds
and computes, for one composed config, the thresholds that belong to its plant.
"""

from __future__ import annotations

import math

import numpy as np
from omegaconf import DictConfig

from nlgpc.metrics import OFFSET_WINDOW, SETTLE_BAND
from nlgpc.noise import NOISE_K, lambda_bias, offset_noise_threshold, offset_threshold

from ..app.build import run_offset_threshold, setpoint_levels
from ..app.schemas import HammersteinConfig
from ..app.settings import settings
from .analysis import WINDOWS

# --- Thresholds, each with its reason ----------------------------------------------------
# "Similar" performance: a ratio within a factor 1.25 either way (symmetric on a log scale),
# i.e. a difference of less than a quarter. The same band decides "worse" (C2d, C3d): a ratio
# above it is a difference the similarity test (C1a) would call dissimilar.
SIMILAR_FACTOR = 1.25
# "More active": strictly more input movement than GPC in the same windows (ratio > 1).
MORE_ACTIVE_RATIO = 1.0
# Offsets are "noise-limited" when below NOISE_K standard errors of a 10-sample mean of the
# plant's open-loop output noise ξ/A (the noise a constant input would leave in the offset
# window; integral action only lowers it at low frequency). With 3 standard errors a seed
# without any bias exceeds it with probability ~0.3 % per segment (Gaussian). NOISE_K and the
# closed forms live in nlgpc.noise, which the run status shares.
# "Unacceptably large output": after the start-up the output leaves the setpoint range by
# more than the range itself (y > 2 or y < -1 for the 0 ↔ 1 schedule, a 100 % overshoot).
EXCURSION_RANGES = 1.0
# CSTR: an offset within the 5 % band of the 10 K step (0.5 K, the settling band of method §13),
# and settled within half a setpoint segment (25 of the 50 samples).
CSTR_SETTLE_FRACTION = 0.5


def tau_for_window(cfg: DictConfig, window: int, noise_var: float | None = None) -> float:
    """The run's open-loop offset threshold (method §13) for a ``window``-sample mean (X2).

    ``window = OFFSET_WINDOW`` gives :func:`experiments.app.build.run_offset_threshold`;
    ``noise_var`` replaces the plant's equation-noise variance (the paper's noise for C5λ).
    """
    levels = setpoint_levels(cfg)
    span = (max(levels) - min(levels)) or max(1.0, abs(levels[0]))
    s = settings(cfg)
    if s.is_cstr:
        return max(SETTLE_BAND * span, NOISE_K * s.noise_std / math.sqrt(window))
    assert s.A is not None
    var = s.noise_var if noise_var is None else float(noise_var)
    return offset_threshold(list(s.A), var, span, window=window)


def thresholds(cfg: DictConfig) -> dict[str, float]:
    """The offset thresholds that belong to this run's plant (and the λ-bias prediction)."""
    s = settings(cfg)
    out = {"tau_offset": math.nan, "tau_paper_noise": math.nan, "lambda_bias_pred": math.nan}
    out["b1_zero"] = math.nan
    # The one offset threshold of the project, shared with the run status (method §13):
    # the noise part, at least 1 % of the setpoint span; the CSTR's 5 % band.
    out["tau_offset"] = run_offset_threshold(cfg)
    for w in WINDOWS:  # X2: the open-loop threshold of every window length
        out[f"tau_w{w}"] = tau_for_window(cfg, w) if w != OFFSET_WINDOW else out["tau_offset"]
    levels = setpoint_levels(cfg)
    out["setpoint_span"] = (max(levels) - min(levels)) or max(1.0, abs(levels[0]))
    out["tau_band"] = float(s.is_cstr)  # the CSTR's τ is a settling band, not noise
    if s.is_cstr:
        return out
    A = list(s.A or ())  # a difference equation has both (Settings: None on the CSTR only)
    zeros = np.roots(np.asarray(s.B1 or ()))  # zeros of B1 (largest modulus kept)
    if zeros.size:
        out["b1_zero"] = float(np.real(zeros[np.argmax(np.abs(zeros))]))
    out["tau_paper_noise"] = offset_noise_threshold(A, HammersteinConfig.noise_var)
    for w in WINDOWS:  # C5λ's threshold (the paper's noise) at every window length
        out[f"tau_paper_w{w}"] = offset_noise_threshold(A, HammersteinConfig.noise_var, window=w)
    if s.controller == "nlgpc" and s.Nu == 1 and not s.bilinear:
        w = max(abs(v) for v in setpoint_levels(cfg))
        out["lambda_bias_pred"] = lambda_bias(A, s.lam, s.N1, s.N2, s.d, w)
    return out
