"""The power of the claims' tests: the smallest effect each row's test detects (method §11.2).

A fraction row (``rule = fraction``) passes or fails each of its ``n`` runs and calls
the claim reproduced when at least a fraction ``cuts.reproduced`` of them pass, not
reproduced when at most ``cuts.not_reproduced`` do. How large must the effect the row
looks for be before that verdict sees it? ``detectable`` is the smallest effect the test
reports with probability :data:`POWER` (80 %) at the row's ``n`` and noise, under a
model of one run:

``offset_above`` (criterion ``stable and >``: "a persistent offset remains")
    Each run measures ``K`` windows, each window's offset a true offset ``δ`` plus
    Gaussian noise of standard deviation ``σ`` (the threshold's own noise model:
    ``σ = τ / NOISE_K``, the standard error of a window mean of the open-loop noise);
    the run passes when its largest |offset| exceeds τ:
    ``p(δ) = 1 − g(δ)^K`` with ``g(δ) = Φ((τ − δ)/σ) − Φ((−τ − δ)/σ)``.
    Detected: the verdict **reproduced** (the offset is seen).
``offset_within`` (``stable and <=``, ``<=``: "controls well", "no steady-state error")
    The same model; the run passes when every window is within τ: ``q(δ) = g(δ)^K``.
    Detected: the verdict **not reproduced** (the offset refutes the claim).
``ratio_above`` (``>``: "worse than", "more active")
    Each run's log ratio is Gaussian about the true log ratio ``θ`` with the spread the
    row's own runs show (``s``: their interquartile range / 1.349); a run passes when the
    ratio exceeds the cut-off ``c``: ``p(θ) = Φ((θ − ln c)/s)``. Detected: **reproduced**;
    ``detectable`` is the ratio ``e^θ``.
``ratio_within`` (``within a factor``: "similar")
    The same model; a run passes when ``|ln r| <= ln c``:
    ``q(θ) = Φ((ln c − θ)/s) − Φ((−ln c − θ)/s)``. Detected: **not reproduced** (the
    difference is seen); ``detectable`` is the ratio ``e^θ >= 1``.

The binomial part is exact and in closed form: with ``k`` the fewest passes that give
"reproduced", ``P(X >= k) = I_p(k, n − k + 1)`` (the regularised incomplete beta
function), so the pass probability that gives 80 % power is the beta quantile
``p* = B⁻¹(0.8; k, n − k + 1)``; with ``m`` the most passes that give "not reproduced",
``P(X <= m) = 1 − I_q(m + 1, n − m)`` and ``q* = B⁻¹(0.2; m + 1, n − m)``. The effect
is then ``p(δ) = p*`` solved for δ: in closed form for the ratios
(``θ* = ln c + s Φ⁻¹(p*)``), by bracketing root search for the offsets (``g`` is
monotone in δ >= 0). A deterministic row (no noise) detects any effect beyond its
cut-off: its ``detectable`` is the cut-off itself. C6's compound criterion is modelled by
its offset part (``offset_within`` with the measurement noise's window mean). A row with
no noise model (C2b's excursion, C2c's per-seed comparison, the sign tests) has NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

from .verdict import DEFAULT_CUTS, NOT_REPRODUCED, REPRODUCED, Cuts, fraction_verdict

POWER = 0.8  # the usual power of a test that is said to detect an effect
OFFSET_ABOVE, OFFSET_WITHIN = "offset_above", "offset_within"
RATIO_ABOVE, RATIO_WITHIN = "ratio_above", "ratio_within"
KINDS = (OFFSET_ABOVE, OFFSET_WITHIN, RATIO_ABOVE, RATIO_WITHIN)
IQR_TO_SD = 1.349  # the interquartile range of a standard normal (2 × 0.6745)


@dataclass(frozen=True)
class Noise:
    """The noise model of one row: its kind, the noise of one run and its windows.

    Attributes
    ----------
    kind
        One of :data:`KINDS`.
    sigma
        ``offset_*``: the standard deviation of one window's offset; ``ratio_*``: of one
        run's log ratio. 0: no noise (a deterministic row).
    windows
        ``offset_*``: the offset windows a run measures (K); 1 for the ratios.
    """

    kind: str
    sigma: float
    windows: int = 1

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind: must be one of {list(KINDS)}, got {self.kind!r}")
        if not self.sigma >= 0:
            raise ValueError(f"sigma: must be >= 0, got {self.sigma!r}")
        if self.windows < 1:
            raise ValueError(f"windows: must be >= 1, got {self.windows!r}")


def detects_reproduced(kind: str) -> bool:
    """Whether the kind's effect is detected by the verdict reproduced (else: not reproduced)."""
    return kind in (OFFSET_ABOVE, RATIO_ABOVE)


def fewest_reproduced(n: int, cuts: Cuts = DEFAULT_CUTS) -> int:
    """The fewest passes of ``n`` runs that the fraction rule calls reproduced (read off
    :func:`~experiments.claims.verdict.fraction_verdict` itself, so the two cannot differ)."""
    return next(k for k in range(n + 1) if fraction_verdict(k, n, cuts) == REPRODUCED)


def most_not_reproduced(n: int, cuts: Cuts = DEFAULT_CUTS) -> int:
    """The most passes of ``n`` runs that the fraction rule calls not reproduced (-1: none)."""
    return max(
        (m for m in range(n + 1) if fraction_verdict(m, n, cuts) == NOT_REPRODUCED), default=-1
    )


def critical_pass_probability(n: int, kind: str, cuts: Cuts = DEFAULT_CUTS) -> float:
    """The run pass probability at which the verdict detects ``kind``'s effect with
    :data:`POWER`: the beta quantile of the module's docstring (closed form)."""
    if n < 1:
        raise ValueError(f"n: must be >= 1, got {n}")
    if detects_reproduced(kind):
        k = fewest_reproduced(n, cuts)
        return float(stats.beta.ppf(POWER, k, n - k + 1)) if k > 0 else 0.0
    m = most_not_reproduced(n, cuts)
    if m < 0:
        return 0.0  # no count of passes gives not reproduced: only p = 0 (never) does
    return float(stats.beta.ppf(1.0 - POWER, m + 1, n - m)) if m < n else 1.0


def window_within(delta: float, tau: float, sigma: float) -> float:
    """``g(δ)``: the probability that one window's |δ + noise| is within τ."""
    return float(stats.norm.cdf((tau - delta) / sigma) - stats.norm.cdf((-tau - delta) / sigma))


def detectable(noise: Noise, cutoff: float, n: int, cuts: Cuts = DEFAULT_CUTS) -> float:
    """The smallest effect the row's test detects with :data:`POWER` at ``n`` runs.

    ``offset_*``: the offset δ >= 0 (in the output's units); ``ratio_*``: the ratio (>= 1
    for ``ratio_within``). A deterministic row (``sigma = 0``) detects anything beyond its
    cut-off: ``cutoff``. 0 (``offset_within``) or 1 (``ratio_within``) when noise alone
    already gives the verdict with that power; NaN for ``n = 0``.
    """
    if n == 0 or not math.isfinite(cutoff):
        return math.nan
    if noise.sigma == 0:
        return float(cutoff)
    target = critical_pass_probability(n, noise.kind, cuts)
    if noise.kind == RATIO_ABOVE:
        return math.exp(math.log(cutoff) + noise.sigma * float(stats.norm.ppf(target)))
    if noise.kind == OFFSET_ABOVE:
        g_target = (1.0 - target) ** (1.0 / noise.windows)  # g(δ)^K = 1 − p*
        lo, hi = 0.0, cutoff + 40.0 * noise.sigma
        if window_within(lo, cutoff, noise.sigma) <= g_target:
            return 0.0
        return float(optimize.brentq(lambda d: window_within(d, cutoff, noise.sigma) - g_target,
                                     lo, hi, xtol=1e-12))  # fmt: skip
    if noise.kind == OFFSET_WITHIN:
        g_target = target ** (1.0 / noise.windows)  # g(δ)^K = q*
        if window_within(0.0, cutoff, noise.sigma) <= g_target:
            return 0.0
        hi = cutoff + 40.0 * noise.sigma
        return float(optimize.brentq(lambda d: window_within(d, cutoff, noise.sigma) - g_target,
                                     0.0, hi, xtol=1e-12))  # fmt: skip
    # RATIO_WITHIN: q(θ) = q* for θ >= 0 (q falls as θ grows)
    c = math.log(cutoff)

    def q(theta: float) -> float:
        return float(stats.norm.cdf((c - theta) / noise.sigma)
                     - stats.norm.cdf((-c - theta) / noise.sigma))  # fmt: skip

    if q(0.0) <= target:
        return 1.0
    return math.exp(optimize.brentq(lambda t: q(t) - target, 0.0, c + 40.0 * noise.sigma,
                                    xtol=1e-12))  # fmt: skip


def log_spread(values: object) -> float:
    """``s`` of the ratio kinds: the interquartile range of the finite positive values' logs
    over 1.349 (a standard deviation that an unstable run's inf or a few outliers do not
    inflate); NaN with fewer than 2 such values."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    if v.size < 2:
        return math.nan
    q75, q25 = np.percentile(np.log(v), [75, 25])
    return float((q75 - q25) / IQR_TO_SD)
