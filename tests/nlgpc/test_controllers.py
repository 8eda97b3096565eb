"""Tests of the predictive controllers NLGPC and GPC (method §5, §6, §8) and of argument checks.

Closed forms first (GPC's step-response matrix and free response against a
brute-force simulation of the CARIMA model, the steady-state offset that the
weight on x itself produces), then structural facts (NLGPC with n = 1 is a
linear controller; integral action removes the offset of a wrong model), then
every constructor's argument checks.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter

from nlgpc import (
    GPC,
    NLGPC,
    HammersteinPlant,
    Inverter,
    ModelStructure,
    Tuning,
    run_closed_loop,
)
from nlgpc.loop import _per_member
from nlgpc.metrics import compute_metrics
from nlgpc.polynomial import DELTA, polymul, series
from nlgpc.validation import check_lam
from tests.helpers import attach as _attach

BOUNDS = (-100.0, 100.0)


def _model1(noise_var: float = 0.0) -> HammersteinPlant:
    return HammersteinPlant.paper("model1", noise_var=noise_var)


def _run(plant, ctl, w, theta, seed: int = 0):
    return run_closed_loop(
        plant, ctl, w, rng=np.random.default_rng(seed), bounds=BOUNDS, theta=theta
    )


# --- NLGPC with n = 1 is a linear controller ---------------------------------------------

LINEAR_TUNINGS = [
    Tuning(),
    Tuning(N1=1, N2=5, Nu=2, lam=1e-2, T=(1.0, -0.8), P=(1.0, -0.5)),
    Tuning(N1=2, N2=4, Nu=1, lam=0.0, T=(1.0, -1.2, 0.36), preview=False),
]


@pytest.mark.parametrize("tn", LINEAR_TUNINGS, ids=["table1", "T_P", "T2_nopreview"])
@pytest.mark.parametrize("kind", ["nlgpc", "gpc"])
def test_closed_loop_superposition(tn: Tuning, kind: str) -> None:
    rng = np.random.default_rng(1)
    plant = _model1()
    s = plant.structure
    theta = plant.theta * (1.0 + 0.2 * rng.standard_normal(s.n_params))  # any fixed model
    w1 = np.repeat(rng.uniform(-1, 1, 6), 15)
    w2 = np.repeat(rng.uniform(-1, 1, 9), 10)
    a, b = 0.7, -1.3

    def u_of(w: np.ndarray) -> np.ndarray:
        if kind == "nlgpc":
            ctl = NLGPC(s, tn, Inverter(BOUNDS), memory=120)
        else:
            ctl = GPC(s, tn, BOUNDS, memory=120)
        res = _run(plant, ctl, w, theta)
        assert res.counters["x_clips"] == 0 and res.counters["saturated"] == 0
        return res.u

    u1, u2, u12 = u_of(w1), u_of(w2), u_of(a * w1 + b * w2)
    assert np.abs(u1).max() > 0.1  # not trivially zero
    assert np.abs(u12 - (a * u1 + b * u2)).max() <= 1e-9 * (1 + np.abs(u12).max())


@pytest.mark.parametrize("predictor", ["finite_memory", "parallel"])
def test_one_step_is_linear_in_the_history(predictor: str) -> None:
    # One controller step on crafted buffers: u(t) is linear in (y, u history, w).
    rng = np.random.default_rng(2)
    s, theta = ModelStructure.from_polynomials([1.0, -0.9, 0.2], [(0.5, 0.3, -0.1)], d=1)
    tn = Tuning(N1=2, N2=5, Nu=2, lam=1e-3, T=(1.0, -0.6), P=(1.0, -0.4))
    t = 30

    def u_at(y: np.ndarray, u: np.ndarray, w: np.ndarray) -> float:
        ctl = NLGPC(s, tn, Inverter((-1e6, 1e6)), predictor=predictor, memory=60)
        Y, U, pad = _attach(ctl, t + 10)
        k = pad + t
        Y[pad : k + 1, 0] = y
        U[pad:k, 0] = u
        th = theta[:, None]
        if predictor == "parallel":  # the parallel model runs recursively: feed it t = 0 … t
            _, Bs, Bbl = s.split(theta)
            for tt in range(t):
                ctl.predictions(th, tt)
                ctl.x[pad + tt] = s.pseudo_input_series(Bs, Bbl, Y, U, pad + tt, pad + tt + 1)[0]
        return float(ctl.step(t, th, w, np.ones(1, dtype=bool)).u[0])

    data = [
        (rng.standard_normal(t + 1), rng.standard_normal(t), rng.standard_normal(t + 10))
        for _ in range(2)
    ]
    a, b = 1.7, -0.4
    u1 = u_at(*data[0])
    u2 = u_at(*data[1])
    u12 = u_at(*(a * p + b * q for p, q in zip(data[0], data[1], strict=True)))
    assert abs(u1) > 1e-3
    assert abs(u12 - (a * u1 + b * u2)) <= 1e-9 * (1 + abs(u12))


# --- steady-state offset ------------------------------------------------------------------

W_LONG = np.r_[np.full(150, 1.0), np.full(150, 0.5), np.full(150, 1.0)]
CHANGES = (150, 300, 450)


def _segment_offsets(res, lead: int = 2) -> np.ndarray:
    """Mean of w − y over the 10 samples ending ``lead`` before each change (method §13)."""
    e = res.w - res.y
    return np.array([e[c - lead - 10 : c - lead].mean() for c in CHANGES])


def test_gpc_with_the_known_model_has_no_offset() -> None:
    plant = _model1()
    res = _run(plant, GPC(plant.structure, Tuning(), BOUNDS), W_LONG, plant.theta)
    assert np.abs(_segment_offsets(res)).max() < 1e-6
    m = compute_metrics(res)
    assert m["max_abs_offset"] < 1e-6


def test_nlgpc_with_the_known_model_and_lam0_has_no_offset() -> None:
    plant = _model1()
    res = _run(
        plant, NLGPC(plant.structure, Tuning(lam=0.0), Inverter(BOUNDS)), W_LONG, plant.theta
    )
    assert np.abs(_segment_offsets(res)).max() < 1e-6


@pytest.mark.parametrize("lam", [1e-4, 1e-2])
def test_nlgpc_offset_from_the_weight_on_x_has_its_closed_form(lam: float) -> None:
    # Eq. 33 weighs x itself. At a steady state with Nu = 1 and x held, dJ/dx = 0 gives
    # (y − w)·Σ_{i=N1..N2} s_i + λ x = 0 with s_i the step response of 1/A and
    # x = A(1)·y (model 1), so w − y = w·r/(1 + r), r = λ A(1)/Σ s_i: small but not zero.
    plant = _model1()
    A = np.asarray(plant.structure.split(plant.theta)[0])
    s = series([1.0], polymul(DELTA, A), 3)
    r = lam * A.sum() / (s[1] + s[2])  # N1 = 2, N2 = 3
    res = _run(
        plant, NLGPC(plant.structure, Tuning(lam=lam), Inverter(BOUNDS)), W_LONG, plant.theta
    )
    levels = np.array([1.0, 0.5, 1.0])
    expect = levels * r / (1 + r)
    np.testing.assert_allclose(_segment_offsets(res), expect, rtol=1e-4, atol=1e-10)


@pytest.mark.parametrize("P", [(1.0,), (1.0, -0.5)], ids=["P1", "P"])
@pytest.mark.parametrize("kind", ["nlgpc", "gpc"])
def test_integral_action_removes_the_offset_of_a_wrong_model(kind: str, P) -> None:
    # method §5 / claim C5: F_i(1) = T(1) removes a constant model error (λ = 0 for NLGPC,
    # whose weight on x would otherwise leave the offset above). With P ≠ 1 the target
    # P(1)·w keeps the steady state at w (eq. 33).
    plant = _model1()
    theta = plant.theta.copy()
    theta[:2] *= 0.97  # wrong A
    theta[2:] *= 1.4  # 40 % gain error
    tn = Tuning(lam=0.0, T=(1.0, -0.5), P=P)
    ctl = (
        NLGPC(plant.structure, tn, Inverter(BOUNDS))
        if kind == "nlgpc"
        else GPC(plant.structure, tn, BOUNDS)
    )
    res = _run(plant, ctl, W_LONG, theta)
    assert not res.unstable
    assert np.abs(_segment_offsets(res)).max() < 1e-6


@pytest.mark.parametrize("kind", ["nlgpc", "gpc"])
def test_offset_with_noise_is_small(kind: str) -> None:
    plant = _model1(noise_var=1e-3)
    s = plant.structure
    ctl = NLGPC(s, Tuning(), Inverter(BOUNDS)) if kind == "nlgpc" else GPC(s, Tuning(), BOUNDS)
    w = np.r_[np.ones(50), np.zeros(50), np.ones(50), np.zeros(50)]
    res = _run(plant, ctl, w, plant.theta, seed=7)
    m = compute_metrics(res)
    assert m["max_abs_offset"] < 0.02


# --- GPC: forced response and free response -----------------------------------------------


@pytest.mark.parametrize("d", [0, 1, 2])
def test_gpc_step_response_matrix(d: int) -> None:
    A, B = [1.0, -1.3, 0.42], [0.4, 0.25, -0.1]
    s, theta = ModelStructure.from_polynomials(A, [B], d=d)
    N2 = d + 5
    tn = Tuning(N1=1, N2=N2, Nu=N2 - d, lam=0.0)
    ctl = GPC(s, tn, BOUNDS)
    _attach(ctl, 20)
    G = ctl.predictions(theta[:, None], 0)[0][:, :, 0]
    step = lfilter(B, A, np.ones(N2))
    # the same step response from scipy's dlsim-like filter of a unit step of u
    expect = np.zeros((N2, N2 - d))
    for i in range(1, N2 + 1):
        for m in range(N2 - d):
            if i - d - 1 - m >= 0:
                expect[i - 1, m] = step[i - d - 1 - m]
    np.testing.assert_allclose(G, expect, rtol=1e-12, atol=1e-12)


def _carima_free_response(A, B, T, d, y, u, t, N2):
    """Brute force: simulate A Δy = B Δu(t−d−1) + T ξ forward with Δu = 0 and ξ = 0 from t+1.

    ``y[0..t]`` and ``u[0..t-1]`` are the past (zero before t = 0); the past ξ are
    recovered by filtering ``A Δy − B Δu(·−d−1)`` by 1/T from rest.
    """
    pad = 20
    n = t + N2 + 1
    Y = np.zeros(pad + n)
    U = np.zeros(pad + n)
    Y[pad : pad + t + 1] = y[: t + 1]
    U[pad : pad + t] = u[:t]
    U[pad + t :] = u[t - 1]  # Δu = 0 from t on
    D = polymul(DELTA, A)
    dU = np.diff(U, prepend=0.0)

    def eq_err(k: int) -> float:  # A Δy(k) − B Δu(k−d−1), buffer index k
        return D @ Y[k - D.size + 1 : k + 1][::-1] - np.dot(
            B, dU[k - d - 1 - len(B) + 1 : k - d][::-1]
        )

    e = np.array([eq_err(pad + s) for s in range(t + 1)])
    xi = lfilter([1.0], T, e)  # ξ(0 … t)
    XI = np.zeros(pad + n)
    XI[pad : pad + t + 1] = xi
    for s in range(t + 1, t + N2 + 1):
        k = pad + s
        acc = -(D[1:] @ Y[k - D.size + 1 : k][::-1])
        acc += np.dot(B, dU[k - d - 1 - len(B) + 1 : k - d][::-1])
        acc += np.dot(T[1:], XI[k - len(T) + 1 : k][::-1])
        Y[k] = acc
    return Y[pad + t + 1 : pad + t + N2 + 1]


@pytest.mark.parametrize("T", [(1.0,), (1.0, -0.7), (1.0, -1.2, 0.36)], ids=["T1", "T1st", "T2nd"])
@pytest.mark.parametrize("d", [0, 2])
def test_gpc_free_response_is_the_carima_simulation(T: tuple[float, ...], d: int) -> None:
    rng = np.random.default_rng(3 + d)
    A, B = np.array([1.0, 0.022, -0.7991]), np.array([0.029, 0.0269, 0.01])
    s, theta = ModelStructure.from_polynomials(A, [B], d=d)
    N2 = d + 4
    t = 40
    tn = Tuning(N1=1, N2=N2, Nu=1, T=T)
    ctl = GPC(s, tn, BOUNDS, memory=t + 10)  # the 1/T window covers the whole history
    S = 3  # three members, each with its own history
    Y, U, pad = _attach(ctl, t + N2 + 5, S)
    y, u = rng.standard_normal((t + 1, S)), rng.standard_normal((t, S))
    Y[pad : pad + t + 1] = y
    U[pad : pad + t] = u
    _, f = ctl.predictions(np.repeat(theta[:, None], S, axis=1), t)
    for i in range(S):
        brute = _carima_free_response(A, B, np.asarray(T), d, y[:, i], u[:, i], t, N2)
        np.testing.assert_allclose(f[:, i], brute, rtol=1e-9, atol=1e-9)


# --- argument checks ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"N1": 0}, "N1"),
        ({"N1": 3, "N2": 2}, "N2"),
        ({"N2": 0, "N1": 1}, "N2"),
        ({"Nu": 0}, "Nu"),
        ({"lam": -1e-3}, "lam"),
        ({"P": (2.0, 1.0)}, "P"),
        ({"P": ()}, "P"),
        ({"T": (0.5, 0.1)}, "T"),
        ({"T": ()}, "T"),
        ({"T": (1.0, float("nan"))}, "T"),
    ],
)
def test_tuning_rejects_bad_values(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name}:"):
        Tuning(**kwargs)


def test_control_horizon_longer_than_reach_is_rejected() -> None:
    s = ModelStructure(nA=2, nB=(1,), d=2)
    tn = Tuning(N1=3, N2=4, Nu=3)  # N2 − d = 2 < Nu
    with pytest.raises(ValueError, match=r"^Nu:"):
        NLGPC(s, tn, Inverter(BOUNDS))
    with pytest.raises(ValueError, match=r"^Nu:"):
        GPC(s, tn, BOUNDS)
    NLGPC(s, Tuning(N1=3, N2=4, Nu=2), Inverter(BOUNDS))  # Nu = N2 − d is fine


def test_gpc_rejects_a_nonlinear_structure() -> None:
    with pytest.raises(ValueError, match=r"^structure:"):
        GPC(HammersteinPlant.paper("model2").structure, Tuning(), BOUNDS)
    with pytest.raises(ValueError, match=r"^structure:"):
        GPC(ModelStructure(nA=2, nB=(1,), nBbl=1), Tuning(), BOUNDS)


def test_bilinear_structure_with_dead_time_is_rejected() -> None:
    with pytest.raises(ValueError, match=r"^d:"):
        ModelStructure(nA=2, nB=(1, 1), nBbl=1, d=1)
    with pytest.raises(ValueError, match=r"^d:"):
        HammersteinPlant([1.0, -0.5], [[1.0]], [0.1], d=1)


@pytest.mark.parametrize(
    ("A", "B", "name"),
    [
        ([2.0, 0.1], [[1.0]], "A"),
        ([1.0, float("nan")], [[1.0]], "A"),
        ([1.0, 0.1], [], "B"),
        ([1.0, 0.1], [[]], r"B\[0\]"),
        ([1.0, 0.1], [[1.0, float("nan")]], r"B\[0\]"),
        ([1.0, 0.1], [[1.0], [float("inf")]], r"B\[1\]"),
    ],
)
def test_hammerstein_plant_rejects_bad_polynomials(A, B, name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name}:"):
        HammersteinPlant(A, B)


@pytest.mark.parametrize("bounds", [(1.0, 1.0), (2.0, -2.0), (0.0, float("inf"))])
def test_inverter_rejects_bad_bounds(bounds) -> None:
    with pytest.raises(ValueError, match=r"^bounds"):
        Inverter(bounds)


def test_inverter_rejects_bad_options() -> None:
    with pytest.raises(ValueError, match=r"^gain_sign:"):
        Inverter(BOUNDS, gain_sign=0.5)
    with pytest.raises(ValueError, match=r"^root_rule:"):
        Inverter(BOUNDS, rule="bisect")


def test_nlgpc_rejects_an_unknown_predictor() -> None:
    with pytest.raises(ValueError, match=r"^predictor:"):
        NLGPC(ModelStructure(nA=2, nB=(1,)), Tuning(), Inverter(BOUNDS), predictor="kalman")
    with pytest.raises(ValueError, match=r"^future_x:"):
        NLGPC(ModelStructure(nA=2, nB=(1,)), Tuning(), Inverter(BOUNDS), future_x="ramp")


def test_step_returns_its_decision() -> None:
    """The loop reads the decision of every member: u, realised x, predictions, flags."""
    from nlgpc.controllers import Decision

    plant = HammersteinPlant.paper("model2")
    s = plant.structure
    tn = Tuning()
    ctl = NLGPC(s, tn, Inverter((-0.01, 0.01)))  # tight bounds: the target x is clipped
    y, u, pad = _attach(ctl, 20, S=2)
    one = np.ones(2, dtype=bool)
    dec = ctl.step(0, np.repeat(plant.theta[:, None], 2, axis=1), np.ones(20), one)
    assert isinstance(dec, Decision)
    assert dec.clipped.all() and not dec.fallback.any() and not dec.stops
    np.testing.assert_allclose(dec.u, 0.01)
    c = s.input_polynomial(*s.split(plant.theta)[1:], y[:, 0], u[:, 0], pad)
    assert dec.model_input[0] == pytest.approx(
        c[0] + c[1] * dec.u[0] + c[2] * dec.u[0] ** 2, rel=1e-12
    )
    assert dec.yhat.shape == (tn.N2 - tn.N1 + 1, 2)
    g = GPC(ModelStructure(nA=2, nB=(1,)), tn, (-100.0, 100.0))
    _attach(g, 20)
    dg = g.step(0, np.array([[0.02], [-0.8], [0.03], [0.03]]), np.ones(20), np.ones(1, dtype=bool))
    assert dg.model_input[0] == dg.u[0] and not dg.clipped[0]


@pytest.mark.parametrize("lam", [np.inf, -1.0, np.nan])
def test_lam_is_finite_and_not_negative_in_every_layer(lam: float) -> None:
    """λ = ∞ has one meaning everywhere: refused, with what to use instead (issue 27);
    the Tuning (config, NMPC, online API) and a batch's per-member weights agree."""
    with pytest.raises(ValueError, match=r"^lam: .*a large finite value"):
        Tuning(lam=lam)
    with pytest.raises(ValueError, match=r"^lam: .*a large finite value"):
        check_lam(lam)
    with pytest.raises(ValueError, match=r"^lam: must be 2 finite numbers in \[0, inf\).*refused"):
        _per_member("lam", [1.0, lam], 2, low=0.0, low_open=False)
    assert Tuning(lam=0.0).lam == 0.0 and check_lam(1e6) == 1e6
