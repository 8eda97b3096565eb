"""From the optimal pseudo-input x(t) back to the input u(t) (SPEC §7, eq. 53–57).

Given ``x(t)``, u(t) solves the degree-n polynomial (eq. 54)

    φ(u) = c_n u^n + … + c_1 u + c_0 − x(t) = 0,

``c`` from :meth:`nlgpc.structure.ModelStructure.input_polynomial`. The default
rule (ambiguity A14, ``gain_sign``):

1. admissible set: the inputs in ``[u_min, u_max]`` where dφ/du has the sign
   of the known process gain — the monotone interval holding u(t−1), else the
   nearest one;
2. feasible x: the image of that interval; x(t) is clipped into it (counted);
3. u(t) is the unique root on the interval;
4. the realised x(t) = φ(u(t)) + x(t) is returned for the model history.

Options: ``nearest`` (any real root in bounds closest to u(t−1), ties to the
right-sign branch) and ``newton`` (the paper-literal iteration, eq. 55–57, from
u(t−1)); both fall back to the default rule, counted, when they find nothing
admissible. If the current model has the wrong gain sign everywhere inside the
bounds there is no admissible interval; then the input in bounds whose x is
closest to the target is used and counted as a fallback (``no_branch``).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as npoly
from numpy.typing import NDArray

from nlgpc.validation import check_bounds, check_choice, check_float, check_int

Array = NDArray[np.float64]
RULES = ("gain_sign", "nearest", "newton")


@dataclass(frozen=True)
class InversionResult:
    """Outcome of one x → u step.

    Attributes
    ----------
    u
        Input to apply (inside the bounds).
    x
        Realised pseudo-input φ(u) + x_target, i.e. ``Σ c_j u^j``.
    clipped
        The target x was outside the feasible interval and was clipped.
    fallback
        ``""`` when the chosen rule succeeded, else why the default rule
        (or the closest-x input) was used: ``"no_root"``, ``"newton"``, ``"no_branch"``.
    """

    u: float
    x: float
    clipped: bool
    fallback: str


class Inverter:
    """x → u with admissibility and input bounds (SPEC §7).

    Parameters
    ----------
    bounds
        ``(u_min, u_max)`` in the controller's units.
    gain_sign
        Sign (+1 or −1) of the process gain dy/du known a priori.
    rule
        ``"gain_sign"`` (default, A14), ``"nearest"`` or ``"newton"``.
    newton_tol, newton_maxiter
        Convergence tolerance on |φ(u)| and iteration cap of the Newton rule.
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

    # ------------------------------------------------------------ branches
    def admissible_interval(
        self, c: Array, u_prev: float, within: tuple[float, float] | None = None
    ) -> tuple[float, float] | None:
        """Monotone interval of right gain sign inside the bounds (holding or nearest u_prev).

        ``within`` narrows the bounds further (a rate limit, method §6.1).
        """
        lo, hi = self._limits(within)
        if c.size <= 3:
            return self._admissible_quadratic(c, u_prev, lo, hi)
        dc = npoly.polyder(c)
        cuts = [lo, hi]
        if dc.size > 1 and np.any(dc[1:] != 0):
            r = npoly.polyroots(dc)
            real = r.real[(np.abs(r.imag) <= 1e-12 * (1 + np.abs(r.real))) & (r.real > lo)]
            cuts += [v for v in real if v < hi]
        cuts = sorted(cuts)
        pieces: list[tuple[float, float]] = []
        for a, b in itertools.pairwise(cuts):
            if b <= a:
                continue
            if self.sign * npoly.polyval(0.5 * (a + b), dc) <= 0:
                continue
            if pieces and pieces[-1][1] == a:
                # dφ/du vanishes at a without changing sign (e.g. an inflection of a
                # cubic): φ stays monotone across it, so the two pieces are one interval
                pieces[-1] = (pieces[-1][0], b)
            else:
                pieces.append((a, b))
        best: tuple[float, float] | None = None
        best_dist = np.inf
        for a, b in pieces:
            dist = 0.0 if a <= u_prev <= b else min(abs(u_prev - a), abs(u_prev - b))
            if dist < best_dist:
                best, best_dist = (a, b), dist
        return best

    def _limits(self, within: tuple[float, float] | None) -> tuple[float, float]:
        """The bounds, narrowed to ``within`` when given."""
        if within is None:
            return self.lo, self.hi
        return max(self.lo, within[0]), min(self.hi, within[1])

    def feasible_x(
        self, c: Array, u_prev: float, within: tuple[float, float] | None = None
    ) -> tuple[float, float] | None:
        """``(x_lo, x_hi)``: the image of the admissible interval, or None without one."""
        iv = self.admissible_interval(c, u_prev, within)
        if iv is None:
            return None
        xa, xb = _horner(c, iv[0]), _horner(c, iv[1])
        return min(xa, xb), max(xa, xb)

    def _admissible_quadratic(
        self, c: Array, u_prev: float, lo: float, hi: float
    ) -> tuple[float, float] | None:
        """Closed form of :meth:`admissible_interval` for n <= 2: dφ/du = c1 + 2 c2 u."""
        c1 = float(c[1]) if c.size > 1 else 0.0
        c2 = float(c[2]) if c.size > 2 else 0.0
        if c2 == 0.0:
            return (lo, hi) if self.sign * c1 > 0 else None
        v = -c1 / (2.0 * c2)  # where the gain changes sign
        if self.sign * c2 > 0:  # right sign for u > v
            a, b = max(lo, v), hi
        else:  # right sign for u < v
            a, b = lo, min(hi, v)
        return (a, b) if b > a else None

    # ---------------------------------------------------------------- rules
    def solve(
        self,
        c: Array,
        x_target: float,
        u_prev: float,
        within: tuple[float, float] | None = None,
    ) -> InversionResult:
        """Input u for the target pseudo-input; ``c`` ascending coefficients of x(u).

        ``within``: u must also lie in this interval (a rate limit, method §6.1); a
        ``nearest`` or ``newton`` root outside it falls back to the default rule.
        """
        if self.rule == "nearest":
            u = self._nearest(c, x_target, u_prev)
            if u is not None and (within is None or within[0] <= u <= within[1]):
                return InversionResult(u, float(npoly.polyval(u, c)), False, "")
            return self._gain_sign(c, x_target, u_prev, "no_root", within)
        if self.rule == "newton":
            u = self._newton(c, x_target, u_prev)
            if u is not None and (within is None or within[0] <= u <= within[1]):
                return InversionResult(u, float(npoly.polyval(u, c)), False, "")
            return self._gain_sign(c, x_target, u_prev, "newton", within)
        return self._gain_sign(c, x_target, u_prev, "", within)

    def _gain_sign(
        self,
        c: Array,
        x: float,
        u_prev: float,
        fallback: str,
        within: tuple[float, float] | None = None,
    ) -> InversionResult:
        iv = self.admissible_interval(c, u_prev, within)
        if iv is None:
            u = self._closest_x(c, x, *self._limits(within))
            return InversionResult(u, float(npoly.polyval(u, c)), False, "no_branch")
        a, b = iv
        xa, xb = _horner(c, a), _horner(c, b)
        x_lo, x_hi = min(xa, xb), max(xa, xb)
        clipped = not (x_lo <= x <= x_hi)
        xc = min(max(x, x_lo), x_hi)
        if xc == xa:
            u = a
        elif xc == xb:
            u = b
        else:
            u = self._root_on(c, xc, a, b)
        return InversionResult(u, _horner(c, u), clipped, fallback)

    @staticmethod
    def _root_on(c: Array, x: float, a: float, b: float) -> float:
        """The root of φ on the monotone interval [a, b] (a sign change is guaranteed)."""
        p = c.copy()
        p[0] -= x
        if p.size == 2 or np.all(p[2:] == 0):
            u = -p[0] / p[1]
            return float(min(max(u, a), b))
        if p.size == 3:
            p0, p1, p2 = float(p[0]), float(p[1]), float(p[2])
            # the feasible-x clip guarantees a real root; round-off may leave disc ≈ −0
            disc = max(p1 * p1 - 4.0 * p2 * p0, 0.0)
            q = -0.5 * (p1 + math.copysign(math.sqrt(disc), p1))
            roots = [q / p2] + ([p0 / q] if q != 0.0 else [])
            mid = 0.5 * (a + b)
            u = min(roots, key=lambda r: (not a - 1e-9 <= r <= b + 1e-9, abs(r - mid)))
            return _polish(p, min(max(u, a), b), a, b)
        r = npoly.polyroots(p)
        span = b - a
        tol = 1e-9 * (1.0 + span)
        real = r.real[np.abs(r.imag) <= 1e-9 * (1 + np.abs(r.real))]
        inside = real[(real >= a - tol) & (real <= b + tol)]
        if inside.size:
            u = float(min(max(inside[np.argmin(np.abs(inside - 0.5 * (a + b)))], a), b))
            return _polish(p, u, a, b)
        # round-off hid the root: bisection on the monotone interval
        fa = npoly.polyval(a, p)
        lo, hi = a, b
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            fm = npoly.polyval(mid, p)
            if (fm > 0) == (fa > 0):
                lo, fa = mid, fm
            else:
                hi = mid
        return 0.5 * (lo + hi)

    def _nearest(self, c: Array, x: float, u_prev: float) -> float | None:
        p = c.copy()
        p[0] -= x
        if np.all(p[1:] == 0):
            return None
        trimmed = np.trim_zeros(p, "b")
        r = npoly.polyroots(trimmed) if trimmed.size > 1 else np.zeros(0)
        real = r.real[np.abs(r.imag) <= 1e-9 * (1 + np.abs(r.real))]
        real = real[(real >= self.lo) & (real <= self.hi)]
        if real.size == 0:
            return None
        dc = npoly.polyder(c)
        right = self.sign * npoly.polyval(real, dc) > 0
        # closest to u(t−1); ties (to 1e-12) go to the right-sign branch
        key = np.abs(real - u_prev) - 1e-12 * right
        return _polish(p, float(real[np.argmin(key)]), self.lo, self.hi)

    def _newton(self, c: Array, x: float, u_prev: float) -> float | None:
        """Eq. 55–57: u ← u − φ(u)/φ'(u) from u(t−1); None if it fails or is inadmissible."""
        dc = npoly.polyder(c)
        u = u_prev
        for _ in range(self.maxiter):
            phi = npoly.polyval(u, c) - x
            if abs(phi) <= self.tol * (1.0 + abs(x)):
                ok = self.lo <= u <= self.hi and self.sign * npoly.polyval(u, dc) > 0
                return float(u) if ok else None
            dphi = npoly.polyval(u, dc)
            if dphi == 0 or not np.isfinite(dphi):
                return None
            u = u - phi / dphi
            if not np.isfinite(u) or abs(u) > 1e6 * (1 + abs(self.hi) + abs(self.lo)):
                return None
        return None

    def _closest_x(self, c: Array, x: float, lo: float, hi: float) -> float:
        """Input in ``[lo, hi]`` whose x is closest to the target (no admissible branch)."""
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
        vals = [abs(npoly.polyval(v, c) - x) for v in cand]
        return float(cand[int(np.argmin(vals))])


def _horner(c: Array, u: float) -> float:
    """Σ c_j u^j for a scalar u (plain floats: the hot path of every sample)."""
    acc = 0.0
    for cj in c[::-1].tolist():
        acc = acc * u + cj
    return acc


def _polish(p: Array, u: float, a: float, b: float, steps: int = 8) -> float:
    """Refine a root ``u`` of ``p`` by Newton steps kept in ``[a, b]``, each accepted only
    when it reduces ``|p(u)|``.

    The eigenvalue roots of ``polyroots`` lose accuracy when the leading coefficient
    is tiny (a nearly linear model, e.g. an estimated b_02 near zero): the small root
    then carries an absolute error of about eps·|c1/c_n|, which a few Newton steps
    remove.
    """
    dp = npoly.polyder(p)
    fu = abs(_horner(p, u))
    for _ in range(steps):
        if fu == 0.0:
            break
        du = _horner(dp, u)
        if du == 0.0 or not np.isfinite(du):
            break
        v = min(max(u - _horner(p, u) / du, a), b)
        fv = abs(_horner(p, v))
        if not fv < fu:
            break
        u, fu = v, fv
    return u
