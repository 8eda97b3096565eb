"""Adiabatic CSTR of Agarwal & Seborg (1987), eq. 75 of Katende & Jutan (1996).

A zero-order exothermic reaction in a stirred tank with no external cooling;
the feed both supplies the liquid and carries the heat away. The energy
balance (eq. 75, time t' in hours) is::

    M Cp dTo/dt' = Fi Cp (Ti − To) + k0 V (−ΔH) exp(−ΔE / (R To))

Output ``y = To`` (K), input ``u = Fi`` (kg/h), unmeasured load ``Ti`` (K).
The steady-state feed ``Fi(To)`` has a minimum (method §2.2): below ``Fi_min``
no steady state exists and the reactor runs away.

The module has a pure core (:func:`rhs`, :func:`rk4_step`,
:func:`rk4_sample`, and the steady-state functions), the reactor's members
(:class:`CSTRMembers`: S copies advanced at once by :func:`nlgpc.rk4.substeps`,
which detect a runaway) and :class:`CSTRPlant`, which holds the settings and
implements the :class:`~nlgpc.plants.base.Plant` protocol as a member of one.

Numerical note: RK4 is explicit. Linearised about a steady state the
dynamics have rate ``λ ≈ Fi/M`` (1/h), so a sub-step ``h`` (h) is stable only
for ``h·Fi/M ≲ 2.78`` and accurate for ``h·Fi/M ≲ 0.5``. At ``Fi = 5e4``
kg/h that is a sub-step of at most 0.1 min for accuracy; the default
``Ts_min = 1``, ``n_sub = 20`` (0.05 min) keeps one sample within 1e-4 K of a
tight reference over the whole Fi range. Keep ``Ts_min / n_sub`` near 0.05 min
when sweeping ``Ts_min`` (ambiguity A11).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, replace
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from nlgpc import rk4
from nlgpc.plants.base import NoiseStream, check_generators
from nlgpc.rk4 import Guard
from nlgpc.validation import check_bounds, check_float, check_int

Array = NDArray[np.float64]
Temperature = TypeVar("Temperature", float, Array)  # one temperature, or one per member

MIN_PER_HOUR = 60.0
"""Minutes per hour: ``Ts_min`` is in minutes, eq. 75 in hours (A11)."""


@dataclass(frozen=True)
class CSTRParams:
    """Physical constants of the reactor (Table 2 of Katende & Jutan 1996).

    Every field must be a positive finite number; ints are stored as floats.
    """

    V: float = 231.5  # holdup volume, L
    M: float = 166.7  # mass holdup of liquid, kg
    Cp: float = 0.85  # specific heat of the liquid, kcal/(kg K)
    minus_dH: float = 785.0  # heat of reaction −ΔH, kcal/kg
    k0: float = 2.265e9  # zero-order rate constant, kg/(L h)
    dE: float = 20456.0  # activation energy ΔE, kcal/kmol
    R: float = 1.9872  # gas constant, kcal/(kmol K)
    Ti: float = 456.0  # feed temperature (the unmeasured load), K

    def __post_init__(self) -> None:
        for f in fields(self):
            value = check_float(f.name, getattr(self, f.name), low=0.0, low_open=True)
            object.__setattr__(self, f.name, value)


def _check_ti_step(v: object) -> tuple[int, float] | None:
    """``[t0, Ti]`` with an integer sample ``t0 >= 0`` and a positive finite Ti (K), or None."""
    if v is None:
        return None
    vals = list(v)  # type: ignore[call-overload]
    if len(vals) != 2 or not float(vals[0]).is_integer() or vals[0] < 0:
        raise ValueError(f"Ti_step: must be [t, Ti] with an integer sample t >= 0, got {v}")
    return int(vals[0]), check_float("Ti_step", vals[1], low=0.0, low_open=True)


def rhs(To: Temperature, Fi: Temperature, p: CSTRParams) -> Temperature:
    """Right-hand side of eq. 75 of Katende & Jutan (1996), in K/h.

    ``dTo/dt' = [Fi Cp (Ti − To) + k0 V (−ΔH) exp(−ΔE / (R To))] / (M Cp)``.

    Parameters
    ----------
    To
        Outlet (= tank) temperature, K; must be positive (not checked: this is
        the integrator's hot path). A number, or an array (one per member).
    Fi
        Feed flow rate, kg/h (a number or an array like ``To``).
    p
        Reactor constants.

    Returns
    -------
    float or ndarray
        dTo/dt' in K/h.
    """
    # heat of reaction released, kcal/h: k0 V (−ΔH) exp(−ΔE / (R To))
    q_rx = p.k0 * p.V * p.minus_dH * np.exp(-p.dE / (p.R * To))
    return (Fi * p.Cp * (p.Ti - To) + q_rx) / (p.M * p.Cp)


def rk4_step(To: Temperature, Fi: Temperature, h_hours: float, p: CSTRParams) -> Temperature:
    """One classical fourth-order Runge–Kutta step of eq. 75, Fi held constant
    (:func:`nlgpc.rk4.step`, the package's one integrator).

    Parameters
    ----------
    To
        Temperature at the start of the step, K (a number or an array).
    Fi
        Feed flow rate over the step, kg/h.
    h_hours
        Step length, h (not checked: hot path).
    p
        Reactor constants.

    Returns
    -------
    float or ndarray
        Temperature at the end of the step, K.
    """
    return rk4.step(held_rhs(Fi, p), To, h_hours)


def held_rhs(Fi: Temperature, p: CSTRParams) -> Callable[[Temperature], Temperature]:
    """:func:`rhs` as a function of ``To`` alone, the feed ``Fi`` held (what
    :mod:`nlgpc.rk4` integrates)."""
    return lambda To: rhs(To, Fi, p)


def scalar_held_rhs(Fi: float, p: CSTRParams) -> Callable[[float], float]:
    """:func:`held_rhs` for one temperature, in Python floats: the same floats as
    :func:`rhs` (the same operations in the same order, the constant products taken
    once, the exponential still :func:`numpy.exp`), about five times faster; the limit's
    forward pass (:meth:`nlgpc.adjoint.SampledReactor.forward`) writes the same
    operations out inline."""
    c_q = p.k0 * p.V * p.minus_dH  # k0 V (−ΔH), multiplied left to right as in rhs
    m_dE, R, Ti, mc = -p.dE, p.R, p.Ti, p.M * p.Cp
    fc = float(Fi) * p.Cp
    exp = np.exp

    def f(To: float) -> float:
        return (fc * (Ti - To) + c_q * float(exp(m_dE / (R * To)))) / mc

    return f


def rk4_sample(To: float, Fi: float, Ts_hours: float, n_sub: int, p: CSTRParams) -> float:
    """Integrate eq. 75 over one sample with ``n_sub`` RK4 steps (zero-order hold).

    No runaway detection: :class:`CSTRPlant` adds it. Use this inside the
    envelope only (far outside it the temperature can grow by ~1e10 K per
    sample, still finite).

    Parameters
    ----------
    To
        Temperature at the start of the sample, K.
    Fi
        Feed flow rate held over the sample, kg/h.
    Ts_hours
        Sampling interval, h (> 0).
    n_sub
        Number of equal RK4 sub-steps (>= 1).
    p
        Reactor constants.

    Returns
    -------
    float
        Temperature at the end of the sample, K.
    """
    Ts_hours = check_float("Ts_hours", Ts_hours, low=0.0, low_open=True)
    n_sub = check_int("n_sub", n_sub, minimum=1)
    return float(rk4.substeps(held_rhs(Fi, p), float(To), Ts_hours / n_sub, n_sub))


def _log_feed(To: float, p: CSTRParams) -> float:
    """``ln Fi(To)`` of :func:`steady_state_feed`, for root finding (To > Ti)."""
    # ln Fi = ln(k0 V (−ΔH) / Cp) − ΔE / (R To) − ln(To − Ti)
    return math.log(p.k0 * p.V * p.minus_dH / p.Cp) - p.dE / (p.R * To) - math.log(To - p.Ti)


def steady_state_feed(To: float, p: CSTRParams) -> float:
    """Feed that makes ``To`` a steady state of eq. 75 of Katende & Jutan (1996).

    Setting dTo/dt' = 0 in eq. 75:
    ``Fi = k0 V (−ΔH) exp(−ΔE / (R To)) / (Cp (To − Ti))``.

    Parameters
    ----------
    To
        Steady temperature, K; must exceed ``p.Ti`` (an adiabatic exothermic
        reactor is always hotter than its feed).
    p
        Reactor constants.

    Returns
    -------
    float
        Fi, kg/h.
    """
    To = check_float("To", To, low=p.Ti, low_open=True)
    return p.k0 * p.V * p.minus_dH * math.exp(-p.dE / (p.R * To)) / (p.Cp * (To - p.Ti))


def _feed_extrema(p: CSTRParams) -> tuple[float, float]:
    """Both roots of ``(To − Ti) = To² R/ΔE``: the minimum and maximum of Fi(To)."""
    a = p.R / p.dE  # 1/K
    disc = 1.0 - 4.0 * a * p.Ti
    if disc <= 0.0:
        raise ValueError(
            f"Ti: must be < ΔE/(4R) = {p.dE / (4.0 * p.R):g} K for Fi(To) to have a "
            f"minimum, got {p.Ti:g}"
        )
    s = math.sqrt(disc)
    # a To² − To + Ti = 0; the smaller root in the cancellation-free form 2 Ti / (1 + s)
    return 2.0 * p.Ti / (1.0 + s), (1.0 + s) / (2.0 * a)


def feed_minimum(p: CSTRParams) -> tuple[float, float]:
    """Minimum of the steady-state feed Fi(To) (Katende & Jutan 1996, after eq. 75).

    ``d ln Fi / dTo = ΔE / (R To²) − 1 / (To − Ti) = 0`` gives the quadratic
    ``(To − Ti) = To² R/ΔE``; its smaller root is the minimum (the paper:
    To = 478.2 K for Ti = 456 K). The larger root (≈ 9.8e3 K) is a maximum
    of no physical meaning.

    Parameters
    ----------
    p
        Reactor constants; ``Ti < ΔE / (4R)`` for the minimum to exist.

    Returns
    -------
    To_min, Fi_min
        Temperature (K) and feed (kg/h) at the minimum.
    """
    To_min, _ = _feed_extrema(p)
    return To_min, steady_state_feed(To_min, p)


def steady_states(Fi: float, p: CSTRParams) -> tuple[float, float] | None:
    """Stable (lower) and unstable (upper) steady temperatures of eq. 75 for a feed.

    The lower root lies in ``(Ti, To_min]``, the upper in ``[To_min, To_max]``
    where ``To_min``, ``To_max`` are the minimum and maximum of Fi(To) (see
    :func:`feed_minimum`). A third root far above ``To_max`` (≈ 5e10 K for
    Fi = 1e4) is an artefact of the zero-order rate law and is ignored.

    Parameters
    ----------
    Fi
        Feed flow rate, kg/h; finite and at most Fi(To_max) (≈ 1.8e10 kg/h).
    p
        Reactor constants.

    Returns
    -------
    tuple[float, float] or None
        ``(To_stable, To_unstable)`` in K, equal when ``Fi == Fi_min``;
        ``None`` when ``Fi < Fi_min``: no steady state, the reactor runs away.
    """
    To_min, To_max = _feed_extrema(p)
    Fi_min = steady_state_feed(To_min, p)
    Fi_max = steady_state_feed(To_max, p)
    Fi = check_float("Fi", Fi, high=Fi_max)
    if Fi < Fi_min:
        return None
    if Fi == Fi_min:
        return To_min, To_min
    target = math.log(Fi)

    def g(T: float) -> float:
        return _log_feed(T, p) - target

    # Lower bracket: exp(−ΔE/(R To)) >= exp(−ΔE/(R Ti)) for To >= Ti, so
    # Fi(To) >= k0 V (−ΔH) exp(−ΔE/(R Ti)) / (Cp (To − Ti)) >= Fi for To − Ti <= δ.
    delta = p.k0 * p.V * p.minus_dH * math.exp(-p.dE / (p.R * p.Ti)) / (p.Cp * Fi)
    lo = p.Ti + min(delta, 0.5 * (To_min - p.Ti))
    while g(lo) <= 0.0:  # guards rounding only; the bound above already holds
        lo = p.Ti + 0.5 * (lo - p.Ti)
    from scipy.optimize import brentq  # lazily: scipy.optimize costs ~1 s to import

    lower = brentq(g, lo, To_min, xtol=1e-12, rtol=4 * np.finfo(float).eps)
    upper = brentq(g, To_min, To_max, xtol=1e-12, rtol=4 * np.finfo(float).eps)
    return float(lower), float(upper)


class CSTRPlant:
    """The CSTR of eq. 75 sampled with RK4 sub-steps, in physical units.

    ``y = To`` (K), ``u = Fi`` (kg/h), sample ``t = 0, 1, ...``. Each
    :meth:`step` holds Fi over ``Ts_min`` minutes and integrates ``n_sub``
    RK4 steps. After each sub-step the temperature is checked against
    ``envelope``: if it leaves it (or becomes non-finite) the plant stops,
    sets :attr:`runaway` and :attr:`runaway_sample`, and from then on every
    :meth:`step` returns that temperature (``inf`` if non-finite), without
    measurement noise so that it stays outside the envelope.

    Parameters
    ----------
    params
        Reactor constants.
    Ts_min
        Sampling interval, minutes (> 0; ambiguity A11, default 1 min).
    n_sub
        RK4 sub-steps per sample (>= 1). See the module note on step size.
    To0
        Initial temperature, K (A13: the steady state at the first setpoint).
        Must lie inside ``envelope`` and above ``params.Ti`` so that
        :attr:`initial_input` exists.
    noise_std
        Standard deviation of additive Gaussian measurement noise, K (>= 0;
        A18, default none). Drawn from the Generator given to :meth:`reset`,
        one draw per returned sample, and only when ``noise_std > 0``.
    envelope
        ``(low, high)`` in K; the run is unstable outside it (method §13).
    Ti_step
        ``(t0, Ti)``: the feed temperature becomes ``Ti`` K (an unmeasured load step)
        for the sample interval that starts at sample ``t0``, so To(t0 + 1) is the first
        output it moves; None (default): no step.

    Attributes
    ----------
    envelope : tuple[float, float]
        As given, validated.
    runaway : bool
        True once the temperature has left the envelope.
    runaway_sample : int or None
        Sample index t of the first output outside the envelope.
    """

    def __init__(
        self,
        params: CSTRParams = CSTRParams(),
        *,
        Ts_min: float = 1.0,
        n_sub: int = 20,
        To0: float = 473.0,
        noise_std: float = 0.0,
        envelope: tuple[float, float] = (300.0, 600.0),
        Ti_step: tuple[float, float] | None = None,
    ) -> None:
        if not isinstance(params, CSTRParams):
            raise ValueError(f"params: must be a CSTRParams, got {params!r}")
        self.params = params
        self.Ti_step = _check_ti_step(Ti_step)
        self.params_after = params if self.Ti_step is None else replace(params, Ti=self.Ti_step[1])
        self.Ts_min = check_float("Ts_min", Ts_min, low=0.0, low_open=True)
        self.n_sub = check_int("n_sub", n_sub, minimum=1)
        self.noise_std = check_float("noise_std", noise_std, low=0.0)
        self.envelope = check_bounds("envelope", envelope)
        lo, hi = self.envelope
        self.To0 = check_float("To0", To0, low=lo, high=hi)
        if not self.To0 > self.params.Ti:
            raise ValueError(
                f"To0: must be above the feed temperature Ti = {self.params.Ti:g} K "
                f"(no steady state otherwise), got {self.To0:g}"
            )
        self._initial_input = steady_state_feed(self.To0, self.params)
        self._To = self.To0
        self._t = 0
        self._one: CSTRMembers | None = None  # the state of reset() / step()
        self.runaway = False
        self.runaway_sample: int | None = None

    @property
    def state(self) -> float:
        """True (noise-free) temperature To, K."""
        return self._To

    @property
    def t(self) -> int:
        """Index of the last sample returned (0 after :meth:`reset`)."""
        return self._t

    @property
    def initial_input(self) -> float:
        """Steady-state feed at ``To0``, kg/h: the loop's u(−1)."""
        return self._initial_input

    @property
    def y_rest(self) -> float:
        """Output before t = 0 (the reactor at rest at To0), K."""
        return self.To0

    @property
    def u_rest(self) -> float:
        """Input before t = 0 (the steady-state feed at To0), kg/h."""
        return self._initial_input

    def steady_state_input(self, To: float) -> float:
        """Feed (kg/h) that holds ``To`` (K) steady; see :func:`steady_state_feed`."""
        return steady_state_feed(To, self.params)

    def members(
        self, rngs: Sequence[np.random.Generator], samples: int, *, chunk: int | None = None
    ) -> CSTRMembers:
        """S copies of this reactor at To0, member i's noise from ``rngs[i]`` (the loop's form)."""
        return CSTRMembers(self, rngs, samples, chunk=chunk)

    def reset(self, rng: np.random.Generator) -> float:
        """Restore To = To0, take the noise source, return the measured To(0), K."""
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng: must be a numpy.random.Generator, got {rng!r}")
        # one noise draw per returned sample, as it is needed
        self._one = self.members([rng], 1, chunk=1)
        self._To = self.To0
        self._t = 0
        self.runaway = False
        self.runaway_sample = None
        return float(self._one.y0[0])

    def step(self, u: float) -> float:
        """Hold feed ``u`` (kg/h, >= 0) for one sample; return the measured To, K."""
        if self._one is None:
            raise RuntimeError("CSTRPlant.step: call reset(rng) first")
        Fi = check_float("u", u, low=0.0)
        if self.runaway:
            return self._To
        self._t += 1
        y, _ = self._one.step(np.array([Fi]))
        self._To = float(self._one.To[0])
        if self._one.runaway[0]:
            self.runaway = True
            self.runaway_sample = self._t
        return float(y[0])


def input_error(u: float) -> str:
    """Why the reactor refuses the feed ``u`` (the message of its argument check)."""
    try:
        check_float("u", u, low=0.0)
    except ValueError as exc:
        return str(exc)
    return ""


class CSTRMembers:
    """S copies of a :class:`CSTRPlant` advanced at once (eq. 75, RK4 sub-steps, runaway).

    Member i's measurement noise comes from its own Generator (one normal per
    returned sample, in order). After each sub-step a member's temperature is
    checked against the envelope; a member that leaves it stays at the temperature
    where it left (``inf`` if non-finite) and is returned without noise from then on.
    """

    def __init__(
        self,
        plant: CSTRPlant,
        rngs: Sequence[np.random.Generator],
        samples: int,
        *,
        chunk: int | None = None,
    ) -> None:
        self.plant = plant
        self.rngs = check_generators(rngs)
        S = len(self.rngs)
        self.h = plant.Ts_min / MIN_PER_HOUR / plant.n_sub  # RK4 sub-step, h
        self.To = np.full(S, float(plant.To0))
        self.runaway = np.zeros(S, dtype=bool)
        self.noise = NoiseStream(self.rngs, samples, chunk) if plant.noise_std > 0 else None
        self.t = 0
        self.y0 = self._measure()

    def step(
        self, Fi: Array, active: NDArray[np.bool_] | None = None
    ) -> tuple[Array, dict[int, str]]:
        """Hold the feeds ``Fi`` (``(S,)``, kg/h) for one sample; return the measured To
        and, for the active members whose feed the reactor refuses, why."""
        plant = self.plant
        bad = ~(np.isfinite(Fi) & (Fi >= 0.0))
        if active is not None:
            bad &= active
        rejected = {int(i): input_error(float(Fi[i])) for i in np.flatnonzero(bad)}
        step = plant.Ti_step
        p = plant.params if step is None or self.t < step[0] else plant.params_after
        self.t += 1
        lo, hi = plant.envelope
        with np.errstate(all="ignore"):
            if self.To.size == 1:  # one member: the same sub-steps on a number (faster)
                if not self.runaway[0]:
                    guard = self._guard_one(lo, hi)
                    self.To[0] = rk4.substeps(
                        held_rhs(Fi[0], p), self.To[0], self.h, plant.n_sub, guard=guard
                    )
            else:
                out = np.zeros(self.To.shape, dtype=bool)  # left the envelope this sample
                guard = self._guard(~self.runaway, out, lo, hi)
                self.To = rk4.substeps(
                    held_rhs(Fi, p), self.To.copy(), self.h, plant.n_sub, guard=guard
                )
                self.runaway |= out
        return np.where(self.runaway, self.To, self._measure()), rejected

    @staticmethod
    def _guard(live: NDArray[np.bool_], out: NDArray[np.bool_], lo: float, hi: float) -> Guard:
        """The runaway check after each sub-step of the members ``live``: a member that
        leaves ``[lo, hi]`` (non-finite: ``inf``) is marked in ``out`` and stays where it
        left; the others go on."""

        def guard(T: Array, Tn: Array) -> tuple[Array, bool]:
            run = live & ~out  # the members still integrating
            Tn[~np.isfinite(Tn)] = np.inf
            np.logical_or(out, run & ~((Tn >= lo) & (Tn <= hi)), out=out)
            return np.where(run, Tn, T), True  # one that left stays where it left

        return guard

    def _guard_one(self, lo: float, hi: float) -> Guard:
        """:meth:`_guard` for the one member of a batch of one, on a number: it stops
        integrating where it leaves ``[lo, hi]``."""

        def guard(_: float, T: float) -> tuple[float, bool]:
            if not np.isfinite(T):
                T = np.inf
            if not lo <= T <= hi:
                self.runaway[0] = True
                return T, False
            return T, True

        return guard

    def _measure(self) -> Array:
        if self.noise is not None:
            return self.To + self.plant.noise_std * self.noise.at(self.t)
        return self.To.copy()
