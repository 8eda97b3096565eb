"""The events a mechanism leaves in a run, counted for the causes
(:mod:`experiments.studies.causes`): u at the vertex of the estimated polynomial, input
moves that reverse, offset windows still decaying, the offsets after a disturbance."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from nlgpc.loop import Result
from nlgpc.metrics import OffsetWindow, segment_offsets, segments


def at_vertex(r: Result, exp: Any, first: int) -> int:
    """Samples from ``first`` on with u at the vertex of the estimated quadratic x(u)
    (c1 + 2 c2 u = 0, c1 = b̂1_0 + b̂l_0 y(t − ℓ), c2 = b̂2_0): the gain-sign rule's x clip
    at the bottom of the admissible branch (method §7)."""
    names = r.param_names
    if "b2_0" not in names:
        return 0
    th = r.theta
    c1 = th[:, names.index("b1_0")].copy()
    if "bl_0" in names:
        lag = exp.controller.structure.lag
        yc = exp.scaling.y_to(r.y)
        past = np.concatenate([np.full(lag, yc[0]), yc])[: yc.size] if lag else yc
        c1 = c1 + th[:, names.index("bl_0")] * past
    c2 = th[:, names.index("b2_0")]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = -c1 / (2.0 * c2)
    uc = exp.scaling.u_to(r.u)
    hit = np.abs(uc - uv) <= 1e-7 * (1.0 + np.abs(uv))
    return int(np.sum(hit[first:]))


def reversals(r: Result, first: int) -> float:
    """Fraction of the input's moves from ``first`` on that reverse the previous one."""
    du = np.diff(r.u[first:])
    du = du[du != 0]
    if du.size < 2:
        return math.nan
    return float(np.mean(np.sign(du[1:]) != np.sign(du[:-1])))


def decaying_windows(r: Result, first: int) -> tuple[int, int]:
    """``(decaying, measured)``: offset windows from ``first`` on in which the error's
    least-squares trend points toward zero (a transient still decaying; noise alone: half)."""
    win = OffsetWindow.of(r)
    e = r.w - r.y
    n_dec = n = 0
    for start, end in segments(r.w):
        if start < first:
            continue
        span = win.span(start, end, r.samples)
        if span is None:
            continue
        seg = e[span[0] : span[1]]
        slope = np.polyfit(np.arange(seg.size), seg, 1)[0]
        n += 1
        n_dec += bool(slope * seg.mean() < 0)
    return n_dec, n


def offsets_after(r: Result, first: int, level: float | None = None) -> float:
    """Largest |offset| of the segments from ``first`` on (only those at ``level`` if
    given); inf if unstable, NaN if none is measured."""
    if r.unstable:
        return math.inf
    so = segment_offsets(r.w - r.y, r.w, r.samples, OffsetWindow.of(r), first=first)
    offs = [abs(o) for s, o in so if level is None or r.w[s] == level]
    return max(offs) if offs else math.nan


def med(x: Sequence[float]) -> float:
    v = np.asarray([a for a in x if not math.isnan(a)], dtype=float)
    return float(np.median(v)) if v.size else math.nan


def fmt(v: float) -> str:
    if isinstance(v, int | np.integer):
        return str(int(v))
    if math.isnan(v):
        return "n/a"
    if float(v).is_integer() and abs(v) < 1e6:
        return str(int(v))
    return f"{v:.3g}"
