"""Order selection of the "best-fitting CARMA model" for the GPC baseline (method §8, A15).

§3.1 of Katende & Jutan (1996): "Starting with first-order polynomials, A and B
polynomial orders were gradually increased until the best approximate CARMA
model was selected which suitably matched the dynamics of the Hammerstein
model, in the given range." The paper gives neither the data nor the score, so
this module fixes a procedure (method §8):

1. an input range that spans the steady-state outputs of the setpoints with a
   margin (:func:`operating_range`);
2. identification and validation data from random-level inputs over that range
   (:func:`identification_input`, :func:`simulate_open_loop`);
3. for every candidate (nA, nB) a least-squares fit of the linear ARX model

       A(q^-1) y(t) = B(q^-1) u(t−d−1) + e(t)

   with θ = [a1 … a_nA, b0 … b_nB], the layout of
   ``ModelStructure(nA, (nB,), d=d)`` that the GPC estimates on line
   (:func:`fit_arx`);
4. score = RMS free-run (simulation) error on the validation data
   (:func:`free_run`); keep the candidate with the fewest parameters whose
   score is within a relative tolerance of the best (:func:`select_orders`).

The same identification data also give the estimates a controller may start from
(ambiguity A19, method §12): :func:`identification_data` draws them as
:func:`select_orders` does, and :func:`fit_structure` fits any
:class:`~nlgpc.structure.ModelStructure` to them by least squares, with the
regressor φ the on-line estimator uses (method §4); for a linear structure it is
:func:`fit_arx`.

Signals are 1-D arrays on a common time axis: ``y[t]`` is the output at sample
t and ``u[t]`` the input held from t to t+1, so ``u[t]`` first shows in
``y[t+d+1]``. The plant is at rest (y = u = 0) before t = 0.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from nlgpc.arx import _check_signal, _max_lag, arx_regressors, fit_arx, free_run
from nlgpc.plants.base import Plant
from nlgpc.structure import ModelStructure
from nlgpc.validation import check_bounds, check_float, check_int

Array = NDArray[np.float64]

# Scores closer than this fraction of the output's RMS are ties (select_orders).
_ROUNDING = 1e-9

__all__ = [
    "IdentificationData",
    "arx_regressors",
    "fit_arx",
    "fit_structure",
    "free_run",
    "identification_data",
    "identification_input",
    "operating_range",
    "select_orders",
    "simulate_open_loop",
    "structure_lag",
]


# ---------------------------------------------------------------- checks
def _check_rng(rng: object) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise ValueError(
            f"rng: must be a seeded numpy.random.Generator "
            f"(np.random.default_rng(seed)), got {type(rng).__name__}"
        )
    return rng


# ---------------------------------------------------------------- data
def identification_input(
    rng: np.random.Generator,
    samples: int,
    low: float,
    high: float,
    *,
    min_hold: int = 5,
    max_hold: int = 20,
) -> Array:
    """Random-level (staircase) input sequence.

    Each level is drawn uniformly from ``[low, high]`` and held for a number of
    samples drawn uniformly from ``min_hold … max_hold`` (the last level is cut
    at ``samples``).

    Parameters
    ----------
    rng
        Seeded generator; the only source of randomness.
    samples
        Length of the sequence, ``>= 1``.
    low, high
        Level range, ``low < high``.
    min_hold, max_hold
        Shortest and longest hold in samples, ``1 <= min_hold <= max_hold``.

    Returns
    -------
    ndarray
        ``u`` of shape ``(samples,)``.
    """
    rng = _check_rng(rng)
    samples = check_int("samples", samples, minimum=1)
    low = check_float("low", low)
    high = check_float("high", high)
    if not low < high:
        raise ValueError(f"high: must be > low = {low:g}, got {high:g}")
    min_hold = check_int("min_hold", min_hold, minimum=1)
    max_hold = check_int("max_hold", max_hold, minimum=min_hold)
    u = np.empty(samples)
    t = 0
    while t < samples:
        hold = int(rng.integers(min_hold, max_hold + 1))
        u[t : t + hold] = rng.uniform(low, high)
        t += hold
    return u


def simulate_open_loop(plant: Plant, u: ArrayLike, rng: np.random.Generator) -> Array:
    """Run ``plant`` in open loop on the input sequence ``u``.

    ``y[0]`` is the output returned by ``plant.reset(rng)``; ``y[t] =
    plant.step(u[t−1])`` for ``t = 1 … len(u) − 1``. The last input only
    affects ``y[len(u)]`` and is not applied.

    Parameters
    ----------
    plant
        Any :class:`~nlgpc.plants.base.Plant`; reset first, so runs repeat.
    u
        Input sequence, 1-D.
    rng
        Seeded generator given to ``plant.reset`` (the noise source).

    Returns
    -------
    ndarray
        ``y`` of the same length as ``u``.
    """
    rng = _check_rng(rng)
    u = _check_signal("u", u)
    y = np.empty(u.size)
    if u.size == 0:
        return y
    y[0] = plant.reset(rng)
    for t in range(1, u.size):
        y[t] = plant.step(float(u[t - 1]))
    return y


# ---------------------------------------------------------------- steady state
def _branch_end(
    f: Callable[[float], float],
    target: float,
    direction: int,
    du: float,
    u_limit: float,
    clip: bool,
    name: str,
) -> float:
    """Input on the increasing branch of ``f`` through u = 0 where ``f(u) = target``.

    Walks from ``u = 0`` in steps ``du`` toward ``direction`` (``+1`` up, ``-1``
    down) while ``f`` increases with u, then solves by Brent's method in the
    step that brackets ``target``. If the gain changes sign first (the vertex
    of a quadratic steady-state curve) or ``u_limit`` is reached, the target is
    out of reach: return the vertex or the limit when ``clip``, else raise.
    """
    from scipy.optimize import brentq, minimize_scalar  # lazily: ~1 s to import

    s = float(direction)
    u0, y0 = 0.0, f(0.0)
    if (target - y0) * s <= 0.0:  # already there
        return 0.0
    u_prev, y_prev = u0, y0
    while True:
        u = u_prev + s * du
        if (u - u_limit) * s > 0.0:
            if not clip:
                raise ValueError(
                    f"{name}: steady-state output {target:g} needs |u| beyond the "
                    f"input bound {u_limit:g}"
                )
            return u_limit
        y = f(u)
        if not np.isfinite(y) or (y - y_prev) * s <= 0.0:
            # gain turned between u_prev − s du and u: refine the vertex
            if not clip:
                raise ValueError(
                    f"{name}: steady-state output {target:g} lies beyond the turning "
                    f"point of the steady-state curve near u = {u_prev:g} "
                    f"(output {y_prev:g})"
                )
            if u_prev == 0.0:
                return 0.0
            a, b = sorted((u_prev - s * du, u))
            res = minimize_scalar(
                lambda v: -s * f(v), bounds=(a, b), method="bounded", options={"xatol": 1e-10}
            )
            return float(res.x)
        if (y - target) * s >= 0.0:
            a, b = sorted((u_prev, u))
            return float(brentq(lambda v: f(v) - target, a, b, xtol=1e-14, rtol=1e-14))
        u_prev, y_prev = u, y


def operating_range(
    plant: object,
    y_low: float,
    y_high: float,
    *,
    u_bounds: Sequence[float] = (-100.0, 100.0),
    du: float = 0.01,
    clip: bool = True,
) -> tuple[float, float]:
    """Input range ``[u_low, u_high]`` whose steady-state outputs span ``y_low … y_high``.

    The paper fits its CARMA models "in the given range": the setpoints 0 and
    1, here with a margin (default −0.2 … 1.2 in :func:`select_orders`).
    ``plant.steady_state_output(u)`` is followed along its increasing
    (right-gain) branch through ``u = 0``, where the plant at rest gives output
    0: for models 1–4 this branch starts at the vertex of the quadratic
    steady-state curve (u ≈ −1.16, −1.36, −1.09 for models 2, 3, 4; model 1 is
    linear). Each end is bracketed by steps of ``du`` from ``u = 0`` and solved
    with :func:`scipy.optimize.brentq`.

    An output the branch does not reach (models 2 and 4 never settle below
    −0.146 and −0.129) is clipped to the branch start, or to ``u_bounds``, when
    ``clip``; otherwise it raises.

    Parameters
    ----------
    plant
        Object with ``steady_state_output(u) -> float``, e.g. a
        :class:`~nlgpc.plants.hammerstein.HammersteinPlant`.
    y_low, y_high
        Steady-state outputs at the ends of the range, ``y_low < y_high``.
    u_bounds
        Input bounds (method §7: −100 … 100 for models 1–4); the search stops there.
    du
        Search step in u, ``> 0``; it must be smaller than the branch's extent.
    clip
        Clip unreachable outputs to the branch end instead of raising.

    Returns
    -------
    tuple of float
        ``(u_low, u_high)`` with ``u_low < u_high``.
    """
    f = getattr(plant, "steady_state_output", None)
    if not callable(f):
        raise ValueError(
            f"plant: needs a steady_state_output(u) method, got {type(plant).__name__}"
        )
    y_low = check_float("y_low", y_low)
    y_high = check_float("y_high", y_high)
    if not y_low < y_high:
        raise ValueError(f"y_high: must be > y_low = {y_low:g}, got {y_high:g}")
    lo, hi = check_bounds("u_bounds", u_bounds)
    if not lo <= 0.0 <= hi:
        raise ValueError(f"u_bounds: must contain u = 0, got [{lo:g}, {hi:g}]")
    du = check_float("du", du, low=0.0, low_open=True)

    def end(target: float, name: str) -> float:
        s = 1 if target > f(0.0) else -1
        return _branch_end(f, target, s, du, hi if s > 0 else lo, clip, name)

    u_low, u_high = end(y_low, "y_low"), end(y_high, "y_high")
    if not u_low < u_high:
        raise ValueError(
            f"y_low: the range [{y_low:g}, {y_high:g}] collapses to u = {u_low:g} on the "
            "increasing branch of the steady-state curve"
        )
    return u_low, u_high


def _rms(e: Array) -> float:
    return float(np.sqrt(np.mean(e**2)))


def _is_stable(theta: Array, nA: int) -> bool:
    """All roots of ``A(z^-1)`` inside the unit circle."""
    if nA == 0:
        return True
    return bool(np.all(np.abs(np.roots(np.concatenate([[1.0], theta[:nA]]))) < 1.0))


def _check_range(name: str, values: Sequence[int], minimum: int) -> tuple[int, ...]:
    vals = tuple(values)
    if len(vals) == 0:
        raise ValueError(f"{name}: needs at least one order, got []")
    return tuple(check_int(f"{name}[{i}]", v, minimum=minimum) for i, v in enumerate(vals))


@dataclass(frozen=True)
class IdentificationData:
    """The two open-loop experiments of the order selection (method §8).

    Attributes
    ----------
    u_id, y_id
        Identification input and output (the candidates are fitted on these).
    u_val, y_val
        Validation input and output (the candidates are scored on these).
    """

    u_id: Array
    y_id: Array
    u_val: Array
    y_val: Array


def identification_data(
    plant: Plant,
    rng: np.random.Generator,
    *,
    samples: int = 1000,
    y_range: Sequence[float] = (-0.2, 1.2),
) -> IdentificationData:
    """The order selection's data: draws, in this order, from ``rng``.

    An identification input, the identification run's noise, a validation input,
    the validation run's noise (:func:`identification_input` over
    :func:`operating_range` of ``y_range``, :func:`simulate_open_loop`), so the
    same generator state gives the data :func:`select_orders` fits and scores.
    """
    rng = _check_rng(rng)
    samples = check_int("samples", samples, minimum=1)
    y_lo, y_hi = check_bounds("y_range", y_range)
    u_lo, u_hi = operating_range(plant, y_lo, y_hi)
    u_id = identification_input(rng, samples, u_lo, u_hi)
    y_id = simulate_open_loop(plant, u_id, rng)
    u_val = identification_input(rng, samples, u_lo, u_hi)
    y_val = simulate_open_loop(plant, u_val, rng)
    return IdentificationData(u_id, y_id, u_val, y_val)


def structure_lag(structure: ModelStructure) -> int:
    """Largest lag the regressor φ(t) of ``structure`` reads (method §4).

    ``y(t−nA)``, ``u(t−d−1−nB_j)`` and, with a bilinear term, ``y(t−1−ℓ−nBbl)``.
    """
    lags = [structure.nA, structure.d + 1 + max(structure.nB)]
    if structure.nBbl is not None:
        lags.append(1 + structure.lag + structure.nBbl)
    return max(lags)


def fit_structure(structure: ModelStructure, y: ArrayLike, u: ArrayLike) -> Array:
    """Least-squares θ of ``structure`` on one data set: ``y(t) = φ(t)ᵀθ + e(t)``.

    φ(t) is :meth:`~nlgpc.structure.ModelStructure.regressor`, the regressor the
    on-line estimator uses (method §4), for ``t = L … N−1`` with ``L``
    :func:`structure_lag` (the first ``L`` samples only serve as lags, as in
    :func:`fit_arx`, which this is for a linear structure).

    Parameters
    ----------
    structure
        Orders, input powers, bilinear term and dead time of the model.
    y, u
        Output and input on a common time axis (module docstring).

    Returns
    -------
    ndarray
        θ in the layout of ``structure`` (``structure.param_names``).
    """
    y = _check_signal("y", y)
    u = _check_signal("u", u)
    if u.size != y.size:
        raise ValueError(f"u: must have the length of y ({y.size}), got {u.size}")
    L = structure_lag(structure)
    n = structure.n_params
    if y.size - L < n:
        raise ValueError(
            f"y: needs at least max lag + {n} = {L + n} samples for {n} parameters, got {y.size}"
        )
    pad = structure.max_lag  # the plant at rest before t = 0 (never read from row L on)
    yb = np.concatenate([np.zeros(pad), y])
    ub = np.concatenate([np.zeros(pad), u])
    Phi = np.array([structure.regressor(yb, ub, pad + t) for t in range(L, y.size)])
    theta, *_ = np.linalg.lstsq(Phi, y[L:], rcond=None)
    return theta


def select_orders(
    plant: Plant,
    rng: np.random.Generator,
    *,
    nA_range: Sequence[int] = (1, 2, 3, 4),
    nB_range: Sequence[int] = (0, 1, 2, 3),
    samples: int = 1000,
    y_range: Sequence[float] = (-0.2, 1.2),
    tolerance: float = 0.02,
    d: int | None = None,
) -> tuple[tuple[int, int], pd.DataFrame]:
    """Orders (nA, nB) of the best-fitting linear CARMA model (method §8, A15).

    Draws, in this order from ``rng``: an identification input, the
    identification run's noise, a validation input, the validation run's noise
    (:func:`identification_input` over :func:`operating_range` of ``y_range``,
    :func:`simulate_open_loop`). Every candidate is fitted by :func:`fit_arx`
    (with the plant's dead time d) on the identification data and scored by the RMS free-run error
    of :func:`free_run` on the validation data, in plant units, over the
    samples ``t >= L`` of the largest candidate lag L. A fitted model with an
    unstable ``A`` cannot follow the plant in simulation: its score is ``inf``.
    Selected: the fewest parameters ``nA + nB + 1`` among the candidates with
    ``score <= (1 + tolerance) · best score + 1e-9 · RMS(y)``, ties broken by
    the lower score. The absolute term (``RMS(y)`` of the validation output)
    only matters for noise-free data: there every candidate that contains the
    true model scores at rounding level (~1e-15) and those scores are ties,
    not a ranking.

    Parameters
    ----------
    plant
        Plant with ``steady_state_output`` (models 1–4); its noise is as set.
    rng
        Seeded generator; the same seed gives the same table.
    nA_range, nB_range
        Candidate orders (nA >= 0 ``a`` coefficients, B of degree nB >= 0).
    samples
        Length of each of the two data sets.
    y_range
        Steady-state output range the inputs span (setpoints 0 and 1 with a margin).
    tolerance
        Relative score margin, ``>= 0``.
    d
        Dead time of the candidate models; ``None`` takes ``plant.structure.d``
        (0 for a plant without one).

    Returns
    -------
    best : tuple of int
        Selected ``(nA, nB)``.
    table : pandas.DataFrame
        One row per candidate (nA outer, nB inner): ``nA, nB, n_params,
        fit_rms`` (one-step RMS residual, identification data), ``score``,
        ``selected``.
    """
    rng = _check_rng(rng)
    nAs = _check_range("nA_range", nA_range, 0)
    nBs = _check_range("nB_range", nB_range, 0)
    if d is None:
        structure = getattr(plant, "structure", None)
        d = 0 if structure is None else int(structure.d)
    d = check_int("d", d, minimum=0)
    lag = _max_lag(max(nAs), max(nBs), d)
    n_max = max(nAs) + max(nBs) + 1
    samples = check_int("samples", samples, minimum=lag + n_max)
    y_lo, y_hi = check_bounds("y_range", y_range)
    tolerance = check_float("tolerance", tolerance, low=0.0)

    data = identification_data(plant, rng, samples=samples, y_range=(y_lo, y_hi))
    u_id, y_id, u_val, y_val = data.u_id, data.y_id, data.u_val, data.y_val

    rows = []
    for nA in nAs:
        for nB in nBs:
            theta = fit_arx(y_id, u_id, nA, nB, d)
            resid = y_id[_max_lag(nA, nB, d) :] - arx_regressors(y_id, u_id, nA, nB, d) @ theta
            if _is_stable(theta, nA):
                yhat = free_run(theta, nA, nB, u_val, y_val, d)
                score = _rms(y_val[lag:] - yhat[lag:])
            else:
                score = np.inf
            rows.append(
                {
                    "nA": nA,
                    "nB": nB,
                    "n_params": nA + nB + 1,
                    "fit_rms": _rms(resid),
                    "score": score,
                }
            )
    table = pd.DataFrame(rows)
    best_score = table["score"].min()
    if not np.isfinite(best_score):
        raise RuntimeError("select_orders: every candidate fitted an unstable A")
    # within the relative tolerance of the best; rounding-level differences are ties
    limit = (1.0 + tolerance) * best_score + _ROUNDING * _rms(y_val)
    ok = table[table["score"] <= limit]
    pick = ok.sort_values(["n_params", "score"], kind="stable").index[0]
    table["selected"] = table.index == pick
    return (int(table.at[pick, "nA"]), int(table.at[pick, "nB"])), table
