"""The disturbance sub-claims (C5 beyond model error) as rows of ``claims.csv``.

:mod:`experiments.studies.disturbances` draws each scenario (:mod:`experiments.claims.scenarios`)
over a few seeds; the claims table judges the same scenarios with its one verdict rule
(:mod:`experiments.claims.verdict`, ``rule = fraction``: one pass/fail per seed)
over the claims' seeds, as part of :func:`experiments.claims.evaluate_claims`
(its runs are :func:`disturbance_keys`, so every ledger
reading of the multiverse reaches them too). Per scenario and model there are
two rows, the same test for both controllers: NLGPC's (``C5-load-model2``) and
GPC's (``C5-load-model2-gpc``, GPC at the tuning of
:data:`experiments.claims.scenarios.GPC_SETTINGS`). Neither is counted; the statements start with
"Beyond the paper:".

A seed passes if its run stays stable with the disturbance and, over the
setpoint segments after the disturbance, the largest |offset| beyond the
segment's *floor* is at most τ (:class:`experiments.claims.analysis.Taus`). The
floor (:func:`floors`) is the smallest steady-state offset that any constant
input within the bounds can reach after the disturbance, from the plant's
noise-free steady-state map on its stable branch (X4 of method §11.1; the
multiverse also judges against zero): on model 2 the steady output has its
minimum near −0.146, so after a +0.2 output step no input brings y below about
0.054 at w = 0. A seed that is unstable without the disturbance too is left out
of ``n`` (it says nothing about the disturbance); with none left the row is not
testable. A noise-free scenario (the CSTR's) is one run, ``n = 1``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from .analysis import FLOOR, Analysis, Taus, max_offsets, measured_windows, window_noise
from .keys import RunKey
from .power import OFFSET_WITHIN, Noise
from .rows import Evidence, quantile
from .scenarios import SCENARIOS, Scenario, gpc_label, row_id, scenario_key

if TYPE_CHECKING:
    import pandas as pd


# --- The runs -------------------------------------------------------------------------------
DISTURBANCE_GROUP = "dist"


def disturbance_key(sc: Scenario, model: str, controller: str, disturbed: bool = True) -> RunKey:
    """A disturbance scenario's run (``disturbed``) or its reference without the disturbance
    (:func:`experiments.claims.scenarios.scenario_key`, filed under the disturbance rows'
    group)."""
    return scenario_key(sc, model, controller, disturbed, DISTURBANCE_GROUP)


def disturbance_keys() -> list[RunKey]:
    """Every run of the disturbance rows: per scenario, model and controller, with and
    without the disturbance."""
    keys = []
    for sc in SCENARIOS:
        for model in sc.models:
            for ctl in ("nlgpc", "gpc"):
                keys += [disturbance_key(sc, model, ctl, d) for d in (True, False)]
    return list(dict.fromkeys(keys))


# --- The floor: what no input within the bounds can remove ---------------------------------
# (experiments.app.steady.reachable, whose runs warn of a setpoint beyond reach before they start)


def floor_of(reach: tuple[float, float]) -> Callable[[float], float]:
    """The floor of a setpoint level: its distance to the reachable outputs (0 inside)."""
    lo, hi = reach

    def floor(level: float) -> float:
        return max(0.0, lo - level, level - hi)

    return floor


def floors(runs: pd.DataFrame) -> Callable[[float], float]:
    """The floor per setpoint level for the runs of one disturbed configuration: from the
    outputs reachable at its end, where the disturbance has its final value (recorded by
    :func:`experiments.claims.records.config_fields` under the reading it ran with)."""
    return floor_of((float(runs["reach_lo"].iloc[0]), float(runs["reach_hi"].iloc[0])))


# --- Evidence ---------------------------------------------------------------------------------


def _unstable_ref(dist: pd.DataFrame, ref: pd.DataFrame) -> np.ndarray:
    """Per row of ``dist``: whether the same seed was unstable without the disturbance."""
    ref_unst = dict(zip(ref["seed"], ref["unstable"].astype(bool), strict=True))
    return np.array([ref_unst.get(s, ref_unst[next(iter(ref_unst))]) for s in dist["seed"]])


def disturbance_evidence(
    frames: dict[RunKey, pd.DataFrame], analysis: Analysis, taus: Taus
) -> dict[str, Evidence]:
    """Every disturbance row's :class:`~experiments.claims.rows.Evidence` (NLGPC and GPC)."""
    out: dict[str, Evidence] = {}
    for sc in SCENARIOS:
        for model in sc.models:
            per_ctl = {}
            for ctl in ("nlgpc", "gpc"):
                key = disturbance_key(sc, model, ctl)
                dist = frames[key]
                ref_unst = _unstable_ref(dist, frames[disturbance_key(sc, model, ctl, False)])
                floor = floors(frames[key])
                use = floor if analysis.floor == FLOOR else None
                vals = max_offsets(dist, analysis, first=sc.after, floor=use)
                raw = max_offsets(dist, analysis, first=sc.after)
                keep = ~ref_unst
                levels = sorted(
                    {lev for segs in dist["segs"] for s, lev, _ in segs if s >= sc.after}
                )
                fl = {lev: floor(lev) for lev in levels}
                note = ""
                if analysis.floor == FLOOR and any(v > 0 for v in fl.values()):
                    note = (
                        " of the floor ("
                        + ", ".join(f"w = {lev:g}: {f:.3g}" for lev, f in fl.items() if f > 0)
                        + ", the smallest offset any input in bounds reaches)"
                    )
                det = bool(dist["deterministic"].all())
                noise = Noise(
                    OFFSET_WITHIN,
                    window_noise(dist, analysis),
                    measured_windows(dist, analysis, first=sc.after),
                )
                per_ctl[ctl] = (
                    det,
                    vals[keep],
                    ~dist["unstable"].astype(bool).to_numpy()[keep],
                    taus(dist),
                    {
                        "after": sc.after,
                        "beyond_floor": " beyond the floor" if use is not None else "",
                        "floor_note": note,
                        "n_left_out": int(ref_unst.sum()),
                        "median_raw": quantile(list(raw[keep]), 0.5),
                        "floor_max": max(fl.values(), default=0.0),
                    },
                    noise,
                )
            for ctl, other in (("nlgpc", "gpc"), ("gpc", "nlgpc")):
                det, vals, stable, tau, facts, noise = per_ctl[ctl]
                facts = {
                    **facts,
                    "other": f"GPC ({gpc_label(model)})" if other == "gpc" else "NLGPC",
                    "median_other": quantile(list(per_ctl[other][1]), 0.5),
                }
                out[row_id(sc, model, ctl)] = Evidence(
                    vals, stable, tau, tau, facts, deterministic=det, noise=noise
                )
    return out
