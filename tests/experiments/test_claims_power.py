"""The power of the claims' tests (experiments.claims.power): the closed forms against the
binomial sums they stand for and against a simulation of the rows' tests."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from experiments.claims import power as pw
from experiments.claims.verdict import (
    DEFAULT_CUTS,
    NOT_REPRODUCED,
    REPRODUCED,
    Cuts,
    fraction_verdict,
)

TAU = 0.0887  # model 2's offset threshold at the paper's noise
SIGMA = TAU / 3.0  # its noise model: 3 standard errors of a window mean
MODELS = [
    pw.Noise(pw.OFFSET_ABOVE, SIGMA, 7),
    pw.Noise(pw.OFFSET_WITHIN, SIGMA, 7),
    pw.Noise(pw.RATIO_ABOVE, 0.2),
    pw.Noise(pw.RATIO_WITHIN, 0.15),
]
CUTOFF = {pw.OFFSET_ABOVE: TAU, pw.OFFSET_WITHIN: TAU, pw.RATIO_ABOVE: 1.25, pw.RATIO_WITHIN: 1.25}


# --- The binomial sum, one run's pass probability and a simulation: the closed forms' checks


def verdict_power(p: float, n: int, kind: str, cuts: Cuts = DEFAULT_CUTS) -> float:
    """The probability that ``n`` runs, each passing with probability ``p``, give the verdict
    that detects ``kind``'s effect (exact binomial)."""
    if pw.detects_reproduced(kind):
        return float(stats.binom.sf(pw.fewest_reproduced(n, cuts) - 1, n, p))
    return float(stats.binom.cdf(pw.most_not_reproduced(n, cuts), n, p))


def pass_probability(effect: float, noise: pw.Noise, cutoff: float) -> float:
    """The probability that one run passes its criterion at ``effect`` (δ, or the ratio)."""
    s = noise.sigma
    if noise.kind in (pw.OFFSET_ABOVE, pw.OFFSET_WITHIN):
        g = pw.window_within(effect, cutoff, s) ** noise.windows
        return 1.0 - g if noise.kind == pw.OFFSET_ABOVE else g
    theta, c = math.log(effect), math.log(cutoff)
    if noise.kind == pw.RATIO_ABOVE:
        return float(stats.norm.cdf((theta - c) / s))
    return float(stats.norm.cdf((c - theta) / s) - stats.norm.cdf((-c - theta) / s))


def simulate_power(
    effect: float,
    noise: pw.Noise,
    cutoff: float,
    n: int,
    reps: int,
    rng: np.random.Generator,
    cuts: Cuts = DEFAULT_CUTS,
) -> float:
    """The power at ``effect`` by simulation: ``reps`` rows of ``n`` runs drawn from the
    noise model, each run judged by its criterion, each row by the fraction rule (the
    independent check of :func:`detectable` in the tests)."""
    s = noise.sigma
    if noise.kind in (pw.OFFSET_ABOVE, pw.OFFSET_WITHIN):
        e = effect + s * rng.standard_normal((reps, n, noise.windows))
        worst = np.max(np.abs(e), axis=2)
        passed = worst > cutoff if noise.kind == pw.OFFSET_ABOVE else worst <= cutoff
    else:
        lr = math.log(effect) + s * rng.standard_normal((reps, n))
        c = math.log(cutoff)
        passed = lr > c if noise.kind == pw.RATIO_ABOVE else np.abs(lr) <= c
    want = REPRODUCED if pw.detects_reproduced(noise.kind) else NOT_REPRODUCED
    k = passed.sum(axis=1)
    return float(np.mean([fraction_verdict(int(x), n, cuts) == want for x in k]))


@pytest.mark.parametrize("n", [1, 7, 10, 30, 200])
@pytest.mark.parametrize("cuts", [Cuts(), Cuts(0.8, 0.2), Cuts(0.95, 0.05)])
def test_the_counts_that_decide_are_the_fraction_rules(n, cuts):
    k, m = pw.fewest_reproduced(n, cuts), pw.most_not_reproduced(n, cuts)
    assert fraction_verdict(k, n, cuts) == "reproduced"
    assert k == 0 or fraction_verdict(k - 1, n, cuts) != "reproduced"
    if m >= 0:
        assert fraction_verdict(m, n, cuts) == "not reproduced"
    assert m + 1 > n or fraction_verdict(m + 1, n, cuts) != "not reproduced"
    assert (pw.fewest_reproduced(200), pw.most_not_reproduced(200)) == (180, 20)


@pytest.mark.parametrize("kind", pw.KINDS)
@pytest.mark.parametrize("n", [1, 10, 200])
def test_the_beta_quantile_gives_the_power_the_binomial_sum_gives(kind, n):
    """p* in closed form (the incomplete beta function) against scipy's binomial sum."""
    p = pw.critical_pass_probability(n, kind)
    assert verdict_power(p, n, kind) == pytest.approx(pw.POWER, abs=1e-9)
    # and power grows toward the effect: a pass probability beyond p* has more power
    further = min(1.0, p + 0.02) if pw.detects_reproduced(kind) else max(0.0, p - 0.02)
    assert verdict_power(further, n, kind) > pw.POWER


def test_one_run_ratio_row_in_closed_form():
    """n = 1, ratio above c: power = P(log r > ln c) = Φ((θ − ln c)/s) = 0.8, so
    detectable = c · exp(s Φ⁻¹(0.8))."""
    s = 0.3
    d = pw.detectable(pw.Noise(pw.RATIO_ABOVE, s), 1.25, 1)
    assert d == pytest.approx(1.25 * math.exp(s * stats.norm.ppf(0.8)), rel=1e-12)


def test_one_window_offset_row_in_closed_form():
    """n = 1, K = 1, offset above τ: 1 − g(δ) = 0.8, so δ ≈ τ + σ Φ⁻¹(0.8) (the far tail,
    Φ(−τ/σ − δ/σ) < 1e-6, left out of the closed form)."""
    d = pw.detectable(pw.Noise(pw.OFFSET_ABOVE, SIGMA, 1), TAU, 1)
    assert d == pytest.approx(TAU + SIGMA * stats.norm.ppf(0.8), abs=1e-6)
    # within τ, K = 1, n = 1: detected when the run fails, g(δ) <= 0.2 -> the same δ
    d2 = pw.detectable(pw.Noise(pw.OFFSET_WITHIN, SIGMA, 1), TAU, 1)
    assert d2 == pytest.approx(d, abs=1e-9)


@pytest.mark.parametrize("noise", MODELS, ids=lambda m: m.kind)
def test_power_at_detectable_is_80_percent_in_a_simulation(noise):
    """The rows' test simulated: n = 200 runs from the noise model, judged by the criterion
    and the fraction rule; at ``detectable`` the verdict detects the effect in 80 % of
    4000 repetitions (3 standard errors: 0.019), and clearly less at a smaller effect."""
    c, n = CUTOFF[noise.kind], 200
    d = pw.detectable(noise, c, n)
    rng = np.random.default_rng(20261225)
    assert simulate_power(d, noise, c, n, 4000, rng) == pytest.approx(0.8, abs=0.019)
    smaller = d - 0.25 * noise.sigma if noise.kind.startswith("offset") else d**0.9
    assert simulate_power(smaller, noise, c, n, 2000, rng) < 0.7


def test_more_runs_detect_smaller_effects_and_no_noise_detects_anything_beyond_the_cutoff():
    for noise in MODELS:
        c = CUTOFF[noise.kind]
        assert pw.detectable(noise, c, 200) < pw.detectable(noise, c, 20)
        assert pw.detectable(pw.Noise(noise.kind, 0.0, noise.windows), c, 1) == c
        assert math.isnan(pw.detectable(noise, c, 0))


def test_the_issue_case_the_paper_segments_offset_test():
    """C2e's test (7 windows, σ = τ/3, n = 200) reports an offset only from about 0.073 in
    every window; a 0.03 offset (noise-free GPC's segment-end errors) is seen with
    probability below 1 %."""
    noise = pw.Noise(pw.OFFSET_ABOVE, SIGMA, 7)
    assert pw.detectable(noise, TAU, 200) == pytest.approx(0.0728, abs=5e-4)
    p = pass_probability(0.03, noise, TAU)
    assert verdict_power(p, 200, noise.kind) < 0.01


def test_log_spread_is_a_robust_standard_deviation():
    rng = np.random.default_rng(1)
    r = np.exp(0.3 * rng.standard_normal(20000))
    assert pw.log_spread(np.append(r, [np.inf, 0.0, np.nan])) == pytest.approx(0.3, rel=0.03)
    assert math.isnan(pw.log_spread([1.0]))


def test_bad_noise_models_are_refused():
    with pytest.raises(ValueError, match="kind: must be one of"):
        pw.Noise("offset", 0.1)
    with pytest.raises(ValueError, match="sigma: must be >= 0"):
        pw.Noise(pw.RATIO_ABOVE, -1.0)
    with pytest.raises(ValueError, match="windows: must be >= 1"):
        pw.Noise(pw.OFFSET_ABOVE, 0.1, 0)


def test_a_row_says_when_its_test_cannot_see_an_effect_of_its_cut_off_size():
    """build_row: ``detectable`` from the evidence's noise model; beyond the cut-off the
    reason says so, within it (more seeds) or without a noise model it does not."""
    from experiments.claims.rows import Evidence, build_row
    from experiments.claims.table import row

    spec = row("C2e")  # stable and > τ: an offset remains
    facts = {"best_tuning": "lam=1", "n_grid": 10, "larger_lambda_offsets": "",
             "median_offset_nlgpc": 0.03, "median_mean_offset": 0.02}  # fmt: skip

    def judged(n: int, noise: pw.Noise | None) -> dict:
        ev = Evidence([0.05] * n, [True] * n, TAU, TAU, facts, noise=noise)
        return build_row(spec, ev)

    three = pw.Noise(pw.OFFSET_ABOVE, SIGMA, 3)
    few = judged(200, three)
    assert few["detectable"] == pytest.approx(pw.detectable(three, TAU, 200))
    assert few["detectable"] > TAU and "Power: the test calls an offset" in few["reason"]
    seven = pw.Noise(pw.OFFSET_ABOVE, SIGMA, 7)  # more windows per seed: below τ
    many = judged(200, seven)
    assert many["detectable"] < TAU and "Power:" not in many["reason"]
    none = judged(200, None)
    assert math.isnan(none["detectable"]) and "Power:" not in none["reason"]
