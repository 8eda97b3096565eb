"""Tests of nlgpc.prediction and the NLGPC predictors (method §5, ambiguity A6).

Layers: (1) the finite-memory (CARIMA in x) and parallel-model (eq. 23) forms
give the same predictions for a fixed model and any y; (2) on data from the
exact noise-free model both equal the true future output; (3) through the
controller, both forms give the same closed-loop input; (4) with the exact
model, no noise and λ = 0, NLGPC tracks the setpoint exactly on the sampling
instants after the delay (Katende & Jutan 1996, remark after eq. 57).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter

from nlgpc import NLGPC, HammersteinPlant, Inverter, Tuning, run_closed_loop
from nlgpc.prediction import CarimaPredictor, ParallelModelPredictor

A_PAPER = np.array([1.0, 0.0220, -0.7991])  # Table 1 / eq. 58 (A3)
A_THIRD = np.array([1.0, -1.1, 0.3, 0.05])  # a third-order stable A
T_CASES = [(1.0,), (1.0, -0.8), (1.0, -1.2, 0.36)]


def _true_output(A: np.ndarray, d: int, x: np.ndarray) -> np.ndarray:
    """Noise-free ``A y(t) = x(t-d-1)`` from rest (signals zero before t = 0)."""
    return lfilter(np.r_[np.zeros(d + 1), 1.0], A, x)


def _finite_memory(
    A: np.ndarray, T: tuple[float, ...], d: int, N2: int, x: np.ndarray, y: np.ndarray, t: int
) -> np.ndarray:
    """ŷ(t+1 … t+N2) of the CARIMA form with v = x, B = 1, history from rest."""
    p = CarimaPredictor(N2, d, T)  # memory=None: filter the whole history given
    p.set_model(A, np.ones(1))
    nd, ny = p.dv_window(t + 5), p.y_window(t + 5)
    x_ext = np.r_[np.zeros(nd + 2), x]  # zeros before t = 0
    y_ext = np.r_[np.zeros(ny + 1), y]
    off_x, off_y = nd + 2, ny + 1
    dx = np.diff(x_ext)  # dx[j] = Δx at time j + 1 − off_x
    # Δx(t−w) … Δx(t−1): time s sits at dx index s − 1 + off_x
    dv_past = dx[t - nd - 1 + off_x : t - 1 + off_x]
    y_past = y_ext[t - ny + 1 + off_y : t + 1 + off_y]
    f = p.free_response(y_past, dv_past)
    # future Δx(t) … Δx(t+N2−d−1)
    dx_fut = dx[t - 1 + off_x : t + N2 - d - 1 + off_x]
    return p.G @ dx_fut + f


def _parallel(
    A: np.ndarray, T: tuple[float, ...], d: int, N2: int, x: np.ndarray, y: np.ndarray, t: int
) -> np.ndarray:
    """ŷ(t+1 … t+N2) of eq. 23, the recursions run from rest."""
    p = ParallelModelPredictor(N2, d, T)
    p.set_model(A)
    for s in range(t + 1):
        p.observe(x[s - 1] if s >= 1 else 0.0, y[s])
    return p.G @ x[t : t + N2 - d] + p.free_response()


@pytest.mark.parametrize("A", [A_PAPER, A_THIRD], ids=["paper_A", "third_order"])
@pytest.mark.parametrize("T", T_CASES, ids=["T1", "T1st", "T2nd"])
@pytest.mark.parametrize("d", [0, 1, 2])
def test_forms_agree_for_any_y(A: np.ndarray, T: tuple[float, ...], d: int) -> None:
    rng = np.random.default_rng(10 + d)
    N2 = d + 4
    n = 60
    x = rng.standard_normal(n + N2)
    y = rng.standard_normal(n + N2)  # arbitrary: the identity holds for any y
    for t in (0, 1, 7, 40, n - 1):
        fm = _finite_memory(A, T, d, N2, x, y, t)
        par = _parallel(A, T, d, N2, x, y, t)
        assert np.abs(fm - par).max() <= 1e-9, (t, np.abs(fm - par).max())


@pytest.mark.parametrize("T", T_CASES, ids=["T1", "T1st", "T2nd"])
@pytest.mark.parametrize("d", [0, 1, 2])
def test_forms_equal_the_true_future_of_the_exact_model(T: tuple[float, ...], d: int) -> None:
    rng = np.random.default_rng(20 + d)
    N2 = d + 4
    n = 50
    x = rng.standard_normal(n + N2)
    y = _true_output(A_PAPER, d, x)  # zero noise: the predictions are exact
    for t in (0, 3, 25, n - 1):
        truth = y[t + 1 : t + N2 + 1]
        fm = _finite_memory(A_PAPER, T, d, N2, x, y, t)
        par = _parallel(A_PAPER, T, d, N2, x, y, t)
        assert np.abs(fm - truth).max() <= 1e-9, (t, np.abs(fm - truth).max())
        assert np.abs(par - truth).max() <= 1e-9, (t, np.abs(par - truth).max())


def test_parallel_correction_removes_a_constant_output_offset() -> None:
    # y = exact model output + 0.7: F_i(1) = T(1) makes the predictions carry the offset.
    rng = np.random.default_rng(3)
    N2, d = 4, 1
    x = rng.standard_normal(80)
    y = _true_output(A_PAPER, d, x) + 0.7
    y_clean = y - 0.7
    t = 60
    for T in T_CASES:
        par = _parallel(A_PAPER, T, d, N2, x, y, t)
        np.testing.assert_allclose(par, y_clean[t + 1 : t + N2 + 1] + 0.7, atol=1e-6)


# --- through the controller --------------------------------------------------------------

W_STEPS = np.r_[np.full(30, 1.0), np.full(30, 0.3), np.full(30, 0.8)]


def _d_plant(d: int) -> HammersteinPlant:
    """A non-bilinear second-order Hammerstein plant with dead time d."""
    return HammersteinPlant((1.0, -1.2, 0.5), [(0.3, 0.15), (0.05, 0.02)], d=d, noise_var=0.0)


PLANTS = {
    "model1": lambda: HammersteinPlant.paper("model1", noise_var=0.0),
    "model2": lambda: HammersteinPlant.paper("model2", noise_var=0.0),
    "model4": lambda: HammersteinPlant.paper("model4", noise_var=0.0),
    "d1": lambda: _d_plant(1),
    "d2": lambda: _d_plant(2),
}


def _tunings(d: int) -> list[tuple[Tuning, str]]:
    """(tuning, future_x) pairs: T ≠ 1, P ≠ 1 (also longer than N2), Nu > 1, A4 both ways."""
    return [
        (Tuning(N1=d + 2, N2=d + 3), "held"),
        (Tuning(N1=1, N2=d + 3, T=(1.0, -0.8), P=(1.0, -0.5)), "held"),
        (Tuning(N1=1, N2=d + 4, Nu=2, T=(1.0, -1.2, 0.36), P=(1.0, -0.5), lam=1e-3), "held"),
        (Tuning(N1=1, N2=d + 3, Nu=2, T=(1.0, -0.5), P=(1.0, -0.5, 0.2, 0.1), lam=1e-2), "zero"),
    ]


@pytest.mark.parametrize("name", list(PLANTS))
def test_controller_forms_give_the_same_input(name: str) -> None:
    plant = PLANTS[name]()
    s = plant.structure
    # a wrong fixed model, so the disturbance correction c(t) is not zero
    theta = plant.theta * (1.0 + 0.15 * np.random.default_rng(5).standard_normal(plant.theta.size))
    for tn, future_x in _tunings(s.d):
        us = []
        for form in ("finite_memory", "parallel"):
            # memory covers the whole run, so the 1/T filters of both forms see it all
            ctl = NLGPC(
                s,
                tn,
                Inverter((-100.0, 100.0)),
                predictor=form,
                future_x=future_x,
                memory=W_STEPS.size + 10,
            )
            res = run_closed_loop(
                plant, ctl, W_STEPS, rng=np.random.default_rng(0), bounds=(-100, 100), theta=theta
            )
            assert not res.unstable
            us.append(res.u)
        assert np.abs(us[0] - us[1]).max() <= 1e-9, (tn, np.abs(us[0] - us[1]).max())


@pytest.mark.parametrize("T", [(1.0, -0.8), (1.0, -1.2, 0.36)], ids=["T1st", "T2nd"])
def test_controller_forms_agree_from_a_nonzero_rest(T: tuple[float, ...]) -> None:
    # Pre-history at y = 0.4, u = 0.6 (not the plant's own rest): the finite-memory form
    # starts its 1/T filters at that constant level, the parallel form at c(rest).
    # A memory just longer than the run makes every 1/T window start a few samples into
    # that pre-history, where the filter must begin at the level's steady state.
    plant = PLANTS["model2"]()
    s = plant.structure
    tn = Tuning(N1=1, N2=3, T=T, P=(1.0, -0.5))
    w = W_STEPS[20:45]  # a step at sample 10
    us = []
    for form in ("finite_memory", "parallel"):
        ctl = NLGPC(s, tn, Inverter((-100.0, 100.0)), predictor=form, memory=w.size + 5)
        res = run_closed_loop(
            plant,
            ctl,
            w,
            rng=np.random.default_rng(0),
            bounds=(-100, 100),
            theta=plant.theta * 1.1,
            u_init=0.6,
            y_init=0.4,
        )
        us.append(res.u)
    assert np.abs(us[0] - us[1]).max() <= 1e-9, np.abs(us[0] - us[1]).max()


# --- exact tracking ----------------------------------------------------------------------


def _smooth_schedule() -> np.ndarray:
    """Ramps and holds: large enough to exercise the nonlinearity, smooth enough that the
    (exact, λ = 0) inverse does not ring below the quadratic's vertex and clip x."""
    up = 0.1 + 0.9 * np.minimum(np.arange(60) / 30.0, 1.0)
    down = 1.0 - 0.5 * np.minimum(np.arange(60) / 20.0, 1.0)
    return np.r_[up, down]


EXACT_PLANTS = {
    "model1": lambda: HammersteinPlant.paper("model1", noise_var=0.0),
    "model2": lambda: HammersteinPlant.paper("model2", noise_var=0.0),
    "model3": lambda: HammersteinPlant.paper("model3", noise_var=0.0),
    "model4": lambda: HammersteinPlant.paper("model4", noise_var=0.0),
    "d1": lambda: _d_plant(1),
    "d2": lambda: _d_plant(2),
}


@pytest.mark.parametrize("name", list(EXACT_PLANTS))
@pytest.mark.parametrize("predictor", ["finite_memory", "parallel"])
def test_exact_model_tracks_exactly_after_the_delay(name: str, predictor: str) -> None:
    plant = EXACT_PLANTS[name]()
    d = plant.structure.d
    w = _smooth_schedule()
    tn = Tuning(N1=d + 1, N2=d + 1, Nu=1, lam=0.0)
    ctl = NLGPC(plant.structure, tn, Inverter((-100.0, 100.0)), predictor=predictor)
    res = run_closed_loop(
        plant, ctl, w, rng=np.random.default_rng(0), bounds=(-100, 100), theta=plant.theta
    )
    assert not res.unstable
    assert res.counters["x_clips"] == 0 and res.counters["saturated"] == 0
    err = np.abs(res.y - res.w)
    # u(t) first shows in y(t+d+1); with preview every later sample is on target
    assert err[d + 1 :].max() <= 1e-9, err[d + 1 :].max()
    assert err[: d + 1].max() > 1e-3  # the first samples cannot be: the test has teeth


@pytest.mark.parametrize(
    ("name", "levels"),
    [
        ("model1", (1.0, 1.5, 2.0)),
        ("model2", (1.0, 1.5, 2.0)),
        ("model4", (1.0, 1.5, 2.0)),
        ("d1", (0.6, 0.9, 1.2)),
        ("d2", (0.6, 0.9, 1.2)),
    ],
)
def test_exact_model_without_preview_tracks_after_each_change(
    name: str, levels: tuple[float, ...]
) -> None:
    # setpoint steps (levels chosen so the exact inverse never needs a clipped x)
    plant = EXACT_PLANTS[name]()
    d = plant.structure.d
    w = np.concatenate([np.full(40, v) for v in levels])
    tn = Tuning(N1=d + 1, N2=d + 1, Nu=1, lam=0.0, preview=False)
    ctl = NLGPC(plant.structure, tn, Inverter((-100.0, 100.0)))
    res = run_closed_loop(
        plant, ctl, w, rng=np.random.default_rng(0), bounds=(-100, 100), theta=plant.theta
    )
    assert res.counters["x_clips"] == 0
    err = np.abs(res.y - res.w)
    mask = np.ones(w.size, dtype=bool)
    for change in (0, 40, 80):  # the first d+1 samples after each change are not reachable
        mask[change : change + d + 1] = False
    assert err[mask].max() <= 1e-9, err[mask].max()
    for change in (40, 80):  # without preview the step is first seen when it happens
        assert err[change : change + d + 1].min() > 1e-3


@pytest.mark.parametrize("name", ["model1", "model2", "d1"])
def test_exact_model_with_P_follows_the_reference_model(name: str) -> None:
    # With P ≠ 1 the target is P ŷ(t+d+1) = P(1) w(t+d+1) (eq. 33–34), so the exact model
    # makes y follow the reference model P(1)/P:  y(s) + p1 y(s−1) = P(1) w(s), s > d.
    plant = EXACT_PLANTS[name]()
    d = plant.structure.d
    w = _smooth_schedule()
    P = (1.0, -0.5)
    tn = Tuning(N1=d + 1, N2=d + 1, Nu=1, lam=0.0, P=P)
    ctl = NLGPC(plant.structure, tn, Inverter((-100.0, 100.0)))
    res = run_closed_loop(
        plant, ctl, w, rng=np.random.default_rng(0), bounds=(-100, 100), theta=plant.theta
    )
    assert res.counters["x_clips"] == 0
    y = res.y
    resid = y[d + 1 :] + P[1] * y[d:-1] - sum(P) * w[d + 1 :]
    assert np.abs(resid).max() <= 1e-9, np.abs(resid).max()
    assert np.abs(y[-1] - w[-1]) <= 1e-6  # and so still reaches the setpoint (P(1)/P has gain 1)
