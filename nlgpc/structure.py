"""The model structure shared by plants, estimator and controllers.

One :class:`ModelStructure` says how many ``a`` coefficients there are, the
degree of each ``B_j`` (one per input power ``u, u², …``), the optional bilinear
polynomial ``B_bl`` with its lag ℓ and the dead time ``d`` (method §2.1, §3, §4):

    A y(t) = Σ_j B_j u^j(t−d−1) + B_bl [u(t−d−1) y(t−1−ℓ)] + ξ(t)

From it follow the parameter vector θ, the regressor φ(t) of the ARX
regression ``y(t) = φ(t)ᵀθ + e(t)`` (method §4), the pseudo-input x(t) (eq. 8)
and the polynomial in u(t) that the x → u step solves (eq. 54).

Signals live in :class:`History` buffers: plain arrays with ``pad`` samples of
constant pre-history in front, so time t sits at index ``pad + t`` and every
lag is a plain index, with no branch for "before the start".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nlgpc.validation import as_poly, check_int

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ModelStructure:
    """Orders of a Hammerstein / bilinear difference-equation model.

    Parameters
    ----------
    nA
        Number of ``a`` coefficients (degree of the monic ``A``), ``>= 0``.
    nB
        Degree of each ``B_j``, one entry per input power ``j = 1 … n``
        (``n = len(nB) >= 1``).
    nBbl
        Degree of the bilinear polynomial ``B_bl``; ``None`` for no bilinear term.
    lag
        Bilinear lag ℓ (ambiguity A5): the product is ``u(t−d−1)·y(t−1−ℓ)``.
    d
        Dead time beyond the sample-and-hold delay, ``>= 0``. A bilinear model
        needs ``d = 0``: the product needs ``y`` at the time ``u`` is chosen.
    """

    nA: int
    nB: tuple[int, ...]
    nBbl: int | None = None
    lag: int = 0
    d: int = 0

    def __post_init__(self) -> None:
        check_int("nA", self.nA, minimum=0)
        if len(self.nB) < 1:
            raise ValueError("nB: needs one degree per input power (at least one), got []")
        for j, deg in enumerate(self.nB):
            check_int(f"nB[{j}]", deg, minimum=0)
        object.__setattr__(self, "nB", tuple(int(v) for v in self.nB))
        if self.nBbl is not None:
            check_int("nBbl", self.nBbl, minimum=0)
        check_int("lag", self.lag, minimum=0)
        check_int("d", self.d, minimum=0)
        if self.nBbl is not None and self.d > 0:
            raise ValueError(
                f"d: a bilinear model needs d = 0 (the product u(t)·y(t−ℓ) needs y "
                f"when u is chosen), got d = {self.d}"
            )

    # ------------------------------------------------------------------ sizes
    @property
    def n(self) -> int:
        """Number of input powers (degree of the input nonlinearity)."""
        return len(self.nB)

    @property
    def n_params(self) -> int:
        """Length of θ."""
        nbl = 0 if self.nBbl is None else self.nBbl + 1
        return self.nA + sum(b + 1 for b in self.nB) + nbl

    @property
    def max_lag(self) -> int:
        """Pre-history a buffer needs: one more than the largest lag any regressor or
        pseudo-input term reaches back (two more with a bilinear term)."""
        lags = [self.nA, self.d + 1 + max(self.nB)]
        if self.nBbl is not None:
            lags.append(1 + self.lag + self.nBbl + 1)
        return max(lags) + 1

    @property
    def param_names(self) -> list[str]:
        """Names of θ's entries: ``a1 …``, ``b<j>_<k>`` (coefficient k of B_j), ``bl_<k>``."""
        names = [f"a{k}" for k in range(1, self.nA + 1)]
        for j, deg in enumerate(self.nB, start=1):
            names += [f"b{j}_{k}" for k in range(deg + 1)]
        if self.nBbl is not None:
            names += [f"bl_{k}" for k in range(self.nBbl + 1)]
        return names

    @property
    def b_lead_index(self) -> list[int]:
        """Index in θ of ``b_0j`` (the leading coefficient of each ``B_j``)."""
        out, pos = [], self.nA
        for deg in self.nB:
            out.append(pos)
            pos += deg + 1
        return out

    # ------------------------------------------------------ θ ↔ polynomials
    def split(self, theta: ArrayLike) -> tuple[Array, list[Array], Array | None]:
        """θ → ``(A, [B_1 … B_n], B_bl)``; ``A`` monic, ``B_bl`` None if absent.

        θ is ``(n_params,)`` or ``(n_params, S)`` for S members; the polynomials
        keep the trailing axis (``A`` is ``(nA + 1, S)``, the ``B``'s are views of θ).
        """
        theta = np.asarray(theta, dtype=float)
        if theta.ndim not in (1, 2) or theta.shape[0] != self.n_params:
            raise ValueError(f"theta: must have {self.n_params} entries, got shape {theta.shape}")
        A = np.empty((self.nA + 1, *theta.shape[1:]))
        A[0] = 1.0
        A[1:] = theta[: self.nA]
        pos, Bs = self.nA, []
        for deg in self.nB:
            Bs.append(theta[pos : pos + deg + 1])
            pos += deg + 1
        Bbl = None if self.nBbl is None else theta[pos : pos + self.nBbl + 1]
        return A, Bs, Bbl

    def steady_output(self, theta: ArrayLike, u: float | Array) -> float | Array:
        """The steady-state map: the output a constant input ``u`` holds (method §2.1).

        At rest ``A(1) y = Σ_j B_j(1) u^j + B_bl(1) u y``, so
        ``y_ss(u) = Σ_j B_j(1) u^j / (A(1) − B_bl(1) u)``, whether or not the frozen-input
        dynamics are stable; ``±inf`` (or NaN) where the denominator is 0. The one copy
        of the map: the plant's :meth:`~nlgpc.plants.hammerstein.HammersteinPlant.
        steady_state_output`, the limit's difference equation and the reachable outputs
        of a run use it.

        Parameters
        ----------
        theta
            The model's parameters ``(n_params,)``.
        u
            A number (powers by Python's ``**``), or an array of inputs (powers by
            :func:`numpy.power`, elementwise; a 0-d array too). The two round ``u^j``
            differently in the last bit for ``j >= 2``, so each caller keeps its own.

        Returns
        -------
        float or ndarray
            ``y_ss(u)``, shaped like ``u``.
        """
        A, Bs, Bbl = self.split(theta)
        power = np.power if isinstance(u, np.ndarray) else pow
        num = sum(Bj.sum() * power(u, j) for j, Bj in enumerate(Bs, start=1))
        with np.errstate(divide="ignore", invalid="ignore"):
            if Bbl is None:
                return num / A.sum()
            return num / (A.sum() - Bbl.sum() * u)

    def pack(self, A: ArrayLike, B: Sequence[ArrayLike], B_bl: ArrayLike | None = None) -> Array:
        """``(A, [B_j], B_bl)`` → θ, checking the polynomials against the structure."""
        A = as_poly("A", A, monic=True)
        if A.size - 1 != self.nA:
            raise ValueError(f"A: must have degree nA = {self.nA}, got {A.size - 1}")
        if len(B) != self.n:
            raise ValueError(f"B: must have {self.n} polynomials (one per power), got {len(B)}")
        parts = [A[1:]]
        for j, (Bj, deg) in enumerate(zip(B, self.nB, strict=True)):
            Bj = as_poly(f"B[{j}]", Bj)
            if Bj.size - 1 != deg:
                raise ValueError(f"B[{j}]: must have degree {deg}, got {Bj.size - 1}")
            parts.append(Bj)
        if (B_bl is None) != (self.nBbl is None):
            raise ValueError("B_bl: must be given exactly when the structure is bilinear")
        if B_bl is not None:
            Bbl = as_poly("B_bl", B_bl)
            if Bbl.size - 1 != self.nBbl:
                raise ValueError(f"B_bl: must have degree {self.nBbl}, got {Bbl.size - 1}")
            parts.append(Bbl)
        return np.concatenate(parts)

    @classmethod
    def from_polynomials(
        cls,
        A: ArrayLike,
        B: Sequence[ArrayLike],
        B_bl: ArrayLike | None = None,
        *,
        lag: int = 0,
        d: int = 0,
    ) -> tuple[ModelStructure, Array]:
        """Structure and θ of a model given by its polynomials."""
        A = as_poly("A", A, monic=True)
        if len(B) < 1:
            raise ValueError("B: needs at least one polynomial (for u), got []")
        Bs = [as_poly(f"B[{j}]", Bj) for j, Bj in enumerate(B)]
        Bbl = None if B_bl is None else as_poly("B_bl", B_bl)
        s = cls(
            nA=A.size - 1,
            nB=tuple(b.size - 1 for b in Bs),
            nBbl=None if Bbl is None else Bbl.size - 1,
            lag=lag,
            d=d,
        )
        return s, s.pack(A, Bs, Bbl)

    def initial_theta(self, b_lead: float = 1.0, small: float = 1e-3) -> Array:
        """Initial estimate of method §4 (A10): ``b_0j = b_lead``, every other entry ``small``."""
        theta = np.full(self.n_params, float(small))
        theta[self.b_lead_index] = float(b_lead)
        return theta

    # --------------------------------------------------------------- signals
    # Signal buffers have time on axis 0 and, for a batch, the members on axis 1;
    # every method below works on either (``(length,)`` or ``(length, S)``).
    def regressor(self, y: Array, u: Array, k: int, out: Array | None = None) -> Array:
        """φ(t) of method §4 at buffer index ``k`` (time t) of the history arrays.

        ``φ = [−y(t−1) … −y(t−nA), u(t−d−1) … u(t−d−1−nB1), u²(t−d−1) …,
        p(t) … p(t−nBbl)]`` with ``p(t) = u(t−d−1)·y(t−1−ℓ)``; ``(n_params,)`` or
        ``(n_params, S)``.
        """
        phi = np.empty((self.n_params, *y.shape[1:])) if out is None else out
        nA = self.nA
        if nA:
            phi[:nA] = -y[k - nA : k][::-1]
        pos = nA
        k0 = k - self.d - 1  # index of u(t−d−1)
        for j, deg in enumerate(self.nB, start=1):
            seg = u[k0 - deg : k0 + 1][::-1]
            phi[pos : pos + deg + 1] = seg if j == 1 else seg**j
            pos += deg + 1
        if self.nBbl is not None:
            m = self.nBbl
            ku = k - 1  # u(t−1) (d = 0)
            ky = k - 1 - self.lag
            phi[pos:] = u[ku - m : ku + 1][::-1] * y[ky - m : ky + 1][::-1]
        return phi

    def pseudo_input_series(
        self, B: Sequence[Array], B_bl: Array | None, y: Array, u: Array, k0: int, k1: int
    ) -> Array:
        """x(t) = Σ_j B_j u^j(t) + B_bl [u(t)·y(t−ℓ)] at buffer indices ``k0 … k1−1`` (eq. 8).

        Summed term by term in ascending powers of q^-1, ``(k1 − k0,)`` or ``(k1 − k0, S)``.
        """
        n = max(k1 - k0, 0)
        x = np.zeros((n, *u.shape[1:]))
        if n == 0:
            return x
        for j, Bj in enumerate(B, start=1):
            m = Bj.shape[0]
            seg = u[k0 - m + 1 : k1]
            if j > 1:
                seg = seg**j
            for ll in range(m):  # x(k) += b_l u^j(k − l)
                x += Bj[ll] * seg[m - 1 - ll : m - 1 - ll + n]
        if B_bl is not None:
            m = B_bl.shape[0]
            p = u[k0 - m + 1 : k1] * y[k0 - m + 1 - self.lag : k1 - self.lag]
            for ll in range(m):
                x += B_bl[ll] * p[m - 1 - ll : m - 1 - ll + n]
        return x

    def input_polynomial(
        self, B: Sequence[Array], B_bl: Array | None, y: Array, u: Array, k: int
    ) -> Array:
        """Coefficients ``[c0, c1, …, cn]`` (ascending powers of u) of x(t) as a function of u(t).

        ``x(t) = c0 + c1 u + … + cn u^n`` with ``c0 = r(t)``, every term of x(t)
        that holds only past inputs, ``c1 = b_01 + bl_0 y(t−ℓ)`` and
        ``cj = b_0j`` (eq. 54); ``(n + 1,)`` or ``(n + 1, S)``. ``u[k]`` is not read.
        """
        c = np.zeros((self.n + 1, *u.shape[1:]))
        for j, Bj in enumerate(B, start=1):
            c[j] = Bj[0]
            for ll in range(1, Bj.shape[0]):
                c[0] += Bj[ll] * (u[k - ll] if j == 1 else u[k - ll] ** j)
        if B_bl is not None:
            ky = k - self.lag
            c[1] += B_bl[0] * y[ky]
            for ll in range(1, B_bl.shape[0]):
                c[0] += B_bl[ll] * (u[k - ll] * y[ky - ll])
        return c


@dataclass
class History:
    """Preallocated signal buffers with constant pre-history.

    Time t of the run sits at index ``pad + t``; indices below ``pad`` hold the
    initial values ``y0`` and ``u0`` (the plant at rest).
    """

    samples: int
    pad: int
    y0: float = 0.0
    u0: float = 0.0

    def __post_init__(self) -> None:
        n = self.pad + self.samples + 1
        self.y = np.full(n, float(self.y0))
        self.u = np.full(n, float(self.u0))

    @classmethod
    def view(cls, y: Array, u: Array, pad: int) -> History:
        """A History over existing buffers (one member's column of the loop's), not a copy."""
        h = cls(0, 0, float(y[0]), float(u[0]))
        h.samples, h.pad, h.y, h.u = y.shape[0] - pad - 1, pad, y, u
        return h

    def index(self, t: int) -> int:
        """Buffer index of time ``t``."""
        return self.pad + t
