"""The noise floor of a noisy run: the minimum-variance bound on the expected IAE.

The plants' output noise is the equation noise ξ (white, Gaussian, variance σ²)
filtered by the noise model ``C/A`` (method §2.1; the simulated plants have C = 1, as
the paper's model with C = T and T = 1). An input chosen at t − d − 1 reaches y(t) first,
so whatever a causal controller does, its output is

    y(t) = ŷ(t | t−d−1) + ε(t),   ε(t) = Σ_{i=0..d} f_i ξ(t−i)

where ``f_0 = 1, f_1, …, f_d`` are the first d + 1 impulse-response coefficients of
C/A (the MV predictor's Diophantine split ``C = F A + q^-(d+1) G``, ``F = f_0 + … +
f_d q^-d``) and ŷ is a function of the data up to t − d − 1, independent of ε(t).
This holds for the Hammerstein models (ξ enters linearly, the input only through
``u(t−d−1)`` and earlier) and for the bilinear one (d = 0: y(t) is known at t − 1 but
for ξ(t)). For any c independent of the zero-mean symmetric ε,
``E|c + ε| = E(|c + ε| + |c − ε|)/2 ≥ E|ε|``, so per sample

    E|y(t) − w(t)| ≥ E|ε(t)| = σ_e √(2/π),   σ_e² = σ² Σ_{i=0..d} f_i²,

and over a window of n samples the expected IAE is at least ``n σ_e √(2/π)``
(:func:`iae_floor`). The bound is an expectation: a single seed's IAE may fall below it
by chance (its spread over n samples is about ``σ_e √(1 − 2/π) √n``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nlgpc.polynomial import series
from nlgpc.validation import as_poly, check_float, check_int

Array = NDArray[np.float64]


def prediction_error_coefficients(A: ArrayLike, d: int, C: ArrayLike = (1.0,)) -> Array:
    """``f_0 … f_d``: the first d + 1 impulse-response coefficients of ``C/A`` (the MV
    (d+1)-step-ahead prediction error's weights on ξ(t), …, ξ(t−d)); A and C monic."""
    A = as_poly("A", A, monic=True)
    C = as_poly("C", C, monic=True)
    d = check_int("d", d, minimum=0)
    return series(C, A, d + 1)


def prediction_error_std(A: ArrayLike, d: int, noise_var: float, C: ArrayLike = (1.0,)) -> float:
    """σ_e: the standard deviation of the MV (d+1)-step-ahead prediction error."""
    noise_var = check_float("noise_var", noise_var, low=0.0)
    f = prediction_error_coefficients(A, d, C)
    return math.sqrt(noise_var * float(np.sum(f**2)))


def iae_floor(
    A: ArrayLike, d: int, noise_var: float, n_samples: int, C: ArrayLike = (1.0,)
) -> float:
    """The expected-IAE floor over ``n_samples`` samples: ``n σ_e √(2/π)`` (module
    docstring)."""
    n_samples = check_int("n_samples", n_samples, minimum=0)
    return n_samples * prediction_error_std(A, d, noise_var, C) * math.sqrt(2.0 / math.pi)
