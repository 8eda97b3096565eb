"""Certified lower bounds on the limit of a Hammerstein plant (method §10.4).

The limit (:mod:`nlgpc.optimal`) is the best IAE a local solver found: an upper bound
of the true minimum. For a Hammerstein plant whose input nonlinearity is a polynomial of
degree ≤ 2 (models 1–3: linear dynamics ``A y = B_1 u + B_2 u²``), this module bounds the
true minimum from below.

The lifted problem. With ``v(k) = u(k)²`` the output is *affine* in ``(u, v)``:
``y = y_0 + H_1 u + H_2 v`` (``H_j`` the lower-triangular Toeplitz matrix of the
impulse response of ``q^{-d-1} B_j / A``, ``y_0`` the free response from rest;
:class:`Lifted`), and the IAE ``Σ_{t ∈ W} |w(t) − y(t)|`` is an LP in slacks
``s(t) ≥ ±(w(t) − y(t))``. Only ``v = u²`` is non-convex. Over an input box
``l ≤ u ≤ h`` its convex hull is ``u² ≤ v ≤ (l + h) u − l h`` (below the secant); the
convex side ``v ≥ u²`` is imposed by tangent cuts ``v ≥ 2a u − a²`` (each valid for every
u), added where the LP's solution violates it (outer approximation, :func:`relax`).
Every feasible input sequence ``u`` of the true problem, with ``v = u²`` and
``s = |w − y|``, is feasible for the LP with the same objective, so the LP's minimum is at
most the true minimum: a lower bound.

Tightening (:func:`lower_bound`), each a relaxation of the true problem over a box that
contains its minimiser:

- *cuts*: tangent cuts at the LP's ``u`` until ``u² − v ≤`` a tolerance (the LP then
  converges to the convex relaxation ``v ≥ u²``);
- *OBBT* (optimisation-based bound tightening): with the objective capped by a known
  upper bound ``U`` (``Σ s ≤ U``: every minimiser satisfies it), minimise and maximise each
  ``u(k)`` over the relaxation; the box shrinks and with it every secant;
- *branch and bound*: spatial branching of one input's interval at a time, on the input
  whose lifted variable is most violated, weighted by the LP's price of ``v(k)``
  (``|H_2ᵀ λ|``, the objective's sensitivity), best-first; a node is pruned when its
  bound reaches ``U``; the bound is the least bound of the open nodes (monotone).

Certification. HiGHS solves each LP to a tolerance, so its objective is not used as the
bound. The bound is the Lagrangian dual value of the LP at HiGHS's multipliers ``λ ≥ 0``
(clipped to ≥ 0): ``L(λ) = −λᵀb + Σ_i min_{x_i ∈ [l_i, h_i]} (c + Aᵀλ)_i x_i``, a lower
bound of the LP for *any* ``λ ≥ 0`` because every variable has a finite box (the slacks
``s(t) ≤ |w(t) − y_0(t)| + Σ_k |H_1| max|u| + |H_2| max v``, a bound every feasible point
obeys), so no dual feasibility is assumed; it is then lowered by a bound of its own
floating-point rounding (:func:`dual_bound`).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import sparse
from scipy.optimize import linprog
from scipy.signal import lfilter

from nlgpc.adjoint import DifferenceEquation

__all__ = [
    "LP",
    "BranchAndBound",
    "Lifted",
    "Problem",
    "Relaxation",
    "branch_and_bound",
    "dual_bound",
    "obbt",
    "relax",
]

Array = NDArray[np.float64]

VIOLATION_TOL = 1e-7  # cuts: stop when max_k u(k)² − v(k) <= this (plant units²)
GRID = 3  # the first tangent points of each input: a grid over its interval
MAX_CUT_ROUNDS = 40  # cuts: rounds of tangent cuts per relaxation, at most
STALL, STALL_TOL = 3, 1e-9  # cuts: stop when 3 rounds raised the bound by <= 1e-9 (relative)
DUAL_TOL = 1e-9  # HiGHS's feasibility tolerances: small reduced-cost error × a wide box
ATOL = 1e-9  # branch and bound: an absolute gap this small is closed (a zero limit)
EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class Lifted:
    """The plant's outputs as an affine function of the lifted inputs (module docstring).

    Attributes
    ----------
    y0
        The free response (every decision input 0), ``(n,)``.
    H
        ``H[j−1]`` maps ``u^j`` of the ``m`` decision inputs to the outputs, ``(n, m)``.
    m
        The decision inputs: ``u(0) … u(m−1)``, the ones that move an output of the run.
    """

    y0: Array
    H: tuple[Array, ...]
    m: int

    @classmethod
    def of(cls, model: DifferenceEquation, n: int) -> Lifted:
        """The lifted form of ``model`` over a run of ``n`` samples.

        Refused for a bilinear plant or input powers beyond 2 (this relaxation lifts
        ``u²`` only).
        """
        if not isinstance(model, DifferenceEquation):
            raise ValueError(f"model: must be a DifferenceEquation, got {model!r}")
        if model.c is not None:
            raise ValueError("model: a bilinear plant is not affine in its input powers")
        if len(model.B) > 2:
            raise ValueError(f"model: input powers up to 2 only, got {len(model.B)}")
        m = max(n - model.delay, 1)
        y0, _ = model.forward(np.zeros(n))
        den = np.concatenate([[1.0], model.a])
        H = []
        for Bj in model.B:
            num = np.concatenate([np.zeros(model.delay), Bj])
            imp = np.zeros(n)
            imp[0] = 1.0
            h = lfilter(num, den, imp)  # y(t) of a unit u^j at sample 0
            Hj = np.zeros((n, m))
            for k in range(m):
                Hj[k:, k] = h[: n - k]
            H.append(Hj)
        return cls(np.asarray(y0, dtype=float), tuple(H), m)

    def outputs(self, u: ArrayLike) -> Array:
        """``y`` for the decision inputs ``u`` (``m`` values)."""
        u = np.asarray(u, dtype=float)
        return self.y0 + sum((Hj @ u**j for j, Hj in enumerate(self.H, start=1)), np.zeros(1))


@dataclass(frozen=True)
class Relaxation:
    """One LP relaxation over a box (:func:`relax`).

    Attributes
    ----------
    bound
        The certified lower bound (:func:`dual_bound`); ``inf`` if the LP is infeasible
        over the box (no point of the box beats the cap).
    objective
        HiGHS's objective (not a bound: within its tolerance).
    u, v
        The LP's inputs and lifted squares.
    violation
        ``max_k u(k)² − v(k)``: how far the last LP's point lies below the parabola
        (the cuts' stopping test).
    price
        ``|H_2ᵀ λ|``: the objective's sensitivity to each ``v(k)``.
    rounds
        Rounds of tangent cuts.
    margin
        The rounding margin subtracted from the dual value.
    """

    bound: float
    objective: float
    u: Array = field(repr=False)
    v: Array = field(repr=False)
    violation: float = 0.0
    price: Array = field(default_factory=lambda: np.zeros(0), repr=False)
    rounds: int = 0
    margin: float = 0.0


@dataclass(frozen=True)
class LP:
    """``min cᵀx  s.t.  A x ≤ b,  E x = f,  lo ≤ x ≤ hi`` (``A``, ``E`` sparse)."""

    c: Array
    A: sparse.csr_array
    b: Array
    E: sparse.csr_array
    f: Array
    lo: Array
    hi: Array


class Problem:
    """The LP of the lifted IAE over one window (module docstring).

    Variables ``x = [u (m), v (m, with u² only), y (n), s (window)]``; the dynamics
    ``A(q) y = Σ_j q^{-d-1} B_j(q) u^j`` as sparse equalities (the pre-history of rest
    on their right-hand side: the free response ``y_0`` satisfies them with every
    decision input 0), ``±(w − y) ≤ s`` on the window, the cuts and secants.
    """

    def __init__(self, lifted: Lifted, model: DifferenceEquation, w: ArrayLike, first: int) -> None:
        w = np.asarray(w, dtype=float)
        if w.shape != lifted.y0.shape:
            raise ValueError(f"w: must have {lifted.y0.size} setpoints, got {w.shape}")
        if not 0 <= first < w.size:
            raise ValueError(f"first: must be in [0, {w.size}), got {first}")
        self.lifted, self.w, self.first = lifted, w, first
        self.m = lifted.m
        self.n = w.size
        self.p = len(lifted.H)  # 1 (linear) or 2 (u and u²)
        self.nw = self.n - first
        m, n, p = self.m, self.n, self.p
        self.iu, self.iy, self.i_s = 0, p * m, p * m + n  # column offsets
        self.ncol = p * m + n + self.nw
        rows, cols, vals = [], [], []
        y0 = lifted.y0
        f = y0.copy()
        for t in range(n):
            rows.append(t), cols.append(self.iy + t), vals.append(1.0)
            for i, ai in enumerate(model.a, start=1):
                if t - i >= 0:
                    rows.append(t), cols.append(self.iy + t - i), vals.append(float(ai))
                    f[t] += ai * y0[t - i]
            for j, Bj in enumerate(model.B):
                for r, bjr in enumerate(Bj):
                    k = t - model.delay - r
                    if 0 <= k < m:
                        rows.append(t), cols.append(j * m + k), vals.append(-float(bjr))
        self.E = sparse.csr_array((vals, (rows, cols)), shape=(n, self.ncol))
        self.f = f
        tw = np.arange(self.nw)
        ones = np.ones(self.nw)
        # w − y ≤ s  ⇔  −y − s ≤ −w;   y − w ≤ s  ⇔  y − s ≤ w
        self.A_fit = sparse.csr_array(
            (
                np.concatenate([-ones, -ones, ones, -ones]),
                (
                    np.concatenate([tw, tw, self.nw + tw, self.nw + tw]),
                    np.concatenate([self.iy + first + tw, self.i_s + tw] * 2),
                ),
            ),
            shape=(2 * self.nw, self.ncol),
        )
        self.b_fit = np.concatenate([-w[first:], w[first:]])
        self.c = np.zeros(self.ncol)
        self.c[self.i_s :] = 1.0

    def iae(self, u: ArrayLike) -> float:
        """The exact IAE of the decision inputs ``u`` on the window."""
        y = self.lifted.outputs(u)
        return float(np.abs(self.w[self.first :] - y[self.first :]).sum())

    def build(
        self, lo: Array, hi: Array, tangents: Sequence[Sequence[float]], cap: float | None
    ) -> LP:
        """The LP over the box ``[lo, hi]`` with the tangent points ``tangents[k]`` of
        input k and, if given, ``Σ s ≤ cap``.

        Every variable gets a finite box that every feasible point obeys (for
        :func:`dual_bound`): ``v`` the range of u² over ``[lo, hi]``, ``y`` the interval
        image ``y_0 + Σ_j H_j [range of u^j]``, ``s`` the largest ``|w − y|`` over it.
        """
        m, p, ncol = self.m, self.p, self.ncol
        blocks, rhs = [self.A_fit], [self.b_fit]
        xlo, xhi = [lo], [hi]
        ylo = self.lifted.y0.copy()
        yhi = self.lifted.y0.copy()
        ranges = [(lo, hi)]
        if p == 2:
            vlo = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(lo * lo, hi * hi))
            vhi = np.maximum(lo * lo, hi * hi)
            xlo.append(vlo)
            xhi.append(vhi)
            ranges.append((vlo, vhi))
            ks = np.concatenate([np.full(len(t), k) for k, t in enumerate(tangents)])
            a = np.concatenate([np.asarray(t, dtype=float) for t in tangents])
            i = np.arange(a.size)
            # v ≥ 2a u − a²  ⇔  2a u − v ≤ a²
            cut = sparse.csr_array(
                (
                    np.concatenate([2.0 * a, -np.ones(a.size)]),
                    (np.tile(i, 2), np.concatenate([ks, m + ks])),
                ),
                shape=(a.size, ncol),
            )
            k = np.arange(m)
            # v ≤ (l + h) u − l h  ⇔  −(l + h) u + v ≤ −l h
            sec = sparse.csr_array(
                (
                    np.concatenate([-(lo + hi), np.ones(m)]),
                    (np.tile(k, 2), np.concatenate([k, m + k])),
                ),
                shape=(m, ncol),
            )
            blocks += [cut, sec]
            rhs += [a * a, -lo * hi]
        for Hj, (plo, phi) in zip(self.lifted.H, ranges, strict=True):
            pos, neg = np.maximum(Hj, 0.0), np.minimum(Hj, 0.0)
            ylo += pos @ plo + neg @ phi
            yhi += pos @ phi + neg @ plo
        pad = 1e-9 * (1.0 + np.maximum(np.abs(ylo), np.abs(yhi)))  # the sums' rounding
        ylo, yhi = ylo - pad, yhi + pad
        ww = self.w[self.first :]
        smax = np.maximum(np.abs(ww - ylo[self.first :]), np.abs(ww - yhi[self.first :]))
        xlo += [ylo, np.zeros(self.nw)]
        xhi += [yhi, smax * (1.0 + 1e-9) + 1e-9]
        if cap is not None:
            blocks.append(sparse.csr_array(self.c[None, :]))
            rhs.append(np.array([cap]))
        A = sparse.csr_array(sparse.vstack(blocks, format="csr"))
        return LP(
            self.c, A, np.concatenate(rhs), self.E, self.f, np.concatenate(xlo), np.concatenate(xhi)
        )


def dual_bound(lp: LP, lam: Array, mu: Array) -> tuple[float, float]:
    """The Lagrangian lower bound of ``lp`` at the multipliers ``λ`` (of ``A x ≤ b``,
    clipped to ``≥ 0``) and ``μ`` (of ``E x = f``, any sign).

    ``L = −λᵀb − μᵀf + Σ_i min(r_i lo_i, r_i hi_i)``, ``r = c + Aᵀλ + Eᵀμ``: for every
    feasible x, ``cᵀx ≥ cᵀx + λᵀ(Ax − b) + μᵀ(Ex − f) ≥ L``. Returns ``L`` lowered by a
    bound of its rounding error, and that bound: a float sum of K terms is within
    ``γ Σ|terms|`` of the exact one, ``γ = 2 K ε`` (Higham, *Accuracy and Stability of
    Numerical Algorithms*, §3.1), applied to ``r`` and to the sum.
    """
    if not (np.all(np.isfinite(lp.lo)) and np.all(np.isfinite(lp.hi))):
        raise ValueError("lp: the Lagrangian bound needs a finite box on every variable")
    lam = np.maximum(np.asarray(lam, dtype=float), 0.0)
    mu = np.asarray(mu, dtype=float)
    r = lp.c + lp.A.T @ lam + lp.E.T @ mu
    pick = np.minimum(r * lp.lo, r * lp.hi)
    value = float(-lam @ lp.b - mu @ lp.f + pick.sum())
    big = np.maximum(np.abs(lp.lo), np.abs(lp.hi))
    k = lp.A.shape[0] + lp.E.shape[0] + lp.A.shape[1] + 2
    gamma = 2.0 * k * EPS
    r_err = gamma * (np.abs(lp.c) + abs(lp.A).T @ lam + abs(lp.E).T @ np.abs(mu))
    err = gamma * (float(lam @ np.abs(lp.b)) + float(np.abs(mu) @ np.abs(lp.f)))
    err += gamma * float(np.abs(pick).sum()) + float(r_err @ big)
    return value - err, err


def _solve_lp(
    lp: LP, c: Array | None = None
) -> tuple[str, Array | None, float, Array | None, Array | None]:
    """HiGHS on ``lp`` (objective ``c`` if given): status, x, objective, ``λ ≥ 0``, ``μ``.

    Dual simplex at tight tolerances (:data:`DUAL_TOL`) first; if HiGHS ends without a
    verdict (it can, on a box cut nearly to infeasibility by the cap), its interior point
    method at its default tolerances. The multipliers only feed :func:`dual_bound`, valid
    for any ``λ ≥ 0``, so the looser fallback costs tightness, never validity.
    """
    c = lp.c if c is None else c
    tight = {"dual_feasibility_tolerance": DUAL_TOL, "primal_feasibility_tolerance": DUAL_TOL}
    res = None
    for method, options in (("highs-ds", tight), ("highs-ipm", {})):
        res = linprog(
            c,
            A_ub=lp.A,
            b_ub=lp.b,
            A_eq=lp.E,
            b_eq=lp.f,
            bounds=np.column_stack([lp.lo, lp.hi]),
            method=method,
            options=options,
        )
        if res.status in (0, 2):
            break
    assert res is not None
    if res.status == 2:
        return "infeasible", None, math.inf, None, None
    if res.status != 0:
        return f"failed: {res.message}", None, math.nan, None, None
    lam = -np.asarray(res.ineqlin.marginals, dtype=float)
    mu = -np.asarray(res.eqlin.marginals, dtype=float)
    return "optimal", np.asarray(res.x, dtype=float), float(res.fun), lam, mu


def relax(
    prob: Problem,
    lo: ArrayLike,
    hi: ArrayLike,
    tangents: list[list[float]] | None = None,
    *,
    cap: float | None = None,
    rounds: int = MAX_CUT_ROUNDS,
    tol: float = VIOLATION_TOL,
) -> Relaxation:
    """The LP relaxation over the box ``[lo, hi]`` with tangent cuts added until the
    violation ``max u² − v`` is at most ``tol``, :data:`STALL` rounds raised the bound by
    at most :data:`STALL_TOL` (relative), or ``rounds`` rounds are spent.

    ``tangents`` (one list of tangent points per input) is extended in place with the
    cuts added (a cut is valid for every box, so a caller can pool them). Every round's
    LP is a relaxation; the bound returned is the best (largest) certified one.
    """
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    if lo.shape != (prob.m,) or hi.shape != (prob.m,) or np.any(hi < lo):
        raise ValueError(f"lo, hi: must be {prob.m} inputs with lo <= hi")
    if tangents is None:
        tangents = [list(np.linspace(lo[k], hi[k], GRID)) for k in range(prob.m)]
    best = -math.inf
    trail: list[float] = []
    out: Relaxation | None = None
    for k in range(max(rounds, 1)):
        lp = prob.build(lo, hi, tangents, cap)
        status, x, fun, lam, mu = _solve_lp(lp)
        if status == "infeasible":
            return Relaxation(math.inf, math.inf, lo.copy(), lo * lo, 0.0, np.zeros(prob.m), k)
        if x is None or lam is None or mu is None:  # no verdict: the bound so far stands (or none)
            if out is not None:
                return out
            return Relaxation(
                -math.inf,
                math.nan,
                0.5 * (lo + hi),
                np.maximum(lo * lo, hi * hi),
                math.nan,
                np.zeros(prob.m),
                k,
            )
        bound, margin = dual_bound(lp, lam, mu)
        best = max(best, bound)
        trail.append(best)
        u = x[: prob.m]
        if prob.p == 1:
            return Relaxation(best, fun, u, u * u, 0.0, np.zeros(prob.m), k + 1, margin)
        v = x[prob.m : 2 * prob.m]
        below = u * u - v  # v ≥ u² violated: a tangent cut at u removes the point
        price = np.abs(prob.E[:, prob.m : 2 * prob.m].T @ mu)  # ∂L/∂v(k) through the dynamics
        out = Relaxation(best, fun, u, v, float(below.max()), price, k + 1, margin)
        if below.max() <= tol or (
            len(trail) > STALL and trail[-1] - trail[-1 - STALL] <= STALL_TOL * max(1.0, abs(best))
        ):
            break
        for j in np.flatnonzero(below > tol):
            tangents[j].append(float(u[j]))
    assert out is not None
    return out


def obbt(
    prob: Problem,
    lo: Array,
    hi: Array,
    tangents: list[list[float]],
    cap: float,
    inputs: Sequence[int] | None = None,
) -> tuple[Array, Array]:
    """One round of optimisation-based bound tightening (module docstring).

    For each input k (``inputs``, default all) minimise and maximise ``u(k)`` over the
    relaxation with ``Σ s ≤ cap``; the new bound is the LP's certified dual bound
    (:func:`dual_bound`, so it never cuts off a feasible point), widened by nothing
    further. The box is updated in place as it shrinks, so later inputs see tighter
    secants.
    """
    lo, hi = lo.copy(), hi.copy()
    m = prob.m
    for k in range(m) if inputs is None else inputs:
        for sign in (1.0, -1.0):
            lp = prob.build(lo, hi, tangents, cap)
            c = np.zeros(prob.ncol)
            c[k] = sign  # min u(k), then min −u(k)
            status, _, _, lam, mu = _solve_lp(lp, c)
            if status != "optimal" or lam is None or mu is None:
                continue
            val, _ = dual_bound(LP(c, lp.A, lp.b, lp.E, lp.f, lp.lo, lp.hi), lam, mu)
            if sign > 0:
                lo[k] = min(max(lo[k], val), hi[k])
            else:
                hi[k] = max(min(hi[k], -val), lo[k])
    return lo, hi


@dataclass
class BranchAndBound:
    """The trail of :func:`lower_bound`'s branch and bound.

    Attributes
    ----------
    bounds
        The global lower bound after each node (monotone non-decreasing).
    nodes
        Nodes solved.
    upper
        The best exact IAE seen (the caller's upper bound, improved by the nodes' inputs).
    u_best
        Inputs of ``upper`` (None if no node improved the caller's).
    """

    bounds: list[float] = field(default_factory=list)
    nodes: int = 0
    upper: float = math.inf
    u_best: Array | None = None


def branch_and_bound(
    prob: Problem,
    lo: Array,
    hi: Array,
    tangents: list[list[float]],
    upper: float,
    *,
    gap: float = 0.01,
    max_nodes: int = 200,
    rounds: int = MAX_CUT_ROUNDS,
) -> BranchAndBound:
    """Best-first spatial branch and bound (module docstring) until
    ``upper − bound ≤ gap · bound +`` :data:`ATOL` or ``max_nodes`` nodes (a linear
    model, with nothing to branch on, stops at the root); ``rounds`` rounds of cuts
    per node (the cut pool ``tangents`` is shared)."""
    trail = BranchAndBound(upper=upper)
    root = relax(prob, lo, hi, tangents, cap=upper, rounds=rounds)
    trail.nodes = 1
    if prob.p == 1:  # linear: the LP is the problem itself, nothing to branch on
        trail.bounds.append(min(root.bound, upper))
        return trail
    heap: list[tuple[float, int, Array, Array, Relaxation]] = []
    count = 0
    if root.bound < upper:
        heapq.heappush(heap, (root.bound, count, lo, hi, root))
    trail.bounds.append(min(root.bound, upper))
    while heap and trail.nodes < max_nodes:
        bound, _, nlo, nhi, rel = heap[0]
        if trail.upper - bound <= gap * max(bound, 0.0) + ATOL:
            break
        heapq.heappop(heap)
        k = int(np.argmax((rel.v - rel.u**2) * np.maximum(rel.price, 1e-12)))
        width = nhi[k] - nlo[k]
        split = float(np.clip(rel.u[k], nlo[k] + 0.1 * width, nhi[k] - 0.1 * width))
        for clo, chi in ((nlo, _with(nhi, k, split)), (_with(nlo, k, split), nhi)):
            child = relax(prob, clo, chi, tangents, cap=trail.upper, rounds=rounds)
            trail.nodes += 1
            val = prob.iae(child.u) if math.isfinite(child.bound) else math.inf
            if val < trail.upper:
                trail.upper, trail.u_best = val, child.u.copy()
            cb = max(child.bound, bound)  # a child's box lies inside its parent's
            if cb < trail.upper:
                count += 1
                heapq.heappush(heap, (cb, count, clo, chi, child))
        heap = [h for h in heap if h[0] < trail.upper]
        heapq.heapify(heap)
        trail.bounds.append(min(heap[0][0], trail.upper) if heap else trail.upper)
    return trail


def _with(x: Array, k: int, value: float) -> Array:
    y = x.copy()
    y[k] = value
    return y
