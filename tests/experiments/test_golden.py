"""The golden-section search of the reachable range against a closed form and scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from experiments.app.steady import golden_min


def test_a_parabola_to_its_closed_form_minimum() -> None:
    assert golden_min(lambda v: (v - 0.3) ** 2 + 2.0, 0.0, 1.0) == pytest.approx(2.0, abs=1e-20)


@pytest.mark.parametrize("seed", range(5))
def test_scipys_bounded_brent_on_a_grid_bracket(seed: int) -> None:
    """As :func:`experiments.app.steady.reachable` uses it: the grid neighbours of the grid's
    extremum of a smooth rational map bracket the minimum."""
    rng = np.random.default_rng(seed)
    m, k, r = rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.normal()

    def f(v: float) -> float:
        return (v - m) ** 2 * (1.0 + k * v) / (2.0 + 0.1 * v) + r

    u = np.linspace(-1.0, 1.0, 2001)
    i = int(np.argmin([f(v) for v in u]))
    a, c = u[i - 1], u[i + 1]
    ref = minimize_scalar(f, bounds=(a, c), method="bounded", options={"xatol": 1e-12}).fun
    assert golden_min(f, a, c) == pytest.approx(ref, rel=1e-14, abs=1e-15)
    assert golden_min(f, a, c) == pytest.approx(r, rel=1e-14, abs=1e-15)  # f(m) = r
