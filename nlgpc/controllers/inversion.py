"""From the optimal pseudo-input x(t) back to the input u(t) (method §7, eq. 53–57).

Given ``x(t)``, u(t) solves the degree-n polynomial (eq. 54)

    g(u) = c_n u^n + … + c_1 u + c_0 − x(t) = 0,

(``g`` is the inversion residual, not the estimator's regressor φ(t));
``c`` from :meth:`nlgpc.structure.ModelStructure.input_polynomial`. The default
rule (ambiguity A14, ``gain_sign``):

1. admissible set: the inputs in ``[u_min, u_max]`` where dg/du has the sign
   of the known process gain — the monotone interval holding u(t−1), else the
   nearest one;
2. feasible x: the image of that interval; x(t) is clipped into it (counted);
3. u(t) is the unique root on the interval;
4. the realised pseudo-input Σ_j c_j u(t)^j = g(u(t)) + x(t) is returned for the model
   history.

Options: ``nearest`` (any real root in bounds closest to u(t−1), ties to the
right-sign branch) and ``newton`` (the paper-literal iteration, eq. 55–57, from
u(t−1)); both fall back to the default rule, counted, when they find nothing
admissible. If the current model has the wrong gain sign everywhere inside the
bounds there is no admissible interval; then the input in bounds whose x is
closest to the target is used and counted as a fallback (``no_branch``).

Every member of a batch is solved at once: the interval and the root in closed
form for n <= 2, from companion-matrix eigenvalues for n >= 3. A polynomial whose
leading coefficient vanishes is solved as the polynomial of lower degree it is
(:func:`by_degree`).
The two rare cases without a closed form run member by member: the closest-x
input when there is no admissible interval, and Brent's method
(:func:`scipy.optimize.brentq`) when round-off hides the root of a monotone interval.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from numpy.polynomial import polynomial as npoly
from numpy.typing import NDArray

from nlgpc.controllers.roots import companion_roots, polish, real_in
from nlgpc.polynomial import derivative, horner
from nlgpc.validation import check_bounds, check_choice, check_float, check_int

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]
RULES = ("gain_sign", "nearest", "newton")
FALLBACKS = ("no_root", "newton", "no_branch")
"""Why the x → u rule fell back (fallback code ``1 + index``; 0: it did not)."""
NO_ROOT, NEWTON, NO_BRANCH = 1, 2, 3
CLOSED_FORM_N = 2  # up to n = 2 the closed forms handle a vanishing c_n themselves
BRENT_XTOL = 1e-300  # brentq to the float resolution: only the relative part counts ...
BRENT_RTOL = 4 * np.finfo(float).eps  # ... and this is the smallest brentq accepts


class InversionResult(NamedTuple):
    """Outcome of one x → u step, per member (``(S,)`` arrays).

    Attributes
    ----------
    u
        Input to apply (inside the bounds); NaN where the coefficients or the
        target are not finite.
    x
        Realised pseudo-input g(u) + x_target, i.e. ``Σ c_j u^j``.
    clipped
        The target x was outside the feasible interval and was clipped.
    fallback
        0 when the chosen rule succeeded, else ``1 + FALLBACKS.index(reason)``:
        the default rule (or the closest-x input) was used because of
        ``"no_root"`` (nearest), ``"newton"`` or ``"no_branch"``.
    """

    u: Array
    x: Array
    clipped: Mask
    fallback: NDArray[np.int8]


class Inverter:
    """x → u with admissibility and input bounds (method §7), for S members at once.

    Parameters
    ----------
    bounds
        ``(u_min, u_max)`` in the controller's units.
    gain_sign
        Sign (+1 or −1) of the process gain dy/du known a priori.
    rule
        ``"gain_sign"`` (default, A14), ``"nearest"`` or ``"newton"``.
    newton_tol, newton_maxiter
        Convergence tolerance on |g(u)| and iteration cap of the Newton rule.
    """

    def __init__(
        self,
        bounds: tuple[float, float],
        *,
        gain_sign: float = 1.0,
        rule: str = "gain_sign",
        newton_tol: float = 1e-10,
        newton_maxiter: int = 50,
    ) -> None:
        self.lo, self.hi = check_bounds("bounds", bounds)
        if gain_sign not in (1, -1, 1.0, -1.0):
            raise ValueError(f"gain_sign: must be +1 or -1, got {gain_sign!r}")
        self.sign = float(gain_sign)
        self.rule = check_choice("root_rule", rule, RULES)
        self.tol = check_float("newton_tol", newton_tol, low=0.0, low_open=True)
        self.maxiter = check_int("newton_maxiter", newton_maxiter, minimum=1)

    def limits(self, S: int, within: tuple[Array, Array] | None = None) -> tuple[Array, Array]:
        """``(lo, hi)`` per member: the bounds, narrowed to ``within`` (a rate limit)."""
        lo = np.full(S, self.lo)
        hi = np.full(S, self.hi)
        if within is None:
            return lo, hi
        return np.maximum(lo, within[0]), np.minimum(hi, within[1])

    # ---------------------------------------------------------------- rules
    def solve(
        self,
        c: Array,
        x: Array,
        u_prev: Array,
        active: Mask | None = None,
        within: tuple[Array, Array] | None = None,
    ) -> InversionResult:
        """Inputs u for the target pseudo-inputs ``x``; ``c`` ``(n + 1, S)`` ascending.

        ``within``: each member's u must also lie in ``[within[0], within[1]]`` (a
        rate limit, method §6.1); a ``nearest`` or ``newton`` root outside it falls
        back to the default rule. Inactive members are left at 0.
        """
        S = x.shape[0]
        if active is None:
            active = np.ones(S, dtype=bool)
        lo, hi = self.limits(S, within)
        u = np.zeros(S)
        xr = np.zeros(S)
        clipped = np.zeros(S, dtype=bool)
        code = np.zeros(S, dtype=np.int8)
        finite = active & np.isfinite(c).all(axis=0) & np.isfinite(x)
        with np.errstate(all="ignore"):
            rest = finite
            if self.rule != "gain_sign":
                if self.rule == "newton":
                    found, uu = self._newton(c, x, u_prev, finite)
                    kind = NEWTON
                else:
                    found, uu = self._nearest(c, x, u_prev, finite)
                    kind = NO_ROOT
                if within is not None:
                    found &= (lo <= uu) & (uu <= hi)
                u[found] = uu[found]
                xr[found] = horner(c, uu)[found]
                rest = finite & ~found
                code[rest] = kind
            out = InversionResult(u, xr, clipped, code)
            if rest.all():  # the usual case: every member, no subsets
                self._gain_sign(c, x, u_prev, lo, hi, np.arange(S), out)
            else:
                idx = np.flatnonzero(rest)
                self._gain_sign(c[:, idx], x[idx], u_prev[idx], lo[idx], hi[idx], idx, out)
        u[active & ~finite] = np.nan  # the loop stops these members
        return InversionResult(u, xr, clipped, code)

    def _gain_sign(
        self,
        c: Array,
        x: Array,
        u_prev: Array,
        lo: Array,
        hi: Array,
        idx: NDArray,
        out: InversionResult,
    ) -> None:
        """The default rule (A14) for the members ``idx`` of ``out`` (arrays: those members)."""
        if idx.size == 0:
            return
        by_degree(
            c, (x, u_prev, lo, hi, idx), lambda *args: self._gain_sign_at(*args, out), CLOSED_FORM_N
        )

    def _gain_sign_at(
        self,
        c: Array,
        x: Array,
        u_prev: Array,
        lo: Array,
        hi: Array,
        idx: NDArray,
        out: InversionResult,
    ) -> None:
        """:meth:`_gain_sign` for polynomials of full degree (or n <= 2)."""
        ok, a, b = self._interval(c, u_prev, lo, hi)
        xa, xb = horner(c, np.stack([a, b]))  # the ends' images
        x_lo, x_hi = np.minimum(xa, xb), np.maximum(xa, xb)
        clip = ~((x_lo <= x) & (x <= x_hi))
        xc = np.minimum(np.maximum(x, x_lo), x_hi)
        at_a = xc == xa
        at_b = ~at_a & (xc == xb)
        root = self._root(c, xc, a, b, ok & ~at_a & ~at_b)
        uu = np.where(at_a, a, np.where(at_b, b, root))
        if idx.size == out.u.size:  # every member, in order
            np.copyto(out.u, uu, where=ok)
            np.copyto(out.x, horner(c, uu), where=ok)
            np.copyto(out.clipped, clip, where=ok)
        else:
            sel = idx[ok]
            out.u[sel], out.x[sel], out.clipped[sel] = uu[ok], horner(c, uu)[ok], clip[ok]
        for j in np.flatnonzero(~ok):  # no admissible interval: the closest x in the limits
            i = idx[j]
            try:
                ui = _closest_x(c[:, j], float(x[j]), float(lo[j]), float(hi[j]))
            except (np.linalg.LinAlgError, ZeroDivisionError, ValueError):
                out.u[i] = np.nan  # the loop stops the member
                continue
            out.u[i], out.x[i], out.clipped[i] = ui, float(horner(c[:, j], ui)), False
            out.fallback[i] = NO_BRANCH

    # ------------------------------------------------------------ intervals
    def admissible(
        self, c: Array, u_prev: Array, lo: Array, hi: Array
    ) -> tuple[Mask, Array, Array]:
        """Per member: is there an admissible interval in ``[lo, hi]``, and its ends ``(a, b)``.

        The monotone interval where dg/du has the gain's sign holding u(t−1), else the
        nearest one (step 1 of the module's rule).
        """
        with np.errstate(all="ignore"):
            return by_degree(c, (u_prev, lo, hi), self._interval, CLOSED_FORM_N)

    def feasible_x(
        self, c: Array, u_prev: Array, lo: Array, hi: Array
    ) -> tuple[Mask, Array, Array]:
        """Per member: ``(found, x_lo, x_hi)``, the image of the admissible interval."""
        ok, a, b = self.admissible(c, u_prev, lo, hi)
        xa, xb = horner(c, np.stack([a, b]))
        return ok, np.minimum(xa, xb), np.maximum(xa, xb)

    def _interval(self, c: Array, u_prev: Array, lo: Array, hi: Array) -> tuple[Mask, Array, Array]:
        """:meth:`admissible` for full-degree polynomials (or n <= 2)."""
        n, sign = c.shape[0] - 1, self.sign
        if n == 0:
            return np.zeros(lo.shape, dtype=bool), lo.copy(), hi.copy()
        c1 = c[1]
        if n == 1:  # dg/du = c1
            return sign * c1 > 0, lo.copy(), hi.copy()
        if n == 2:  # dg/du = c1 + 2 c2 u changes sign at v = −c1/(2 c2)
            c2 = c[2]
            v = -c1 / (2.0 * c2)
            right = sign * c2 > 0  # the right sign for u > v (else for u < v)
            a = np.where(right, np.maximum(lo, v), lo)
            b = np.where(right, hi, np.minimum(hi, v))
            lin = c2 == 0.0  # linear after all: the whole range or nothing
            ok = ~lin & (b > a)
            if not lin.any():
                return ok, a, b
            return np.where(lin, sign * c1 > 0, ok), np.where(lin, lo, a), np.where(lin, hi, b)
        return self._interval_high(c, u_prev, lo, hi)

    def _interval_high(
        self, c: Array, u_prev: Array, lo: Array, hi: Array
    ) -> tuple[Mask, Array, Array]:
        """n >= 3: cut the limits at the real roots of dg/du, keep the right-sign pieces
        (merging two that meet at an inflection), take the one holding or nearest u(t−1)."""
        sign, m = self.sign, c.shape[1]
        dc = derivative(c)
        r = companion_roots(dc)  # (m, n − 1), sorted as polyroots sorts
        real = r.real
        keep = (np.abs(r.imag) <= 1e-12 * (1 + np.abs(real))) & (real > lo[:, None])
        keep &= real < hi[:, None]
        cuts = np.concatenate([lo[:, None], hi[:, None], np.where(keep, real, np.nan)], axis=1)
        cuts.sort(axis=1)  # NaN last
        best_a, best_b = np.full(m, np.nan), np.full(m, np.nan)
        best_d = np.full(m, np.inf)
        open_a, open_b = np.full(m, np.nan), np.full(m, np.nan)

        def close(mask: Mask) -> None:
            a, b, up = open_a[mask], open_b[mask], u_prev[mask]
            inside = (a <= up) & (up <= b)
            dist = np.where(inside, 0.0, np.minimum(np.abs(up - a), np.abs(up - b)))
            better = dist < best_d[mask]
            sel = np.flatnonzero(mask)[better]
            best_a[sel], best_b[sel], best_d[sel] = a[better], b[better], dist[better]

        for j in range(cuts.shape[1] - 1):
            a, b = cuts[:, j], cuts[:, j + 1]
            slope = horner(dc, 0.5 * (a + b))
            take = (b > a) & (sign * slope > 0)
            has_open = np.isfinite(open_a)
            merge = take & has_open & (open_b == a)
            new = take & ~merge
            open_b[merge] = b[merge]
            close(new & has_open)
            open_a[new], open_b[new] = a[new], b[new]
        close(np.isfinite(open_a))
        return np.isfinite(best_a), best_a, best_b

    # ---------------------------------------------------------------- roots
    def _root(self, c: Array, x: Array, a: Array, b: Array, mask: Mask) -> Array:
        """The root of ``g = c − x`` on each member's monotone interval ``[a, b]`` (in ``mask``)."""
        n = c.shape[0] - 1
        p0 = c[0] - x
        if n == 1:
            return np.minimum(np.maximum(-p0 / c[1], a), b)
        if n == 2:
            lin = c[2] == 0.0  # linear after all
            if lin.all():
                return np.minimum(np.maximum(-p0 / c[1], a), b)
            p = c.copy()
            p[0] = p0
            quad = _quadratic_root(p, a, b)
            if not lin.any():
                return quad
            return np.where(lin, np.minimum(np.maximum(-p0 / c[1], a), b), quad)
        p = c.copy()
        p[0] = p[0] - np.where(mask, x, 0.0)  # members without an interval: any finite
        rp = companion_roots(p)  # (m, n)
        tol = 1e-9 * (1.0 + (b - a))
        ins = real_in(rp, (a - tol)[:, None], (b + tol)[:, None], 1e-9)
        rr = rp.real
        pick = np.argmin(np.where(ins, np.abs(rr - (0.5 * (a + b))[:, None]), np.inf), axis=1)
        root = np.minimum(np.maximum(rr[np.arange(rr.shape[0]), pick], a), b)
        root = polish(p, root, a, b)
        for j in np.flatnonzero(mask & ~(ins.any(axis=1) & np.isfinite(root))):
            root[j] = _brent_root(p[:, j], float(a[j]), float(b[j]))  # round-off hid the root
        return root

    def _nearest(self, c: Array, x: Array, u_prev: Array, live: Mask) -> tuple[Mask, Array]:
        """The real root in bounds closest to u(t−1) (ties to the right-sign branch)."""
        return by_degree(c, (x, u_prev, live), self._nearest_at, 0)

    def _nearest_at(self, c: Array, x: Array, u_prev: Array, live: Mask) -> tuple[Mask, Array]:
        """:meth:`_nearest` for polynomials of full degree."""
        lo, hi = self.lo, self.hi
        u = np.zeros(x.shape)
        found = np.zeros(x.shape, dtype=bool)
        if c.shape[0] == 1:
            return found, u
        idx = np.flatnonzero(live)
        if idx.size == 0:
            return found, u
        pp = c[:, idx].copy()
        pp[0] = pp[0] - x[idx]
        r = companion_roots(pp)  # (m, n)
        rr = r.real
        real = real_in(r, lo, hi, 1e-9)
        dc = derivative(c[:, idx])
        slope = horner(dc[:, :, None], rr)  # dg/du at every root
        right = self.sign * slope > 0
        key = np.where(real, np.abs(rr - u_prev[idx][:, None]) - 1e-12 * right, np.inf)
        has = real.any(axis=1)
        pick = rr[np.arange(idx.size), np.argmin(key, axis=1)]
        m = np.full(idx.size, lo)
        u[idx] = polish(pp, np.where(has, pick, 0.0), m, np.full(idx.size, hi))
        found[idx] = has
        return found, u

    def _newton(self, c: Array, x: Array, u_prev: Array, live: Mask) -> tuple[Mask, Array]:
        """Eq. 55–57: u ← u − g(u)/g'(u) from u(t−1); found where it converges admissibly."""
        dc = derivative(c)
        u = u_prev.copy()
        live = live.copy()
        found = np.zeros(u.shape, dtype=bool)
        cap = 1e6 * (1 + abs(self.hi) + abs(self.lo))
        for _ in range(self.maxiter):
            if not live.any():
                break
            g = horner(c, u) - x
            conv = live & (np.abs(g) <= self.tol * (1.0 + np.abs(x)))
            ok = (self.lo <= u) & (u <= self.hi) & (self.sign * horner(dc, u) > 0)
            found |= conv & ok
            live &= ~conv
            dg = horner(dc, u)
            live &= (dg != 0) & np.isfinite(dg)
            u = np.where(live, u - g / dg, u)
            live &= np.isfinite(u) & (np.abs(u) <= cap)
        return found, u


def by_degree(c: Array, members: tuple[Array, ...], solve: Callable[..., Any], n_keep: int) -> Any:
    """``solve(c, *members)``, each member at the degree its polynomial really has (eq. 54).

    Where the leading coefficient c_n of g(u) vanishes, eq. 54 is the polynomial of
    degree n − 1 it is: those members are solved on ``c[:-1]`` (split again, until
    the leading coefficient is nonzero or the degree is ``n_keep``, which ``solve``
    takes as it is), the others on ``c``. ``members`` are per-member arrays ``(S,)``;
    ``solve`` returns a tuple of per-member arrays, merged here in member order, or
    None (it wrote its results).
    """
    low = c[-1] == 0.0
    if c.shape[0] - 1 <= n_keep or not low.any():
        return solve(c, *members)
    lower = by_degree(c[:-1, low], tuple(m[low] for m in members), solve, n_keep)
    full = ~low
    if not full.any():
        return lower
    rest = solve(c[:, full], *(m[full] for m in members))
    if rest is None:
        return None
    merged = tuple(np.zeros(low.shape, dtype=r.dtype) for r in rest)
    for m, r, lo_r in zip(merged, rest, lower, strict=True):
        m[full], m[low] = r, lo_r
    return merged


def _quadratic_root(p: Array, a: Array, b: Array) -> Array:
    """The root of ``p0 + p1 u + p2 u²`` on [a, b] (the cancellation-free pair), polished."""
    p0, p1, p2 = p
    # the feasible-x clip guarantees a real root; round-off may leave disc ≈ −0
    disc = np.maximum(p1 * p1 - 4.0 * p2 * p0, 0.0)
    q = -0.5 * (p1 + np.copysign(np.sqrt(disc), p1))
    r1 = q / p2
    r2 = p0 / q
    mid = 0.5 * (a + b)
    a_tol, b_tol = a - 1e-9, b + 1e-9
    out1 = ~((a_tol <= r1) & (r1 <= b_tol))
    out2 = ~((a_tol <= r2) & (r2 <= b_tol))
    d1, d2 = np.abs(r1 - mid), np.abs(r2 - mid)
    take2 = (q != 0.0) & ((out1 & ~out2) | ((out1 == out2) & (d2 < d1)))
    u = np.minimum(np.maximum(np.where(take2, r2, r1), a), b)
    return polish(p, u, a, b)


def _brent_root(p: Array, a: float, b: float) -> float:
    """The root of ``p`` on the monotone interval [a, b] where round-off hid it.

    :func:`scipy.optimize.brentq` to the float resolution (``rtol = 4 eps``). Without
    a sign change on [a, b] (the root lies within round-off of an end) the end where
    ``|p|`` is smaller; an end where ``p`` is 0 is the root.
    """
    fa, fb = float(horner(p, a)), float(horner(p, b))
    if fa == 0.0 or fb == 0.0:
        return a if fa == 0.0 else b
    if (fa > 0) == (fb > 0):
        return a if abs(fa) < abs(fb) else b
    from scipy.optimize import brentq  # imported where used: a run without it is faster

    return float(brentq(lambda v: float(horner(p, v)), a, b, xtol=BRENT_XTOL, rtol=BRENT_RTOL))


def _closest_x(c: Array, x: float, lo: float, hi: float) -> float:
    """Input in ``[lo, hi]`` whose x is closest to the target (no admissible interval)."""
    dc = npoly.polyder(c)
    cand = [lo, hi]
    if dc.size > 1 or dc[0] != 0:
        p = c.copy()
        p[0] -= x
        for poly in (p, dc):
            t = np.trim_zeros(poly, "b")
            if t.size > 1:
                r = npoly.polyroots(t)
                cand += [v.real for v in r if abs(v.imag) < 1e-9 and lo < v.real < hi]
    vals = [abs(horner(c, v) - x) for v in cand]
    return float(cand[int(np.argmin(vals))])
