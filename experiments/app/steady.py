"""The outputs a plant can hold in steady state with its input within the bounds.

:func:`reachable` serves the disturbance claims (the floor no controller can remove) and
the warnings a run gives before it starts (a setpoint beyond reach).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from nlgpc.plants.cstr import steady_states

FLOOR_GRID = 20001  # constant inputs per bound interval of the steady-state map


def reachable(exp: Any, t: int) -> tuple[float, float]:
    """``(lowest, highest)`` steady-state output (plant units) a constant input within the
    bounds reaches at sample ``t`` of the built ``exp``, with the disturbance as at ``t``.

    Difference-equation plants: :meth:`~nlgpc.structure.ModelStructure.steady_output` over
    :data:`FLOOR_GRID` inputs whose frozen-input dynamics are stable; the CSTR: the stable
    (lower) steady temperature of :func:`nlgpc.plants.cstr.steady_states` over the feeds.
    """
    lo, hi = exp.bounds  # plant units
    if hasattr(exp.plant, "Ti_step"):
        return _cstr_reachable(exp.plant, lo, hi, t)
    return _hammerstein_reachable(exp.plant, lo, hi, t)


def _hammerstein_reachable(plant: Any, lo: float, hi: float, t: int) -> tuple[float, float]:
    s = plant.structure
    theta = plant.theta_at(t)
    A, _, Bbl = s.split(theta)

    def y_ss(u: np.ndarray | float) -> np.ndarray | float:
        return s.steady_output(theta, np.asarray(u))  # as arrays: numpy's powers

    u = np.linspace(lo, hi, FLOOR_GRID)
    y = np.asarray(y_ss(u), dtype=float)
    stable = np.isfinite(y)
    if Bbl is not None:
        # frozen input u: A(q) y − u q^-ℓ B_bl(q) y = …; the poles of that polynomial
        n = max(A.size, s.lag + Bbl.size + 1)
        poly = np.zeros((u.size, n))
        poly[:, : A.size] = A
        poly[:, s.lag + 1 : s.lag + 1 + Bbl.size] -= u[:, None] * Bbl[None, :]
        comp = np.zeros((u.size, n - 1, n - 1))
        comp[:, 0, :] = -poly[:, 1:]
        if n > 2:
            comp[:, 1:, :-1] = np.eye(n - 2)
        stable &= np.all(np.abs(np.linalg.eigvals(comp)) < 1.0, axis=1)
    idx = np.flatnonzero(stable)
    ext = []
    for pick, sign in ((np.argmin, 1.0), (np.argmax, -1.0)):
        i = int(idx[pick(y[idx])])
        a, c = u[max(i - 1, 0)], u[min(i + 1, u.size - 1)]
        if stable[max(i - 1, 0)] and stable[min(i + 1, u.size - 1)] and c > a:
            f_min = golden_min(lambda v, k=sign: k * float(y_ss(v)), a, c)
            ext.append(min(float(y[i]) * sign, f_min) * sign)
        else:
            ext.append(float(y[i]))
    load = plant.load_step
    shift = load[1] if load is not None and t >= load[0] else 0.0
    return ext[0] + shift, ext[1] + shift


def golden_min(f: Any, a: float, c: float, xatol: float = 1e-12) -> float:
    """The least value of ``f`` found by golden-section search on ``[a, c]`` to ``xatol``.

    ``f`` is unimodal on the bracket (three grid points around the grid's extremum of a
    smooth map). Written here rather than :func:`scipy.optimize.minimize_scalar`, whose
    import (0.6–1.0 s) no fig3 run pays otherwise; its bounded Brent also finds other
    last digits of the extremes (up to 5.6e-8 relative; docs/replication.md, "Libraries
    used").
    """
    g = (math.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = c - g * (c - a), a + g * (c - a)
    f1, f2 = f(x1), f(x2)
    best = min(f1, f2)
    while c - a > xatol:
        if f1 <= f2:
            c, x2, f2 = x2, x1, f1
            x1 = c - g * (c - a)
            f1 = f(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + g * (c - a)
            f2 = f(x2)
        best = min(best, f1, f2)
    return best


def _cstr_reachable(plant: Any, lo: float, hi: float, t: int) -> tuple[float, float]:
    after = plant.Ti_step is not None and t >= plant.Ti_step[0]
    p = plant.params_after if after else plant.params
    temps = []
    for fi in np.linspace(lo, hi, 401):
        ss = steady_states(float(fi), p)
        if ss is not None:
            temps.append(ss[0])
    if not temps:
        return math.inf, -math.inf  # no steady state in bounds: every offset is beyond reach
    return float(min(temps)), float(max(temps))
