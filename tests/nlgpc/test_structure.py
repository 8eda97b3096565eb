"""Tests of nlgpc.structure (θ, φ(t), x(t), eq. 54) and the Hammerstein plants (method §2.1–§4)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import polynomial as npoly

from nlgpc import HammersteinPlant, History, ModelStructure
from nlgpc.plants.hammerstein import PAPER_MODELS

MODELS = ["model1", "model2", "model3", "model4"]


def _history(s: ModelStructure, samples: int = 12, seed: int = 0) -> History:
    """Buffers with distinct random values everywhere (pre-history included)."""
    rng = np.random.default_rng(seed)
    h = History(samples, s.max_lag + 2)
    h.y[:] = rng.uniform(-2, 2, h.y.size)
    h.u[:] = rng.uniform(-2, 2, h.u.size)
    return h


def _expected_phi(name: str, y, u, k: int, lag: int = 0) -> list[float]:
    """φ(t) of method §4 written out by hand for the paper's models (d = 0)."""
    base = [-y[k - 1], -y[k - 2], u[k - 1], u[k - 2]]
    if name == "model1":
        return base
    if name == "model2":
        return [*base, u[k - 1] ** 2, u[k - 2] ** 2]
    if name == "model3":
        return [
            -y[k - 1], -y[k - 2],
            u[k - 1], u[k - 2], u[k - 3],
            u[k - 1] ** 2, u[k - 2] ** 2, u[k - 3] ** 2,
        ]  # fmt: skip
    # model 4: p(t) = u(t−1)·y(t−1−ℓ)
    p0 = u[k - 1] * y[k - 1 - lag]
    p1 = u[k - 2] * y[k - 2 - lag]
    return [*base, u[k - 1] ** 2, u[k - 2] ** 2, p0, p1]


@pytest.mark.parametrize("name", MODELS)
def test_regressor_ordering_and_values(name: str) -> None:
    s = HammersteinPlant.paper(name).structure
    h = _history(s)
    for t in (0, 3, 11):
        k = h.index(t)
        phi = s.regressor(h.y, h.u, k)
        np.testing.assert_array_equal(phi, _expected_phi(name, h.y, h.u, k))


@pytest.mark.parametrize("lag", [0, 1])
def test_bilinear_regressor_lag(lag: int) -> None:
    s = HammersteinPlant.paper("model4", lag=lag).structure
    assert s.lag == lag
    h = _history(s, seed=1)
    k = h.index(5)
    phi = s.regressor(h.y, h.u, k)
    np.testing.assert_array_equal(phi, _expected_phi("model4", h.y, h.u, k, lag=lag))


def test_regressor_with_dead_time() -> None:
    s = ModelStructure(nA=1, nB=(1, 0), d=2)
    h = _history(s, seed=2)
    k = h.index(4)
    phi = s.regressor(h.y, h.u, k)
    # y(t) = −a1 y(t−1) + b1_0 u(t−3) + b1_1 u(t−4) + b2_0 u²(t−3)
    np.testing.assert_array_equal(phi, [-h.y[k - 1], h.u[k - 3], h.u[k - 4], h.u[k - 3] ** 2])


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("lag", [0, 1])
def test_input_polynomial_matches_pseudo_input(name: str, lag: int) -> None:
    plant = HammersteinPlant.paper(name, lag=lag)
    s = plant.structure
    _, Bs, Bbl = s.split(plant.theta)
    h = _history(s, seed=3)
    for t in range(0, 10):
        k = h.index(t)
        c = s.input_polynomial(Bs, Bbl, h.y, h.u, k)
        assert c.size == s.n + 1
        assert c[1] == pytest.approx(Bs[0][0] + (0 if Bbl is None else Bbl[0] * h.y[k - lag]))
        x = float(s.pseudo_input_series(Bs, Bbl, h.y, h.u, k, k + 1)[0])
        assert npoly.polyval(h.u[k], c) == pytest.approx(x, rel=1e-13, abs=1e-13)
        # the regressor one sample later is built from the same x: y(t+1) = −a·y + x(t)
        phi = s.regressor(h.y, h.u, k + 1)
        A = s.split(plant.theta)[0]
        assert phi @ plant.theta == pytest.approx(-(A[1:] @ h.y[k : k - s.nA : -1]) + x)


@pytest.mark.parametrize("name", MODELS)
def test_signals_of_members_are_each_members_own(name: str) -> None:
    """Buffers ``(length, S)`` and θ ``(n, S)``: member i's regressor, pseudo-input and input
    polynomial are those of its own 1-D signals and θ, bit for bit (no cross-talk)."""
    s = HammersteinPlant.paper(name, lag=1).structure
    rng = np.random.default_rng(8)
    S, L = 5, 40
    y, u = rng.standard_normal((L, S)), rng.standard_normal((L, S))
    theta = rng.standard_normal((s.n_params, S))
    A, Bs, Bbl = s.split(theta)
    k = 30
    phi = s.regressor(y, u, k)
    xs = s.pseudo_input_series(Bs, Bbl, y, u, k - 6, k)
    c = s.input_polynomial(Bs, Bbl, y, u, k)
    assert A.shape == (s.nA + 1, S) and phi.shape == (s.n_params, S) and xs.shape == (6, S)
    for i in range(S):
        Ai, Bi, Bbli = s.split(theta[:, i])
        np.testing.assert_array_equal(A[:, i], Ai)
        np.testing.assert_array_equal(phi[:, i], s.regressor(y[:, i], u[:, i], k))
        xi = s.pseudo_input_series(Bi, Bbli, y[:, i], u[:, i], k - 6, k)
        np.testing.assert_array_equal(xs[:, i], xi)
        np.testing.assert_array_equal(c[:, i], s.input_polynomial(Bi, Bbli, y[:, i], u[:, i], k))


def test_input_polynomial_does_not_read_the_current_input() -> None:
    s, theta = ModelStructure.from_polynomials([1.0, 0.5], [(1.0, 0.3), (0.2, 0.1)], [0.4, 0.2])
    _, Bs, Bbl = s.split(theta)
    h = _history(s, seed=4)
    k = h.index(6)
    c1 = s.input_polynomial(Bs, Bbl, h.y, h.u, k)
    h.u[k] = 1e6
    np.testing.assert_array_equal(s.input_polynomial(Bs, Bbl, h.y, h.u, k), c1)


@pytest.mark.parametrize("name", MODELS)
def test_split_pack_round_trip(name: str) -> None:
    m = PAPER_MODELS[name]
    s, theta = ModelStructure.from_polynomials(m["A"], m["B"], m["B_bl"])
    A, Bs, Bbl = s.split(theta)
    np.testing.assert_array_equal(A, m["A"])
    for Bj, ref in zip(Bs, m["B"], strict=True):
        np.testing.assert_array_equal(Bj, ref)
    if m["B_bl"] is None:
        assert Bbl is None
    else:
        np.testing.assert_array_equal(Bbl, m["B_bl"])
    np.testing.assert_array_equal(s.pack(A, Bs, Bbl), theta)
    assert theta.size == s.n_params == len(s.param_names)


def test_param_names_and_initial_theta() -> None:
    s = HammersteinPlant.paper("model4").structure
    assert s.param_names == ["a1", "a2", "b1_0", "b1_1", "b2_0", "b2_1", "bl_0", "bl_1"]
    th0 = s.initial_theta()  # A10: b_0j = 1, others 1e-3
    np.testing.assert_array_equal(th0, [1e-3, 1e-3, 1.0, 1e-3, 1.0, 1e-3, 1e-3, 1e-3])
    s3 = HammersteinPlant.paper("model3").structure
    assert s3.b_lead_index == [2, 5]
    np.testing.assert_array_equal(s3.initial_theta(b_lead=-2.0, small=0.0)[[2, 5]], [-2.0, -2.0])


def test_pack_rejects_wrong_orders() -> None:
    s = ModelStructure(nA=2, nB=(1,))
    with pytest.raises(ValueError, match=r"^A:"):
        s.pack([1.0, 0.1], [[1.0, 0.1]])
    with pytest.raises(ValueError, match=r"^B\[0\]:"):
        s.pack([1.0, 0.1, 0.2], [[1.0]])
    with pytest.raises(ValueError, match=r"^B_bl:"):
        s.pack([1.0, 0.1, 0.2], [[1.0, 0.1]], [0.3])
    with pytest.raises(ValueError, match=r"^theta:"):
        s.split(np.zeros(5))


# --- the plants -----------------------------------------------------------------------------


@pytest.mark.parametrize("name", MODELS)
def test_plant_output_is_phi_theta_plus_noise(name: str) -> None:
    sigma2 = 1e-3
    plant = HammersteinPlant.paper(name, noise_var=sigma2)
    s, theta = plant.structure, plant.theta
    rng_u = np.random.default_rng(8)
    u = rng_u.uniform(-1.5, 1.5, 40)
    y = [plant.reset(np.random.default_rng(9))]
    y += [plant.step(float(v)) for v in u[:-1]]
    noise = np.sqrt(sigma2) * np.random.default_rng(9).standard_normal(40)
    # the same difference equation written out, from rest
    h = History(40, s.max_lag)
    for t in range(40):
        k = h.index(t)
        h.y[k] = s.regressor(h.y, h.u, k) @ theta + noise[t]
        h.u[k] = u[t]
    np.testing.assert_allclose(y, h.y[h.pad : h.pad + 40], rtol=0, atol=1e-14)


def test_model1_difference_equation_by_hand() -> None:
    plant = HammersteinPlant.paper("model1", noise_var=0.0)
    plant.reset(np.random.default_rng(0))
    u = [1.0, 0.5, -0.2, 0.0]
    ys = [plant.step(v) for v in u]
    y, uu = [0.0, 0.0], [0.0, 0.0]  # y(t−2), y(t−1) at rest
    for t in range(4):
        uu.append(u[t])
        # eq. 58: y(t+1) = −0.0220 y(t) + 0.7991 y(t−1) + 0.0290 u(t) + 0.0269 u(t−1)
        y.append(-0.0220 * y[-1] + 0.7991 * y[-2] + 0.0290 * uu[-1] + 0.0269 * uu[-2])
        assert ys[t] == pytest.approx(y[-1], abs=1e-15)


@pytest.mark.parametrize(("name", "u"), [(m, v) for m in MODELS for v in (0.7, -0.4, 1.5)])
def test_steady_state_output_matches_a_long_run(name: str, u: float) -> None:
    plant = HammersteinPlant.paper(name, noise_var=0.0, samples=16)  # capacity grows
    plant.reset(np.random.default_rng(0))
    y = 0.0
    for _ in range(400):  # the slow pole 0.905^400 ≈ 5e-18
        y = plant.step(u)
    assert y == pytest.approx(plant.steady_state_output(u), rel=1e-10, abs=1e-12)


def test_paper_facts_of_spec_2_1() -> None:
    m1 = HammersteinPlant.paper("model1", noise_var=0.0)
    A, (B,), _ = m1.structure.split(m1.theta)
    # method §2.1: B1(1)/A(1) = 0.0559/0.2229 ≈ 0.2508, A's roots 0.883 and −0.905
    assert B.sum() == pytest.approx(0.0559, abs=1e-12)
    assert A.sum() == pytest.approx(0.2229, abs=1e-12)
    assert m1.steady_state_output(1.0) == pytest.approx(0.2508, abs=1e-4)
    roots = np.sort(np.roots(A))  # z² + a1 z + a2
    np.testing.assert_allclose(roots, [-0.905, 0.883], atol=1e-3)
    assert np.all(np.abs(roots) < 1)


@pytest.mark.parametrize("name", ["model1", "model2", "model3", "model4"])
@pytest.mark.parametrize("u", [-0.8, 0.3, 1.1])
def test_steady_output_is_where_the_difference_equation_settles(name: str, u: float) -> None:
    # second formulation: run the noise-free difference equation with u held until it rests
    plant = HammersteinPlant.paper(name)
    s, theta = plant.structure, plant.theta
    A, Bs, Bbl = s.split(theta)
    y = np.zeros(4000)
    for t in range(10, y.size):
        y[t] = -sum(A[i] * y[t - i] for i in range(1, A.size))
        y[t] += sum(Bj[r] * u**j for j, Bj in enumerate(Bs, start=1) for r in range(Bj.size))
        if Bbl is not None:
            y[t] += sum(Bbl[r] * u * y[t - 1 - s.lag - r] for r in range(Bbl.size))
    want = float(s.steady_output(theta, u))
    if abs(y[-1] - y[-2]) > 1e-12:  # unstable with u frozen here: the map is still the fixed point
        pytest.skip("frozen-input dynamics not stable at this u")
    assert y[-1] == pytest.approx(want, rel=1e-9, abs=1e-12)
    assert plant.steady_state_output(u) == want


def test_steady_output_of_an_array_is_elementwise_within_an_ulp() -> None:
    s, theta = HammersteinPlant.paper("model2").structure, HammersteinPlant.paper("model2").theta
    u = np.linspace(-2.0, 2.0, 41)
    by_one = np.array([s.steady_output(theta, float(v)) for v in u])
    assert s.steady_output(theta, u) == pytest.approx(by_one, rel=4e-16, abs=1e-300)
    assert s.steady_output(theta, u).shape == u.shape
