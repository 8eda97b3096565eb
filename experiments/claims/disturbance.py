"""The disturbance sub-claims (C5 beyond model error) as rows of ``claims.csv``.

:mod:`experiments.studies.disturbances` draws each scenario (:mod:`experiments.claims.scenarios`)
over a few seeds; the claims table judges the same scenarios with its one verdict rule
(:mod:`experiments.claims.verdict`, ``rule = fraction``: one pass/fail per seed)
over the claims' seeds, as part of :func:`experiments.claims.evaluate_claims`
(its runs are :func:`experiments.claims.plan.disturbance_keys`, so every ledger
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

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .scenarios import GPC_SETTINGS, SCENARIOS, Scenario

if TYPE_CHECKING:
    import pandas as pd

    from .analysis import Analysis, Taus
    from .keys import RunKey
    from .rows import Evidence

FLOOR_GRID = 20001  # constant inputs per bound interval of the steady-state map


def row_id(sc: Scenario, model: str, controller: str = "nlgpc") -> str:
    """``C5-load-model2`` (NLGPC), ``C5-load-model2-gpc``: the scenario's tag and the model."""
    tag = sc.claim.split(":", 1)[0]
    if sc.name.startswith("drift_"):
        tag += "-" + sc.name.removeprefix("drift_")
    return f"{tag}-{model}" + ("" if controller == "nlgpc" else f"-{controller}")


def model_label(model: str) -> str:
    """``model2`` → ``model 2`` (as the claims table writes it), ``cstr`` → ``CSTR``."""
    return "CSTR" if model == "cstr" else model.replace("model", "model ")


def gpc_label(model: str) -> str:
    """The GPC tuning of the comparison: ``λ = 1`` or ``Table 1's tuning``."""
    names = {"controller.lam": "λ"}
    return ", ".join(f"{names[k]} = {v:g}" for k, v in GPC_SETTINGS[model]) or "Table 1's tuning"


def judge(
    off: np.ndarray, unstable: np.ndarray, unstable_ref: np.ndarray, tau: float
) -> np.ndarray:
    """Per counted seed: passed (stable, offset after ≤ ``tau``); seeds unstable without
    the disturbance are left out."""
    keep = ~unstable_ref
    ok = ~unstable & np.isfinite(off) & (off <= tau)
    return ok[keep]


# --- The floor: what no input within the bounds can remove ---------------------------------


def reachable(exp: Any, t: int) -> tuple[float, float]:
    """``(lowest, highest)`` steady-state output (plant units) that a constant input within
    the bounds reaches at sample ``t`` of the built experiment ``exp``, with the
    disturbance as it is at ``t`` (an output step added, B₂ drifted, the CSTR's new Ti).

    Difference-equation plants: ``y_ss(u) = Σ B_j(1) u^j / (A(1) − B_bl(1) u)`` over a grid
    of :data:`FLOOR_GRID` inputs, keeping the inputs whose frozen-input dynamics are stable
    (the bilinear term moves the poles); the CSTR: the stable (lower) steady temperature of
    :func:`nlgpc.plants.cstr.steady_states` over the feed bounds.
    """
    lo, hi = exp.bounds  # plant units
    if hasattr(exp.plant, "Ti_step"):
        return _cstr_reachable(exp.plant, lo, hi, t)
    return _hammerstein_reachable(exp.plant, lo, hi, t)


def _hammerstein_reachable(plant: Any, lo: float, hi: float, t: int) -> tuple[float, float]:
    s = plant.structure
    A, Bs, Bbl = s.split(plant.theta_at(t))
    b = [float(np.sum(Bj)) for Bj in Bs]
    a1 = float(np.sum(A))
    bl = 0.0 if Bbl is None else float(np.sum(Bbl))

    def y_ss(u: np.ndarray | float) -> np.ndarray | float:
        num = sum(bj * np.power(u, j) for j, bj in enumerate(b, start=1))
        with np.errstate(divide="ignore", invalid="ignore"):
            return num / (a1 - bl * u)

    u = np.linspace(lo, hi, FLOOR_GRID)
    y = np.asarray(y_ss(u), dtype=float)
    stable = np.isfinite(y)
    if Bbl is not None:
        # frozen input u: A(q) y − u q^-ℓ B_bl(q) y = …; the poles of that polynomial
        n = max(A.size, s.lag + Bbl.size + 1)
        poly = np.zeros((u.size, n))
        poly[:, : A.size] = A
        poly[:, s.lag + 1 : s.lag + 1 + Bbl.size] -= u[:, None] * Bbl[None, :]
        comp = np.zeros((u.size, n - 1, n - 1))
        comp[:, 0, :] = -poly[:, 1:]
        if n > 2:
            comp[:, 1:, :-1] = np.eye(n - 2)
        stable &= np.all(np.abs(np.linalg.eigvals(comp)) < 1.0, axis=1)
    idx = np.flatnonzero(stable)
    ext = []
    for pick, sign in ((np.argmin, 1.0), (np.argmax, -1.0)):
        i = int(idx[pick(y[idx])])
        a, c = u[max(i - 1, 0)], u[min(i + 1, u.size - 1)]
        if stable[max(i - 1, 0)] and stable[min(i + 1, u.size - 1)] and c > a:
            from scipy.optimize import minimize_scalar

            r = minimize_scalar(
                lambda v, k=sign: k * float(y_ss(v)),
                bounds=(a, c),
                method="bounded",
                options={"xatol": 1e-12},
            )
            ext.append(min(float(y[i]) * sign, float(r.fun)) * sign)
        else:
            ext.append(float(y[i]))
    load = plant.load_step
    shift = load[1] if load is not None and t >= load[0] else 0.0
    return ext[0] + shift, ext[1] + shift


def _cstr_reachable(plant: Any, lo: float, hi: float, t: int) -> tuple[float, float]:
    from nlgpc.plants.cstr import steady_states

    after = plant.Ti_step is not None and t >= plant.Ti_step[0]
    p = plant.params_after if after else plant.params
    temps = []
    for fi in np.linspace(lo, hi, 401):
        ss = steady_states(float(fi), p)
        if ss is not None:
            temps.append(ss[0])
    if not temps:
        return math.inf, -math.inf  # no steady state in bounds: every offset is beyond reach
    return float(min(temps)), float(max(temps))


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


def _aligned(dist: pd.DataFrame, ref: pd.DataFrame) -> tuple[pd.DataFrame, np.ndarray]:
    """``dist``'s rows and, per row, whether the same seed was unstable without it."""
    ref_unst = dict(zip(ref["seed"], ref["unstable"].astype(bool), strict=True))
    unst = np.array([ref_unst.get(s, ref_unst[next(iter(ref_unst))]) for s in dist["seed"]])
    return dist, unst


def disturbance_evidence(
    frames: dict[RunKey, pd.DataFrame], analysis: Analysis, taus: Taus
) -> dict[str, Evidence]:
    """Every disturbance row's :class:`~experiments.claims.rows.Evidence` (NLGPC and GPC)."""
    from .analysis import FLOOR, max_offsets
    from .plan import disturbance_key
    from .rows import Evidence, quantile

    out: dict[str, Evidence] = {}
    for sc in SCENARIOS:
        for model in sc.models:
            per_ctl = {}
            for ctl in ("nlgpc", "gpc"):
                key = disturbance_key(sc, model, ctl)
                dist, ref_unst = _aligned(
                    frames[key], frames[disturbance_key(sc, model, ctl, False)]
                )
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
                )
            for ctl, other in (("nlgpc", "gpc"), ("gpc", "nlgpc")):
                det, vals, stable, tau, facts = per_ctl[ctl]
                facts = {
                    **facts,
                    "other": f"GPC ({gpc_label(model)})" if other == "gpc" else "NLGPC",
                    "median_other": quantile(list(per_ctl[other][1]), 0.5),
                }
                out[row_id(sc, model, ctl)] = Evidence(
                    vals, stable, tau, tau, facts, deterministic=det
                )
    return out
