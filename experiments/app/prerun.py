"""What a run says before it starts: legal settings that cannot do what they seem to ask.

One line each, and the run goes on (:func:`plant_warnings`, :func:`tuning_warnings`): a
setpoint no constant input within ``plant.u_bounds`` holds in steady state
(:func:`experiments.app.steady.reachable`; for the CSTR the feed it needs, and a setpoint
on the open-loop unstable branch), a zero steady-state gain, a disturbance that starts
after the last sample. :func:`plant_label` names a paper plant whose defining parameters
were changed, ``model1 (modified: A)``, so that no row calls it the paper's.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from omegaconf import DictConfig

from nlgpc.metrics import OffsetWindow
from nlgpc.plants import PAPER_MODELS
from nlgpc.plants.cstr import feed_minimum
from nlgpc.structure import ModelStructure

from .schemas import CSTRConfig
from .steady import reachable
from .validate import setpoints_key

HAMMERSTEIN_PARAMS = ("A", "B", "B_bl", "bilinear_lag", "d")  # what defines a paper model
CSTR_PARAMS = ("Ti",)  # the CSTR's configurable constant of Table 2 (the others are fixed)
REACH_TOL = 1e-6  # relative slack on the reachable range (its extremes are found numerically)


def _floats(v: Any) -> Any:
    if v is None:
        return None
    if isinstance(v, list | tuple) or (hasattr(v, "__len__") and not isinstance(v, str)):
        return [_floats(x) for x in v]
    return float(v)


def modified_params(pc: DictConfig) -> list[str]:
    """The defining parameters of a paper plant (``plant.name``) that differ from the paper's."""
    if pc.kind == "cstr":
        default = CSTRConfig()
        return [k for k in CSTR_PARAMS if float(pc[k]) != float(getattr(default, k))]
    paper = PAPER_MODELS.get(str(pc.name))
    if paper is None:
        return []
    out = []
    for k in HAMMERSTEIN_PARAMS:
        mine = pc[k]
        mine = [b if isinstance(b, list) else [b] for b in _floats(mine)] if k == "B" else mine
        theirs = paper.get("lag" if k == "bilinear_lag" else k, 0)
        if k == "B":
            theirs = [list(map(float, b)) for b in theirs]
        if _floats(mine) != _floats(theirs):
            out.append(k)
    return out


def plant_label(pc: DictConfig) -> str:
    """``plant.name``, or ``model1 (modified: A)`` for a paper plant with changed parameters."""
    changed = modified_params(pc)
    return f"{pc.name} (modified: {', '.join(changed)})" if changed else str(pc.name)


def plant_warnings(cfg: DictConfig, exp: Any) -> list[str]:
    """The warnings of the module's docstring for the built experiment ``exp`` of ``cfg``."""
    return [*_event_warnings(cfg), *_steady_state_warnings(cfg, exp)]


def _event_warnings(cfg: DictConfig) -> list[str]:
    pc, n = cfg.plant, int(cfg.samples)
    last = f"the run's last sample is {n - 1} (samples = {n})"
    out = []
    for key in ("load_step", "Ti_step"):
        ev = pc.get(key)
        if ev is not None and int(ev[0]) >= n:
            out.append(f"plant.{key}: starts at sample {int(ev[0])}, but {last}: it never acts")
    drift = pc.get("drift")
    if drift is not None:
        t0, t1 = int(drift[0]), int(drift[1])
        if t0 >= n:
            out.append(f"plant.drift: starts at sample {t0}, but {last}: it never acts")
        elif t1 > n - 1:
            out.append(
                f"plant.drift: ramps until sample {t1}, but {last}: the run sees only part of it"
            )
    return out


def _steady_state_warnings(cfg: DictConfig, exp: Any) -> list[str]:
    pc = cfg.plant
    levels = sorted({float(v) for v in exp.w})
    lo_u, hi_u = exp.bounds
    bounds = f"plant.u_bounds [{lo_u:g}, {hi_u:g}]"
    out = []
    if pc.kind == "user":
        return []  # a user's plant: its steady states are not known here
    if pc.kind == "hammerstein":
        s = exp.plant.structure
        A, Bs, Bbl = s.split(exp.plant.theta)
        if all(float(np.sum(Bj)) == 0.0 for Bj in Bs):
            return [
                "plant.B: every B_j(1) = 0, a zero steady-state gain: no input moves the "
                "output's steady state, so a setpoint other than 0 is never held"
            ]
        if float(np.sum(A)) == 0.0 and Bbl is None:
            return []  # an integrator: its steady state is wherever the input balances to 0
    lo, hi = reachable(exp, 0)
    if not lo <= hi:
        return [
            f"plant.u_bounds: no constant input within {bounds} holds a stable steady state, "
            "so no setpoint is held"
        ]
    slack = REACH_TOL * max(1.0, abs(lo), abs(hi))
    for v in levels:
        if lo - slack <= v <= hi + slack:
            continue
        need = ""
        if pc.kind == "cstr" and v > float(exp.plant.params.Ti):
            fi = exp.plant.steady_state_input(v)
            need = f" (holding {v:g} K needs Fi = {fi:,.0f} kg/h)"
        out.append(
            f"{setpoints_key(cfg)}: {v:g} cannot be held in steady state with {bounds}: "
            f"a constant input there holds the output within [{lo:.4g}, {hi:.4g}]{need}"
        )
    if pc.kind == "cstr":
        To_min, _ = feed_minimum(exp.plant.params)
        for v in levels:
            if v > To_min and math.isfinite(v):
                out.append(
                    f"{setpoints_key(cfg)}: {v:g} K lies above {To_min:.1f} K, the temperature "
                    "of the minimum feed, on the reactor's open-loop unstable branch: the run "
                    f"risks a runaway (the envelope ends at {float(exp.plant.envelope[1]):g} K)"
                )
    return out


def tuning_warnings(
    cfg: DictConfig, s: ModelStructure, w: np.ndarray, envelope: tuple[float, float]
) -> list[str]:
    """Legal but suspicious settings, said before the run (method §6, §13)."""
    cc = cfg.controller
    out = []
    if s.d + 1 > cc.N1:
        out.append(
            f"controller.N1 = {cc.N1} < d + 1 = {s.d + 1}: the first {s.d + 1 - cc.N1} "
            "predicted output(s) cannot be moved by the input (a constant in the cost)"
        )
    window = OffsetWindow.for_loop(cc.N2, s.d, cc.preview)
    if window.span(0, cfg.period, 2 * cfg.period) is None:
        need = window.lead + window.settle + window.length
        out.append(
            f"controller.N2 = {cc.N2} with period = {cfg.period}: a segment needs {need} samples "
            "for a steady offset window (settling, window, preview lead), so only the last "
            "segment's offset is measured and the status cannot be ok"
        )
    lo, hi = envelope
    outside = sorted({float(v) for v in w if not lo <= v <= hi})
    if outside:
        out.append(
            f"{setpoints_key(cfg)}: {outside} lie outside the plant's envelope [{lo:g}, {hi:g}]: "
            "the output cannot reach them without the run being stopped as unstable"
        )
    return out
