"""NLGPC with Nu > 1 and a rate limit against an independent oracle (method §6.1).

The controller solves its cost in x over a box (``NLGPC.x_box`` and
``nlgpc.qp.box_lsq``). The oracle here solves the problem method §6.1 states
without either: decision j is the input at the first future sample it sets; that
input is confined to the inputs reachable from u(t−1) by per-sample moves of at
most ``du_max`` inside the bounds (found by enumerating a grid of move
sequences); x = c(u) with c written out from θ; the predictions are a plain
simulation of the CARIMA recursion ``A Δŷ(t+i) = Δx(t+i−1)`` from the measured
y; the cost ``Σ (ŷ − w)² + λ Σ x_j²`` is minimised over a grid of those inputs
and refined by scipy's L-BFGS-B in u. Only the controller's public step output
(u, x, ŷ) is compared, so the test survives a refactor of its internals.

Each case has a decision on its rate-limited bound, so an error in the
accumulated limit (the sample a decision sits at, or the number of moves that
reach it) moves the controller's plan away from the oracle's. Checked by hand
(method §6.1's block offset ``m = block + j − 1`` in ``NLGPC.x_box`` changed to
``block + j``, ``j``, ``block + j − 2``, ``0`` or to the same offset for the first
decision; the radius ``(m + 1)·du_max`` changed to ``m·du_max``): every such
change fails at least one case, most fail four or more.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import minimize

from nlgpc.controllers import NLGPC, Inverter, Tuning
from nlgpc.structure import ModelStructure

# model 2 of the paper (eq. 59): A y(t) = B1 u(t−1) + B2 u²(t−1) + ξ(t)
A = np.array([1.0, 0.022, -0.7991])
B1 = np.array([0.029, 0.0269])
B2 = np.array([0.021, 0.003])
STRUCTURE = ModelStructure(nA=2, nB=(1, 1))
THETA = np.concatenate([A[1:], B1, B2])
U_PAST = (0.3, 0.4, 0.5)  # u(t−3), u(t−2), u(t−1)
Y_PAST = (0.25, 0.3, 0.35)  # y(t−2), y(t−1), y(t)


@dataclass(frozen=True)
class Case:
    tuning: Tuning
    bounds: tuple[float, float]
    du_max: float
    w: float  # setpoint over the horizon


CASES = {
    # the first decision held over x(t), x(t+1) (N1 = 2): the second sits at t+2
    "N1=2,Nu=2,up": Case(Tuning(N1=2, N2=4, Nu=2, lam=1e-3), (-100.0, 100.0), 0.1, 1.0),
    # the first decision inside its interval, the second on its lower rate-limited bound
    "N1=2,Nu=2,interior": Case(Tuning(N1=2, N2=4, Nu=2, lam=1e-3), (-100.0, 100.0), 0.2, 0.45),
    # the first decision on its rate limit, the second inside its interval (planned from it)
    "N1=2,Nu=2,first": Case(Tuning(N1=2, N2=4, Nu=2, lam=1e-3), (-100.0, 100.0), 0.2, 0.5),
    "N1=1,Nu=3,up": Case(Tuning(N1=1, N2=4, Nu=3, lam=1e-3), (-100.0, 100.0), 0.1, 1.0),
    "N1=2,Nu=3,up": Case(Tuning(N1=2, N2=5, Nu=3, lam=1e-3), (-100.0, 100.0), 0.1, 1.0),
    "N1=2,Nu=3,down": Case(Tuning(N1=2, N2=5, Nu=3, lam=1e-2), (-100.0, 100.0), 0.05, 0.0),
    # the input bound cuts the reachable interval of the later decisions
    "N1=1,Nu=3,bound": Case(Tuning(N1=1, N2=4, Nu=3, lam=1e-3), (-100.0, 0.65), 0.1, 1.0),
}


def _reachable(u_prev: float, du: float, lo: float, hi: float, moves: int) -> tuple[float, float]:
    """Inputs reachable after ``moves`` per-sample moves within ``du``, staying in bounds."""
    steps = np.linspace(-du, du, 5)
    ends = []
    for seq in itertools.product(steps, repeat=moves):
        path = u_prev + np.cumsum(seq)
        if np.all((lo <= path) & (path <= hi)):
            ends.append(path[-1])
    return min(ends), max(ends)


def _controller(case: Case) -> tuple[NLGPC, int]:
    """The controller started on buffers of one member, its pre-history set at sample 0."""
    ctl = NLGPC(STRUCTURE, case.tuning, Inverter(case.bounds), du_max=case.du_max)
    k = ctl.pad_needed  # buffer index of sample 0
    y = np.full((k + 20, 1), Y_PAST[0])
    u = np.full((k + 20, 1), U_PAST[0])
    u[k - 3 : k, 0] = U_PAST
    y[k - 2 : k + 1, 0] = Y_PAST
    ctl.start(y, u)
    return ctl, k


def _step(ctl: NLGPC, w: np.ndarray) -> SimpleNamespace:
    """Sample 0's decision of the one member, as plain numbers."""
    dec = ctl.step(0, THETA[:, None], w, np.ones(1, dtype=bool))
    assert not dec.stops
    return SimpleNamespace(
        u=float(dec.u[0]),
        x=float(dec.model_input[0]),
        yhat=dec.yhat[:, 0],
        clipped=bool(dec.clipped[0]),
    )


def _x_of(u: np.ndarray | float) -> np.ndarray | float:
    """x(t+m) as a function of the input at t+m, the later inputs held (c of eq. 54)."""
    u_prev = U_PAST[-1]
    return B1[1] * u_prev + B2[1] * u_prev**2 + B1[0] * u + B2[0] * u**2


def _oracle(case: Case, w: np.ndarray, grid: int = 61) -> tuple[np.ndarray, np.ndarray, list]:
    """The decisions x_j, the predictions ŷ(t+1 … t+N2) and the x interval of each decision."""
    tn = case.tuning
    N1, N2, Nu = tn.N1, tn.N2, tn.Nu
    # x(t+m), m = 0 … N2−1, set by decision owner[m]: the first held until ŷ(t+N1) (method
    # §6.1: x(t) = … = x(t+N1−d−1), d = 0), then one decision per sample, the last held (A4)
    owner = [0] * N1 + list(range(1, Nu))
    owner += [Nu - 1] * (N2 - len(owner))
    first = [owner.index(j) for j in range(Nu)]  # the sample each decision's input is set at
    # the input at sample t+m has been moved m + 1 times since u(t−1) ...
    R = [_reachable(U_PAST[-1], case.du_max, *case.bounds, m + 1) for m in first]
    # ... on the admissible branch (method §7): dx/du = B1[0] + 2 B2[0] u > 0 (the gain's
    # sign), where x(u) increases, so the interval's image is [x(a), x(b)]
    vertex = -B1[0] / (2 * B2[0])
    X_box = [(_x_of(max(a, vertex)), _x_of(b)) for a, b in R]
    x_prev = B1[0] * U_PAST[-1] + B1[1] * U_PAST[-2] + B2[0] * U_PAST[-1] ** 2
    x_prev += B2[1] * U_PAST[-2] ** 2  # x(t−1)
    D = np.convolve(A, [1.0, -1.0])  # ΔA

    def evaluate(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xs = [X[..., owner[m]] for m in range(N2)]
        yh = {-j: np.full(X.shape[:-1], v) for j, v in enumerate(Y_PAST[::-1])}
        for i in range(1, N2 + 1):
            dx = xs[i - 1] - (xs[i - 2] if i >= 2 else x_prev)
            yh[i] = -D[1] * yh[i - 1] - D[2] * yh[i - 2] - D[3] * yh[i - 3] + dx
        Yh = np.stack([yh[i] for i in range(1, N2 + 1)], axis=-1)
        e = Yh[..., N1 - 1 :] - w[N1 : N2 + 1]
        return (e**2).sum(-1) + tn.lam * (X**2).sum(-1), Yh

    axes = np.meshgrid(*[np.linspace(a, b, grid) for a, b in X_box], indexing="ij")
    X = np.stack([g.ravel() for g in axes], axis=-1)
    start = X[np.argmin(evaluate(X)[0])]
    opts = {"ftol": 1e-16, "gtol": 1e-13, "maxiter": 2000}
    res = minimize(
        lambda v: evaluate(v[None, :])[0][0], start, bounds=X_box, method="L-BFGS-B", options=opts
    )
    return res.x, evaluate(res.x[None, :])[1][0], X_box


@pytest.mark.parametrize("name", list(CASES))
def test_nu_gt_1_with_a_rate_limit_equals_the_oracle(name: str) -> None:
    case = CASES[name]
    ctl, _ = _controller(case)
    w = np.full(20, case.w)
    x_opt, yhat, box = _oracle(case, w)
    rec = _step(ctl, w)
    # the case is meaningful: a decision sits on an end of its interval
    ends = [min(abs(x_opt[j] - box[j][0]), abs(x_opt[j] - box[j][1])) for j in range(len(box))]
    assert min(ends) < 1e-12
    assert rec.x == pytest.approx(x_opt[0], abs=1e-8)
    np.testing.assert_allclose(rec.yhat, yhat[case.tuning.N1 - 1 :], atol=1e-7)
    assert rec.x == pytest.approx(_x_of(rec.u), abs=1e-12)  # u is the root of x(u) = x
    assert abs(rec.u - U_PAST[-1]) <= case.du_max * (1 + 1e-12)


def test_the_oracle_equals_the_controller_without_binding_limits() -> None:
    """The oracle itself: with limits that never bind it is the unconstrained law."""
    case = Case(Tuning(N1=2, N2=5, Nu=3, lam=1e-3), (-100.0, 100.0), 50.0, 1.0)
    ctl, _ = _controller(case)
    w = np.full(20, case.w)
    x_opt, yhat, box = _oracle(case, w)
    rec = _step(ctl, w)
    assert not rec.clipped
    assert all(box[j][0] + 1e-3 < x_opt[j] < box[j][1] - 1e-3 for j in range(3))
    assert rec.x == pytest.approx(x_opt[0], abs=1e-8)
    np.testing.assert_allclose(rec.yhat, yhat[1:], atol=1e-7)
