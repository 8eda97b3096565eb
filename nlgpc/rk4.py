"""The classical fourth-order Runge–Kutta method, the one integrator of the package.

For ``dx/dt = f(x)`` (the input held over the step: zero-order hold) one step of
length ``h`` is (Runge 1895, Kutta 1901; Hairer, Nørsett & Wanner, *Solving Ordinary
Differential Equations I*, 2nd ed., 1993, §II.1, Table 1.2 "the" Runge–Kutta method)::

    k1 = f(x)
    k2 = f(x + h/2 k1)
    k3 = f(x + h/2 k2)
    k4 = f(x + h k3)
    x⁺ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)

with local error O(h⁵) and global error O(h⁴). :func:`substeps` takes ``n`` such steps
over one sample (``h = Ts / n``): the CSTR of eq. 75 (every member of a batch at once,
or one temperature), its adjoint's forward pass and the example plants all sample
through it. The operations run in the order written above, so every caller gets the
same floats.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np

State = TypeVar("State", float, np.ndarray)  # a number, or an array (one per member)
Guard = Callable[[State, State], tuple[State, bool]]


def step(f: Callable[[State], State], x: State, h: float) -> State:
    """One classical RK4 step of ``dx/dt = f(x)`` from ``x`` over ``h`` (module docstring).

    Parameters
    ----------
    f
        Right-hand side, the input held (a closure over it).
    x
        State at the start of the step (a number or an array; ``f`` acts elementwise
        on arrays of members).
    h
        Step length, in the time unit of ``f`` (not checked: hot path).

    Returns
    -------
    float or ndarray
        The state at the end of the step.
    """
    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    # x + h/6 (k1 + 2 k2 + 2 k3 + k4)
    return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def substeps(
    f: Callable[[State], State],
    x: State,
    h: float,
    n: int,
    *,
    guard: Guard | None = None,
    tape: np.ndarray | None = None,
) -> State:
    """``n`` RK4 :func:`step` s of length ``h`` from ``x``: one sample under zero-order hold.

    Parameters
    ----------
    f, h
        As :func:`step`.
    x
        State at the start of the sample.
    n
        Number of sub-steps (>= 1; not checked).
    guard
        Called after each sub-step as ``guard(x_before, x_after)``; returns the state to
        go on from and whether to go on (False: the remaining sub-steps are skipped).
        The CSTR's runaway check (it freezes a member that leaves the envelope).
    tape
        If given, ``tape[s]`` receives the state at the start of sub-step ``s`` (the
        adjoint's record of the forward pass).

    Returns
    -------
    float or ndarray
        The state at the end of the sample (or where ``guard`` stopped).
    """
    for s in range(n):
        if tape is not None:
            tape[s] = x
        after = step(f, x, h)
        if guard is None:
            x = after
            continue
        x, go_on = guard(x, after)
        if not go_on:
            break
    return x
