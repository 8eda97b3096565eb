"""Batched predictors, receding-horizon cost, x → u rule, GPC and NLGPC (members last axis).

Each class mirrors its single counterpart and is built from it:
:class:`BatchCarima` ↔ :class:`~nlgpc.prediction.CarimaPredictor`,
:class:`BatchParallel` ↔ :class:`~nlgpc.prediction.ParallelModelPredictor`,
:func:`solve_cost` ↔ :class:`~nlgpc.controllers.base.RecedingHorizonCost`,
:class:`BatchInverter` ↔ :class:`~nlgpc.controllers.inversion.Inverter`,
:class:`BatchNLGPC` ↔ :class:`~nlgpc.controllers.NLGPC`, :class:`BatchGPC` ↔ :class:`GPC`.
The model changes every sample and differs between members, so the predictor
matrices are rebuilt each sample for all members at once (short loops over the
horizon, each a vector operation over the S members).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.signal import lfilter, lfilter_zi

from nlgpc.controllers.base import RecedingHorizonCost, Tuning
from nlgpc.controllers.gpc import GPC
from nlgpc.controllers.inversion import Inverter
from nlgpc.controllers.nlgpc import NLGPC
from nlgpc.prediction import future_input_map
from nlgpc.structure import ModelStructure

Array = NDArray[np.float64]
FALLBACK_KINDS = ("no_root", "newton", "no_branch")  # codes 1, 2, 3 (0: none)
TROUBLE = (
    "numerical trouble in the controller: non-finite predictions in the cost",
    "the controller returned a non-finite input",
    "numerical trouble in the controller: non-finite predictions",
)  # the single loop's words for codes 1, 2, 3


def trouble_code(bad_cost: NDArray[np.bool_], u: Array, yhat: Array) -> NDArray[np.int8]:
    """Per member: 0, or why it stops (1 cost, 2 input, 3 predictions), first reason first."""
    code = np.zeros(u.shape, dtype=np.int8)
    code[~np.isfinite(yhat).all(axis=0)] = 3
    code[~np.isfinite(u)] = 2
    code[bad_cost] = 1
    return code


# ------------------------------------------------------------- polynomials
def series(num: Array, den: Array, k: int) -> Array:
    """First k power-series coefficients of num/den per member: ``(k, S)``.

    ``num`` is ``(m, S)`` or ``(m, 1)``; ``den`` ``(nd, S)``, monic.
    """
    S = den.shape[1]
    out = np.zeros((k, S))
    for j in range(k):
        m = min(j, den.shape[0] - 1)
        acc = num[j] * np.ones(S) if j < num.shape[0] else np.zeros(S)
        for ll in range(1, m + 1):
            acc = acc - den[ll] * out[j - ll]
        out[j] = acc
    return out


def conv(a: Array, b: Array) -> Array:
    """Full convolution per member of ``(na, S)`` and ``(nb, S)``."""
    na, nb = a.shape[0], b.shape[0]
    out = np.zeros((na + nb - 1, np.broadcast_shapes(a.shape[1:], b.shape[1:])[0]))
    for i in range(na):
        out[i : i + nb] += a[i] * b
    return out


def divide_rem(num: Array, den: Array, k: int) -> Array:
    """Remainder R of ``num = Q·den + q^-k R`` per member (:func:`nlgpc.polynomial.divide`)."""
    q = series(num, den, k)
    S = den.shape[1]
    width = max(num.shape[0], den.shape[0] + k)
    rem = np.zeros((width, S))
    rem[: num.shape[0]] = num
    if k > 0:
        prod = conv(q, den)
        rem[: prod.shape[0]] -= prod
    r_len = max(num.shape[0] - k, den.shape[0] - 1, 1)
    return rem[k : k + r_len]


def delta_a(A: Array) -> Array:
    """``D = ΔA`` per member: ``(nA + 2, S)``."""
    D = np.zeros((A.shape[0] + 1, A.shape[1]))
    D[:-1] = A
    D[1:] -= A
    return D


def toeplitz(h: Array, N2: int, d: int) -> Array:
    """:func:`nlgpc.prediction.toeplitz_response` per member: ``(N2, N2 − d, S)``."""
    G = np.zeros((N2, N2 - d, h.shape[1]))
    for i in range(d + 1, N2 + 1):
        k = i - d
        G[i - 1, :k] = h[:k][::-1]
    return G


def matvec(M: Array, v: Array) -> Array:
    """``M @ v`` per member: ``(r, c, S)`` times ``(c, S)`` → ``(r, S)``."""
    out = M[:, 0] * v[0]
    for j in range(1, M.shape[1]):
        out = out + M[:, j] * v[j]
    return out


def left_matmul(G: Array, M: Array) -> Array:
    """``G_s @ M`` per member: ``(r, m, S)`` times a constant ``(m, c)`` → ``(r, c, S)``.

    Summed in ascending m, skipping zeros of M, so that a member's numbers do not
    depend on how many members there are (einsum's inner loops do).
    """
    out = np.zeros((G.shape[0], M.shape[1], G.shape[2]))
    for c in range(M.shape[1]):
        for m in np.flatnonzero(M[:, c]):
            out[:, c] += M[m, c] * G[:, m]
    return out


def right_matmul(M: Array, G: Array) -> Array:
    """``M @ G_s`` per member: a constant ``(r, m)`` times ``(m, …, S)`` → ``(r, …, S)``."""
    out = np.zeros((M.shape[0], *G.shape[1:]))
    for i in range(M.shape[0]):
        for m in np.flatnonzero(M[i]):
            out[i] += M[i, m] * G[m]
    return out


def horner(c: Array, u: Array) -> Array:
    """``Σ c_j u^j`` per member (ascending ``c`` of shape ``(n+1, S)``), as ``_horner``."""
    acc = np.zeros_like(u)
    for j in range(c.shape[0] - 1, -1, -1):
        acc = acc * u + c[j]
    return acc


def companion_roots(c: Array) -> Array:
    """Roots of each member's polynomial ``c`` ``(n+1, S)`` (``c[n] != 0``), ``(S, n)``.

    ``numpy.polynomial.polynomial.polyroots`` for a stack: the same companion
    matrices, eigenvalues of each, sorted the same way.
    """
    n = c.shape[0] - 1
    S = c.shape[1]
    if n == 1:
        return (-c[0] / c[1])[:, None].astype(complex)
    mat = np.zeros((S, n, n))
    mat[:, np.arange(1, n), np.arange(n - 1)] = 1.0
    mat[:, :, -1] -= (c[:-1] / c[-1]).T
    ok = np.isfinite(mat).all(axis=(1, 2))
    r = np.full((S, n), np.nan, dtype=complex)  # a member with non-finite numbers: NaN roots
    if ok.any():
        ev = np.linalg.eigvals(mat[ok])
        ev.sort(axis=1)
        r[ok] = ev
    return r


def polish(p: Array, u: Array, a: Array, b: Array, steps: int = 8) -> Array:
    """``_polish`` per member: Newton steps on ``p`` kept in [a, b], each taken only when it
    reduces ``|p(u)|``."""
    dp = p[1:] * np.arange(1, p.shape[0])[:, None]
    fu = np.abs(horner(p, u))
    live = np.ones(u.shape, dtype=bool)
    for _ in range(steps):
        live &= fu != 0.0
        du = horner(dp, u)
        live &= (du != 0.0) & np.isfinite(du)
        if not live.any():
            break
        v = np.minimum(np.maximum(u - horner(p, u) / du, a), b)
        fv = np.abs(horner(p, v))
        live &= fv < fu
        u = np.where(live, v, u)
        fu = np.where(live, fv, fu)
    return u


# -------------------------------------------------------------- predictors
class BatchCarima:
    """:class:`~nlgpc.prediction.CarimaPredictor` for S members (any stable monic T)."""

    def __init__(self, N2: int, d: int, T: ArrayLike = (1.0,), memory: int | None = None) -> None:
        self.N2, self.d = N2, d
        self.T = np.asarray(T, dtype=float)
        self.plain = self.T.size == 1
        self.memory = memory
        if not self.plain:
            self._zi = lfilter_zi([1.0], self.T)

    def set_model(self, A: Array, B: Array) -> None:
        """E_i, F_i (eq. 13), the step response and Γ_i for every member's ``(A, B)``."""
        N2, d, T = self.N2, self.d, self.T
        S = A.shape[1]
        D = delta_a(A)
        nF = max(T.size - 1, D.shape[0] - 1)
        F = np.zeros((nF + 1, S))
        F[: T.size] = T[:, None]
        E = np.zeros((N2, S))
        Fm = np.zeros((N2, nF, S))
        nD = D.shape[0]
        for i in range(1, N2 + 1):
            e = F[0].copy()
            E[i - 1] = e
            F[:nD] -= e * D
            F[:-1] = F[1:]
            F[-1] = 0.0
            Fm[i - 1] = F[:nF]
        self.E, self.Fm = E, Fm
        self.s = series(B, D, max(N2 - d, 1))
        self.G = toeplitz(self.s, N2, d)
        Tb = None if self.plain else np.repeat(T[:, None], S, axis=1)
        gam = []
        for i in range(1, N2 + 1):
            EB = conv(E[:i], B)
            k = i - d
            if k <= 0:
                g = np.concatenate([np.zeros((-k, S)), EB])
            elif Tb is None:
                g = EB[k:]  # T = 1: the tail of E_i B beyond its first k coefficients
            else:
                g = divide_rem(EB, Tb, k)  # Clarke's E_i B = G_i T + q^-k Γ_i
            gam.append(g)
        Gm = np.zeros((N2, max(1, max(g.shape[0] for g in gam)), S))
        for i, g in enumerate(gam):
            Gm[i, : g.shape[0]] = g
        self.Gm = Gm

    def _window(self, need: int, available: int) -> int:
        if self.plain:
            return need
        return available if self.memory is None else min(available, max(self.memory, need))

    def y_window(self, available: int) -> int:
        """Samples of y (ending at y(t)) :meth:`free_response` takes, of ``available``."""
        return self._window(self.Fm.shape[1], available)

    def dv_window(self, available: int) -> int:
        """Samples of Δv (ending at Δv(t−1)) :meth:`free_response` takes, of ``available``."""
        return self._window(self.Gm.shape[1], available)

    def _filter(self, seg: Array) -> Array:
        """1/T along time, each member's signal constant at its ``seg[0]`` before the window."""
        return lfilter([1.0], self.T, seg, axis=0, zi=self._zi[:, None] * seg[0][None, :])[0]

    def free_response(self, y_past: Array, dv_past: Array) -> Array:
        """``Γ_i Δv^f(t−1…) + F_i y^f(t…)`` per member: ``(N2, S)``; windows oldest first."""
        if not self.plain:
            y_past = self._filter(y_past)
            dv_past = self._filter(dv_past)
        nf, ng = self.Fm.shape[1], self.Gm.shape[1]
        return matvec(self.Fm, y_past[::-1][:nf]) + matvec(self.Gm, dv_past[::-1][:ng])


class BatchParallel:
    """:class:`~nlgpc.prediction.ParallelModelPredictor` (eq. 23) for S members."""

    def __init__(self, N2: int, d: int, T: Array, y0: float) -> None:
        self.N2, self.d = N2, d
        self.T = np.asarray(T, dtype=float)
        self.y0 = float(y0)
        self.started = False

    def set_model(self, A: Array) -> None:
        """F_i (eq. 13), H_i (eq. 21) and the impulse response of 1/A for every member."""
        N2, d, T = self.N2, self.d, self.T
        S = A.shape[1]
        self.A = A
        D = delta_a(A)
        nF = max(T.size - 1, D.shape[0] - 1)
        Tc = T[:, None]
        self.Fm = np.zeros((N2, nF, S))
        for i in range(1, N2 + 1):
            F = divide_rem(Tc, D, i)
            self.Fm[i - 1, : F.shape[0]] = F
        nH = max(A.shape[0] - 1, 1)
        self.Hm = np.zeros((N2, nH, S))
        one = np.ones((1, 1))
        for i in range(d + 1, N2 + 1):
            H = divide_rem(one, A, i - d)[:nH]
            self.Hm[i - 1, : H.shape[0]] = H
        self.g = series(one, A, max(N2 - d, 1))
        self.G = toeplitz(self.g, N2, d)

    def start(self, x0: Array) -> None:
        """Every member's model at rest with input ``x0`` (``(S,)``), as the single ``start``."""
        A, T = self.A, self.T
        depth = max(self.Hm.shape[1], self.d + 1, A.shape[0]) + 1
        a1 = A.sum(axis=0)
        with np.errstate(all="ignore"):
            xbar0 = np.where(a1 != 0, x0 / np.where(a1 != 0, a1, 1.0), 0.0)
        self.xbar = np.repeat(xbar0[None], depth, axis=0)
        c_rest = (self.y0 - xbar0) / float(T.sum())
        self.c = np.repeat(c_rest[None], max(self.Fm.shape[1], T.size), axis=0)
        self.started = True

    def observe(self, x_prev: Array, y_now: Array) -> None:
        """Advance every member to time t with the realised x(t−1) and measured y(t)."""
        A, T = self.A, self.T
        nA = A.shape[0] - 1
        xb = self.xbar
        new = x_prev - _dot(A[1:], xb[:nA]) if nA else x_prev.copy()
        xb[1:] = xb[:-1].copy()
        xb[0] = new
        ym = xb[self.d]
        c = self.c
        nT = T.size - 1
        c_new = (y_now - ym) - (_dot(T[1:, None], c[:nT]) if nT else 0.0)
        c[1:] = c[:-1].copy()
        c[0] = c_new

    def free_response(self) -> Array:
        """``H_i x̄(t−1) + F_i c(t)`` per member (rows i <= d: the model's past x̄)."""
        nH, nF = self.Hm.shape[1], self.Fm.shape[1]
        f = matvec(self.Hm, self.xbar[:nH]) + matvec(self.Fm, self.c[:nF])
        for i in range(1, min(self.d, self.N2) + 1):
            f[i - 1] = self.xbar[self.d - i] + _dot(self.Fm[i - 1], self.c[:nF])
        return f


def _dot(a: Array, b: Array) -> Array:
    acc = a[0] * b[0]
    for j in range(1, a.shape[0]):
        acc = acc + a[j] * b[j]
    return acc


# -------------------------------------------------------------------- cost
@dataclass
class Cost:
    """The receding-horizon cost of one tuning, with an optional per-member λ."""

    tuning: Tuning
    lam: Array | float

    def __post_init__(self) -> None:
        self.single = RecedingHorizonCost(self.tuning)

    @property
    def y_window(self) -> int:
        return self.single.y_window

    def solve(self, G: Array, f: Array, y_past: Array, w: Array) -> tuple[Array, Array]:
        """Decisions ``(Nu, S)`` and a per-member flag of non-finite predictions."""
        c, tn = self.single, self.tuning
        rows = c.rows
        if c.P.size > 1:
            Pm = c.Pm
            Gs = right_matmul(Pm, G)[rows]
            past = np.zeros_like(f)
            P = c.P
            for i in range(1, min(tn.N2, P.size - 1) + 1):
                for k in range(i, P.size):
                    past[i - 1] = past[i - 1] + P[k] * y_past[-1 - (k - i)]
            fs = (right_matmul(Pm, f) + past)[rows]
        else:
            Gs, fs = G[rows], f[rows]
        r = c.P1 * w[:, None] - fs
        bad = ~(np.isfinite(Gs).all(axis=(0, 1)) & np.isfinite(r).all(axis=0))
        Nu = Gs.shape[1]
        if Nu == 1:
            g = Gs[:, 0]
            den = _dot(g, g) + self.lam
            with np.errstate(all="ignore"):
                z = np.where(den > 0, _dot(g, r) / np.where(den > 0, den, 1.0), 0.0)
            return z[None], bad
        S = f.shape[1]
        lam = np.broadcast_to(np.asarray(self.lam, dtype=float), (S,))
        M = np.zeros((Nu, Nu, S))  # GsᵀGs + λI, summed over the rows in ascending order
        rhs = np.zeros((Nu, S))
        for row in range(Gs.shape[0]):
            g = Gs[row]
            M += g[:, None] * g[None, :]
            rhs += g * r[row]
        M[np.arange(Nu), np.arange(Nu)] += lam
        Mt, bt = np.moveaxis(M, 2, 0), rhs.T
        z = np.zeros((S, Nu))
        ok = ~bad
        try:
            z[ok] = np.linalg.solve(Mt[ok], bt[ok][..., None])[..., 0]
        except np.linalg.LinAlgError:
            for i in np.flatnonzero(ok):
                z[i] = np.linalg.lstsq(Mt[i], bt[i], rcond=None)[0]
        return z.T, bad


def setpoints(w: Array, t: int, tuning: Tuning) -> Array:
    """w(t+N1) … w(t+N2), held past the schedule's end, or w(t) repeated (A17)."""
    idx = np.arange(t + tuning.N1, t + tuning.N2 + 1)
    if not tuning.preview:
        idx[:] = t
    return w[np.minimum(idx, w.size - 1)]


# ---------------------------------------------------------------- x → u
class BatchInverter:
    """The x → u rules of :class:`~nlgpc.controllers.inversion.Inverter` (A14), per member.

    ``gain_sign`` in closed form for n <= 2 and with companion-matrix eigenvalues for
    n >= 3; ``newton`` and ``nearest`` vectorised, falling back to ``gain_sign`` as the
    single rule does. A member none of these covers (no admissible interval, a
    vanishing leading coefficient, a root hidden by round-off) is solved by the single
    :class:`~nlgpc.controllers.inversion.Inverter`, so every rule exists once.
    """

    def __init__(self, inverter: Inverter, n: int) -> None:
        self.single = inverter
        self.lo, self.hi, self.sign = inverter.lo, inverter.hi, inverter.sign
        self.rule = inverter.rule
        self.n = n
        self.n_scalar = 0  # member-steps the single Inverter solved (for the tests and bench)

    def solve(
        self, c: Array, x: Array, u_prev: Array, active: NDArray[np.bool_]
    ) -> tuple[Array, Array, NDArray[np.bool_], NDArray[np.int8]]:
        """``(u, realised x, clipped, fallback code)`` per member (code 0: none)."""
        S = x.shape[0]
        u = np.zeros(S)
        xr = np.zeros(S)
        clipped = np.zeros(S, dtype=bool)
        code = np.zeros(S, dtype=np.int8)
        if self.rule == "gain_sign":
            scalar = self._vector(c, x, u, xr, clipped, active, u_prev)
        else:
            finite = active & np.isfinite(c).all(axis=0) & np.isfinite(x)
            with np.errstate(all="ignore"):
                if self.rule == "newton":
                    found, uu = self._newton(c, x, u_prev, finite)
                    unsure = np.zeros_like(found)
                    kind = FALLBACK_KINDS.index("newton") + 1
                else:
                    unsure = finite & (c[-1] == 0.0)  # trimmed by the single rule: its own
                    found, uu = self._nearest(c, x, u_prev, finite & ~unsure)
                    kind = FALLBACK_KINDS.index("no_root") + 1
                u[found] = uu[found]
                xr[found] = horner(c, uu)[found]
            rest = finite & ~found & ~unsure
            scalar = self._vector(c, x, u, xr, clipped, rest, u_prev)
            code[rest & ~scalar] = kind
            scalar |= unsure
        u[active & ~(np.isfinite(c).all(axis=0) & np.isfinite(x))] = np.nan
        self.n_scalar += int(scalar.sum())
        for i in np.flatnonzero(scalar):
            try:
                res = self.single.solve(c[:, i].copy(), float(x[i]), float(u_prev[i]))
            except (np.linalg.LinAlgError, ZeroDivisionError, ValueError):
                u[i] = np.nan  # the single loop stops such a run too; so does the batch
                continue
            u[i], xr[i], clipped[i] = res.u, res.x, res.clipped
            code[i] = FALLBACK_KINDS.index(res.fallback) + 1 if res.fallback else 0
        return u, xr, clipped, code

    def _newton(
        self, c: Array, x: Array, u_prev: Array, live: NDArray[np.bool_]
    ) -> tuple[NDArray[np.bool_], Array]:
        """``Inverter._newton`` (eq. 55–57) per member: ``(found, u)``."""
        inv = self.single
        dc = c[1:] * np.arange(1, c.shape[0])[:, None]
        u = u_prev.copy()
        live = live.copy()
        found = np.zeros(u.shape, dtype=bool)
        cap = 1e6 * (1 + abs(self.hi) + abs(self.lo))
        for _ in range(inv.maxiter):
            if not live.any():
                break
            phi = horner(c, u) - x
            conv = live & (np.abs(phi) <= inv.tol * (1.0 + np.abs(x)))
            ok = (self.lo <= u) & (u <= self.hi) & (self.sign * horner(dc, u) > 0)
            found |= conv & ok
            live &= ~conv
            dphi = horner(dc, u)
            live &= (dphi != 0) & np.isfinite(dphi)
            u = np.where(live, u - phi / dphi, u)
            live &= np.isfinite(u) & (np.abs(u) <= cap)
        return found, u

    def _nearest(
        self, c: Array, x: Array, u_prev: Array, live: NDArray[np.bool_]
    ) -> tuple[NDArray[np.bool_], Array]:
        """``Inverter._nearest`` per member: the real root in bounds closest to u(t−1)."""
        lo, hi = self.lo, self.hi
        p = c.copy()
        p[0] = p[0] - x
        ok = live  # the caller keeps out a vanishing leading coefficient (p[-1] = c[-1])
        u = np.zeros(x.shape)
        found = np.zeros(x.shape, dtype=bool)
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            return found, u
        pp = p[:, idx]
        r = companion_roots(pp)  # (m, n)
        rr = r.real
        real = (np.abs(r.imag) <= 1e-9 * (1 + np.abs(rr))) & (rr >= lo) & (rr <= hi)
        dc = c[1:, idx] * np.arange(1, c.shape[0])[:, None]
        slope = np.zeros_like(rr)
        for i in range(dc.shape[0] - 1, -1, -1):  # polyval at every root
            slope = dc[i][:, None] + slope * rr
        right = self.sign * slope > 0
        key = np.where(real, np.abs(rr - u_prev[idx][:, None]) - 1e-12 * right, np.inf)
        has = real.any(axis=1)
        pick = rr[np.arange(idx.size), np.argmin(key, axis=1)]
        m = np.full(idx.size, lo)
        pol = polish(pp, np.where(has, pick, 0.0), m, np.full(idx.size, hi))
        u[idx] = pol
        found[idx] = has
        return found, u

    def _vector(
        self,
        c: Array,
        x: Array,
        u: Array,
        xr: Array,
        clipped: NDArray[np.bool_],
        active: NDArray[np.bool_],
        u_prev: Array,
    ) -> NDArray[np.bool_]:
        """Fill the members the closed form covers; return the mask of the others."""
        if self.n > 2:
            return self._vector_high(c, x, u, xr, clipped, active, u_prev)
        lo, hi, sign = self.lo, self.hi, self.sign
        with np.errstate(all="ignore"):
            c1 = c[1]
            if self.n == 1:
                ok = sign * c1 > 0
                a = np.full_like(x, lo)
                b = np.full_like(x, hi)
            else:
                c2 = c[2]
                v = -c1 / (2.0 * c2)
                right = sign * c2 > 0
                a = np.where(right, np.maximum(lo, v), lo)
                b = np.where(right, hi, np.minimum(hi, v))
                ok = (c2 != 0.0) & (b > a)
            ok &= active & np.isfinite(c).all(axis=0) & np.isfinite(x)
            xa, xb = horner(c, a), horner(c, b)
            x_lo, x_hi = np.minimum(xa, xb), np.maximum(xa, xb)
            clip = ~((x_lo <= x) & (x <= x_hi))
            xc = np.minimum(np.maximum(x, x_lo), x_hi)
            at_a = xc == xa
            at_b = ~at_a & (xc == xb)
            p0 = c[0] - xc
            if self.n == 1:
                root = np.minimum(np.maximum(-p0 / c1, a), b)
            else:
                root = self._quadratic_root(p0, c1, c2, a, b)
            uu = np.where(at_a, a, np.where(at_b, b, root))
            xx = horner(c, uu)
        u[ok], xr[ok], clipped[ok] = uu[ok], xx[ok], clip[ok]
        finite = np.isfinite(c).all(axis=0) & np.isfinite(x)
        u[active & ~finite] = np.nan  # the loop stops these members
        return active & finite & ~ok

    def _vector_high(
        self,
        c: Array,
        x: Array,
        u: Array,
        xr: Array,
        clipped: NDArray[np.bool_],
        active: NDArray[np.bool_],
        u_prev: Array,
    ) -> NDArray[np.bool_]:
        """n >= 3: ``Inverter.admissible_interval`` and ``_root_on`` with batched
        companion-matrix eigenvalues (the matrices and the root filters of ``polyroots``)."""
        lo, hi, sign, n = self.lo, self.hi, self.sign, self.n
        S = x.shape[0]
        finite = active & np.isfinite(c).all(axis=0) & np.isfinite(x)
        ok = finite & (c[-1] != 0.0)  # a vanishing leading coefficient: the single rule
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            return finite
        with np.errstate(all="ignore"):
            cc, xx, up = c[:, idx], x[idx], u_prev[idx]
            m = idx.size
            dc = cc[1:] * np.arange(1, n + 1)[:, None]  # polyder
            r = companion_roots(dc)  # (m, n − 1), sorted as polyroots sorts
            real = r.real
            keep = (np.abs(r.imag) <= 1e-12 * (1 + np.abs(real))) & (real > lo) & (real < hi)
            cuts = np.concatenate(
                [np.full((m, 1), lo), np.full((m, 1), hi), np.where(keep, real, np.nan)], axis=1
            )
            cuts.sort(axis=1)  # NaN last
            best_a = np.full(m, np.nan)
            best_b = np.full(m, np.nan)
            best_d = np.full(m, np.inf)
            open_a = np.full(m, np.nan)
            open_b = np.full(m, np.nan)

            def close(mask: NDArray[np.bool_]) -> None:
                a, b = open_a[mask], open_b[mask]
                inside = (a <= up[mask]) & (up[mask] <= b)
                dist = np.where(inside, 0.0, np.minimum(np.abs(up[mask] - a), np.abs(up[mask] - b)))
                better = dist < best_d[mask]
                sel = np.flatnonzero(mask)[better]
                best_a[sel], best_b[sel], best_d[sel] = a[better], b[better], dist[better]

            for j in range(cuts.shape[1] - 1):
                a, b = cuts[:, j], cuts[:, j + 1]
                mid = 0.5 * (a + b)
                slope = dc[-1] + mid * 0
                for i in range(dc.shape[0] - 2, -1, -1):  # polyval
                    slope = dc[i] + slope * mid
                take = (b > a) & (sign * slope > 0)
                has_open = np.isfinite(open_a)
                merge = take & has_open & (open_b == a)
                new = take & ~merge
                open_b[merge] = b[merge]
                close(new & has_open)
                open_a[new], open_b[new] = a[new], b[new]
            close(np.isfinite(open_a))
            found = np.isfinite(best_a)
            a, b = best_a, best_b
            xa, xb = horner(cc, a), horner(cc, b)
            x_lo, x_hi = np.minimum(xa, xb), np.maximum(xa, xb)
            clip = ~((x_lo <= xx) & (xx <= x_hi))
            xc = np.minimum(np.maximum(xx, x_lo), x_hi)
            at_a = xc == xa
            at_b = ~at_a & (xc == xb)
            p = cc.copy()
            p[0] = p[0] - np.where(found, xc, 0.0)  # members without an interval: any finite
            rp = companion_roots(p)  # (m, n)
            tol = 1e-9 * (1.0 + (b - a))
            rr = rp.real
            ins = (np.abs(rp.imag) <= 1e-9 * (1 + np.abs(rr))) & (rr >= (a - tol)[:, None])
            ins &= rr <= (b + tol)[:, None]
            dist = np.where(ins, np.abs(rr - (0.5 * (a + b))[:, None]), np.inf)
            pick = np.argmin(dist, axis=1)
            has_root = ins.any(axis=1)
            root = np.minimum(np.maximum(rr[np.arange(m), pick], a), b)
            root = polish(p, root, a, b)
            uu = np.where(at_a, a, np.where(at_b, b, root))
            ready = found & (at_a | at_b | has_root) & np.isfinite(uu)
            xv = horner(cc, uu)
        # the rare rest: no admissible interval (the single rule's no_branch), or round-off
        # hid the root (the single rule's bisection)
        sel = idx[ready]
        u[sel], xr[sel], clipped[sel] = uu[ready], xv[ready], clip[ready]
        bis = found & ~ready
        for jj in np.flatnonzero(bis):
            i = idx[jj]
            ui = Inverter._root_on(cc[:, jj].copy(), float(xc[jj]), float(a[jj]), float(b[jj]))
            u[i], xr[i], clipped[i] = (
                ui,
                float(horner(cc[:, jj : jj + 1], np.array([ui]))[0]),
                clip[jj],
            )
        done = np.zeros(S, dtype=bool)
        done[sel] = True
        done[idx[bis]] = True
        return finite & ~done

    @staticmethod
    def _quadratic_root(p0: Array, p1: Array, p2: Array, a: Array, b: Array) -> Array:
        """``Inverter._root_on`` for a quadratic: the root on [a, b], then Newton polish."""
        disc = np.maximum(p1 * p1 - 4.0 * p2 * p0, 0.0)
        q = -0.5 * (p1 + np.copysign(np.sqrt(disc), p1))
        r1 = q / p2
        r2 = p0 / q
        mid = 0.5 * (a + b)
        out1 = ~((a - 1e-9 <= r1) & (r1 <= b + 1e-9))
        out2 = ~((a - 1e-9 <= r2) & (r2 <= b + 1e-9))
        d1, d2 = np.abs(r1 - mid), np.abs(r2 - mid)
        take2 = (q != 0.0) & ((out1 & ~out2) | ((out1 == out2) & (d2 < d1)))
        r = np.where(take2, r2, r1)
        u = np.minimum(np.maximum(r, a), b)
        # _polish: Newton steps kept in [a, b], each accepted only if it reduces |p(u)|
        dp1 = 2.0 * p2
        fu = np.abs((p2 * u + p1) * u + p0)
        live = np.ones(u.shape, dtype=bool)
        for _ in range(8):
            live &= fu != 0.0
            du = dp1 * u + p1
            live &= (du != 0.0) & np.isfinite(du)
            if not live.any():
                break
            pu = (p2 * u + p1) * u + p0
            v = np.minimum(np.maximum(u - pu / du, a), b)
            fv = np.abs((p2 * v + p1) * v + p0)
            live &= fv < fu
            u = np.where(live, v, u)
            fu = np.where(live, fv, fu)
        return u


# -------------------------------------------------------------- structure
def split(s: ModelStructure, theta: Array) -> tuple[Array, list[Array], Array | None]:
    """θ ``(n_params, S)`` → ``A (nA+1, S)``, ``[B_j (deg+1, S)]``, ``B_bl`` or None."""
    S = theta.shape[1]
    A = np.empty((s.nA + 1, S))
    A[0] = 1.0
    A[1:] = theta[: s.nA]
    pos, Bs = s.nA, []
    for deg in s.nB:
        Bs.append(theta[pos : pos + deg + 1])
        pos += deg + 1
    Bbl = None if s.nBbl is None else theta[pos : pos + s.nBbl + 1]
    return A, Bs, Bbl


def pseudo_input_window(
    s: ModelStructure, B: list[Array], Bbl: Array | None, y: Array, u: Array, k0: int, k1: int
) -> Array:
    """x at buffer indices ``k0 … k1−1`` per member (eq. 8): ``(k1 − k0, S)``."""
    n = k1 - k0
    x = np.zeros((n, u.shape[1]))
    for j, Bj in enumerate(B, start=1):
        m = Bj.shape[0]
        seg = u[k0 - m + 1 : k1]
        if j > 1:
            seg = seg**j
        for ll in range(m):  # x(k) += b_l u^j(k − l)
            x += Bj[ll] * seg[m - 1 - ll : m - 1 - ll + n]
    if Bbl is not None:
        m = Bbl.shape[0]
        p = u[k0 - m + 1 : k1] * y[k0 - m + 1 - s.lag : k1 - s.lag]
        for ll in range(m):
            x += Bbl[ll] * p[m - 1 - ll : m - 1 - ll + n]
    return x


def input_polynomial(
    s: ModelStructure, B: list[Array], Bbl: Array | None, y: Array, u: Array, k: int
) -> Array:
    """``[c0 … cn]`` of x(t) as a polynomial in u(t), per member (eq. 54): ``(n+1, S)``."""
    S = u.shape[1]
    c = np.zeros((s.n + 1, S))
    for j, Bj in enumerate(B, start=1):
        c[j] = Bj[0]
        m = Bj.shape[0]
        for ll in range(1, m):
            c[0] += Bj[ll] * (u[k - ll] if j == 1 else u[k - ll] ** j)
    if Bbl is not None:
        ky = k - s.lag
        c[1] += Bbl[0] * y[ky]
        for ll in range(1, Bbl.shape[0]):
            c[0] += Bbl[ll] * (u[k - ll] * y[ky - ll])
    return c


# ------------------------------------------------------------ controllers
@dataclass
class Step:
    """What one batched controller step did, per member (arrays ``(S,)`` unless noted)."""

    u: Array  # input, controller units
    x: Array  # realised pseudo-input (GPC: u)
    yhat: Array  # (N2 − N1 + 1, S) predictions
    clipped: NDArray[np.bool_]
    fallback: NDArray[np.int8]  # 0 none, else 1 + FALLBACK_KINDS.index(kind)
    trouble: NDArray[np.int8]  # the member stops: TROUBLE[code − 1] says why (0: fine)


class BatchNLGPC:
    """S copies of an :class:`~nlgpc.controllers.NLGPC` (either predictor form)."""

    def __init__(self, ctl: NLGPC, S: int, y0: float, lam: Array | None = None) -> None:
        tn = ctl.tuning
        self.s, self.tn = ctl.structure, tn
        self.cost = Cost(tn, tn.lam if lam is None else lam)
        self.inv = BatchInverter(ctl.inverter, ctl.structure.n)
        self.S_map = future_input_map(tn.N2, ctl.structure.d, tn.Nu, ctl.future_x)
        self.parallel = ctl.predictor_form == "parallel"
        if self.parallel:
            self.par = BatchParallel(tn.N2, ctl.structure.d, np.asarray(tn.T), y0)
        else:
            self.fm = BatchCarima(tn.N2, ctl.structure.d, tn.T, ctl.memory)
        self.one = np.ones((1, S))

    def _forced(self, G: Array) -> Array:
        """``G · S`` (x held or zeroed beyond Nu, A4) per member: ``(N2, Nu, S)``."""
        return left_matmul(G, self.S_map)

    def step(
        self,
        t: int,
        k: int,
        theta: Array,
        w: Array,
        y: Array,
        u: Array,
        X: Array,
        active: NDArray[np.bool_],
    ) -> Step:
        """u(t) of every active member from θ̂ ``(n_params, S)`` and the buffers ``(len, S)``."""
        s, tn = self.s, self.tn
        A, B, Bbl = split(s, theta)
        if self.parallel:
            par = self.par
            par.set_model(A)
            if not par.started:
                x_rest = pseudo_input_window(s, B, Bbl, y, u, k - 1, k)[0]
                par.start(x_rest)
                X[:k] = x_rest
            par.observe(X[k - 1], y[k])
            G = self._forced(par.G)
            f = par.free_response()
        else:
            p = self.fm
            p.set_model(A, self.one)
            # x is recomputable from index max_lag on (the buffer's pre-history is at rest)
            nx = p.dv_window(k - s.max_lag - 1) + 1
            xw = pseudo_input_window(s, B, Bbl, y, u, k - nx, k)
            ny = p.y_window(k + 1)
            f_dx = p.free_response(y[k - ny + 1 : k + 1], np.diff(xw, axis=0))
            GD = p.G.copy()
            GD[:, :-1] -= p.G[:, 1:]  # G_Δ · Dm: the impulse-response matrix
            G = self._forced(GD)
            f = f_dx - p.G[:, 0] * xw[-1]
        z, bad = self.cost.solve(G, f, y[k - self.cost.y_window + 1 : k + 1], w)
        c = input_polynomial(s, B, Bbl, y, u, k)
        uu, xr, clipped, code = self.inv.solve(c, z[0], u[k - 1], active & ~bad)
        X[k] = xr
        z = z.copy()
        z[0] = xr
        yhat = matvec(G, z) + f
        trouble = trouble_code(bad, uu, yhat)
        return Step(uu, xr, yhat[tn.N1 - 1 : tn.N2], clipped, code, trouble)


class BatchGPC:
    """S copies of a :class:`~nlgpc.controllers.GPC`."""

    def __init__(self, ctl: GPC, S: int, lam: Array | None = None) -> None:
        tn = ctl.tuning
        self.s, self.tn = ctl.structure, tn
        self.lo, self.hi = ctl.lo, ctl.hi
        self.cost = Cost(tn, tn.lam if lam is None else lam)
        self.p = BatchCarima(tn.N2, ctl.structure.d, tn.T, ctl.memory)

    def step(
        self,
        t: int,
        k: int,
        theta: Array,
        w: Array,
        y: Array,
        u: Array,
        X: Array,
        active: NDArray[np.bool_],
    ) -> Step:
        """u(t) = u(t−1) + Δu(t) of every member, clipped to the bounds."""
        tn, p = self.tn, self.p
        A, (B,), _ = split(self.s, theta)
        p.set_model(A, B)
        nd = p.dv_window(k - 1)
        du = np.diff(u[k - nd - 1 : k], axis=0)  # Δu(t−nd) … Δu(t−1)
        ny = p.y_window(k + 1)
        f = p.free_response(y[k - ny + 1 : k + 1], du)
        G = p.G[:, : tn.Nu]
        z, bad = self.cost.solve(G, f, y[k - self.cost.y_window + 1 : k + 1], w)
        u_prev = u[k - 1]
        uu = np.minimum(np.maximum(u_prev + z[0], self.lo), self.hi)
        z = z.copy()
        z[0] = uu - u_prev
        yhat = matvec(G, z) + f
        S = uu.shape[0]
        trouble = trouble_code(bad, uu, yhat)
        X[k] = uu
        zero = np.zeros(S, dtype=bool)
        return Step(uu, uu, yhat[tn.N1 - 1 : tn.N2], zero, np.zeros(S, dtype=np.int8), trouble)
