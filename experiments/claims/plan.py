"""Which runs the claims need, as typed keys (:mod:`experiments.claims.keys`).

Every grid and case the claims run (the GPC λ sweeps and the "much tuning" variants,
C5's mismatch cases and λ sweep, the disturbance scenarios of
:mod:`experiments.claims.scenarios`; C6's and C7's runs are their modules' ``keys()``), the
key of each run, and the two stages: :func:`plan_stage1` (every run before the best GPC λ is known)
and :func:`plan_stage2` (the variants at the best λ). :mod:`experiments.claims.execute`
runs them. The ``-map`` runs take the tuning map's best tuning from its CSV
(:func:`experiments.claims.inputs.map_best_gpc`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from ..app.io import RESULTS
from ..app.schemas import GPCConfig
from . import good_on_cstr, not_restricted
from .inputs import map_best_gpc
from .keys import RunKey, Settings, Task, Value
from .scenarios import SCENARIOS, Scenario, scenario_key

# --- The runs ----------------------------------------------------------------------------------
# GPC's λ weights Δu²; model 2's static gain dy/du is ≈ 0.7 at y = 1 (u ≈ 2.1), so λ = 100
# weighs a unit input move like an output error of ~7 units: the grid runs from Table 1's
# loose tuning to very heavy penalisation, in decades.
GPC_LAMBDAS = (1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0)
# "After much tuning": at the best λ also the lowest forgetting factor of A9 and the other
# choice of GPC's model orders (A15), alone and together.
OTHER_ORDERS = "plant" if GPCConfig.orders == "selected" else "selected"
GPC_VARIANTS: dict[str, Settings] = {
    "forgetting=0.98": (("estimator.forgetting", 0.98),),
    f"orders={OTHER_ORDERS}": (("controller.orders", OTHER_ORDERS),),
    f"forgetting=0.98,orders={OTHER_ORDERS}": (
        ("estimator.forgetting", 0.98),
        ("controller.orders", OTHER_ORDERS),
    ),
}
NLGPC_LAMBDAS = (1e-4, 1e-3, 1e-2, 0.1, 1.0)  # C5λ, NLGPC's weight on x itself (eq. 33)

# claim → (plant, NLGPC experiment, GPC experiment)
HAMMERSTEIN_PAIRS = {"C2": ("model2", "fig3", "fig4"), "C3": ("model3", "fig5", "fig6")}
# claim → (plant, GPC experiment) of every GPC λ sweep (C4's shows GPC on model 4 at its best λ)
GPC_SWEEPS = {
    "C2": ("model2", "fig4"),
    "C3": ("model3", "fig6"),
    "C4": ("model4", "model4_gpc"),
}

# C5: NLGPC with deliberately wrong model structures (adaptive, the paper's noise).
MISMATCH_CASES: dict[str, tuple[str, RunKey]] = {
    "model3_with_model2_structure": (
        "model 3 plant, nB = [1, 1] (model 2's structure: B_j one degree short)",
        RunKey("fig5", (("controller.model.nB", "[1,1]"),), "c5"),
    ),
    "model2_linear_controller": (
        "model 2 plant, linear controller nB = [1] (no u² term)",
        RunKey("fig3", (("controller.model.nB", "[1]"),), "c5"),
    ),
    "model4_no_bilinear": (
        "model 4 plant, controller without the bilinear term",
        RunKey("fig7", (("controller.model.bilinear", False),), "c5"),
    ),
    "model2_first_order_A": (
        "model 2 plant, nA = 1 (A one order short)",
        RunKey("fig3", (("controller.model.nA", 1),), "c5"),
    ),
    "model4_linear_controller": (
        "model 4 plant, linear controller nB = [1], no bilinear term",
        RunKey(
            "fig7", (("controller.model.nB", "[1]"), ("controller.model.bilinear", False)), "c5"
        ),
    ),
}

NOISE_FREE: tuple[str, Value] = ("plant.noise_var", 0)


def gpc_key(exp: str, lam: float, variant: str = "") -> RunKey:
    """GPC experiment ``exp`` at weight ``lam``, optionally with a :data:`GPC_VARIANTS` entry."""
    extra = GPC_VARIANTS[variant] if variant else ()
    return RunKey(exp, (("controller.lam", float(lam)), *extra))


MAP_GROUP = "map"  # the runs at the tuning map's best tuning (the -map rows)
# "A persistent offset" (C2e-persists, C3e-persists): the best-tuned GPC again with setpoint
# segments PERSIST_PERIOD samples long, eight times the paper's 50, for the start-up and four
# segments (two of each level): an offset still there at their ends is no slow transient.
PERSIST_GROUP = "persist"
PERSIST_PERIOD = 400
PERSIST_SAMPLES = 5 * PERSIST_PERIOD


def persist_key(key: RunKey, noise_free: bool = False, long: bool = True) -> RunKey:
    """GPC run ``key`` in the persistence group: with :data:`PERSIST_PERIOD`-sample segments
    (``long``) or the paper's, with the paper's noise or without (``noise_free``)."""
    extra: Settings = (("period", PERSIST_PERIOD), ("samples", PERSIST_SAMPLES)) if long else ()
    nf: Settings = (NOISE_FREE,) if noise_free else ()
    return RunKey(key.experiment, (*key.settings, *extra, *nf), PERSIST_GROUP)


def map_best_key(claim: str, settings: Settings) -> RunKey:
    """GPC of ``claim`` (C2, C3) at the tuning map's best tuning ``settings``
    (:func:`map_best_settings`)."""
    return RunKey(HAMMERSTEIN_PAIRS[claim][2], settings, MAP_GROUP)


def map_best_settings(claims: Sequence[str], results_dir: Path = RESULTS) -> dict[str, Settings]:
    """Per claim of ``claims`` with ``-map`` rows (C2, C3): the tuning map's best GPC
    tuning on its plant, read from the map's CSV (refuses with one line without it)."""
    which = [c for c in HAMMERSTEIN_PAIRS if c in claims]
    if not which:
        return {}
    best = map_best_gpc(tuple(HAMMERSTEIN_PAIRS[c][0] for c in which), results_dir)
    return {c: best[HAMMERSTEIN_PAIRS[c][0]] for c in which}


def map_key_of(keys: Sequence[RunKey] | Mapping[RunKey, object], claim: str) -> RunKey:
    """The ``-map`` run of ``claim`` among ``keys`` (the one :func:`plan_stage1` planned)."""
    gp = HAMMERSTEIN_PAIRS[claim][2]
    (key,) = [k for k in keys if k.group == MAP_GROUP and k.experiment == gp]
    return key


def mismatch_key(case: str, noise_free: bool = False) -> RunKey:
    """C5 case ``case`` (of :data:`MISMATCH_CASES`), with the paper's noise or without."""
    key = MISMATCH_CASES[case][1]
    return (
        RunKey(key.experiment, (*key.settings, NOISE_FREE), "c5_noise_free") if noise_free else key
    )


def lambda_key(lam: float) -> RunKey:
    """C5λ: NLGPC with the true model (fixed estimator), noise-free, model 1, weight ``lam``."""
    return RunKey(
        "fig1",
        (("estimator", "fixed"), NOISE_FREE, ("controller.lam", float(lam))),
        "c5_lambda",
    )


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


def plan_stage1(
    claims: Sequence[str],
    seeds: Sequence[int],
    disturbances: bool = True,
    results_dir: Path = RESULTS,
) -> list[Task]:
    """Every run the claims need before the best GPC λ is known.

    Every task names every seed; :func:`experiments.claims.execute.execute` runs a
    deterministic one once. ``disturbances``: with C5, also the disturbance rows' runs.
    The ``-map`` runs read the tuning map's best tuning from ``results_dir``
    (:func:`map_best_settings`).
    """
    map_best = map_best_settings(claims, results_dir)
    tasks: dict[RunKey, Task] = {}

    def add(key: RunKey) -> None:
        tasks.setdefault(key, Task(key, tuple(int(s) for s in seeds)))

    if "C1" in claims:
        add(RunKey("fig1"))
        add(RunKey("fig2"))
        add(RunKey("fig1", (NOISE_FREE,)))
        add(RunKey("fig2", (NOISE_FREE,)))
    for c in ("C2", "C3"):
        if c in claims:
            _, nl, gp = HAMMERSTEIN_PAIRS[c]
            add(RunKey(nl))
            for lam in GPC_LAMBDAS:
                add(gpc_key(gp, lam))
            add(map_best_key(c, map_best[c]))
    if "C4" in claims:
        add(RunKey("fig7"))
        for lam in GPC_LAMBDAS:
            add(gpc_key("model4_gpc", lam))
    if "C5" in claims:
        for case in MISMATCH_CASES:
            add(mismatch_key(case))
            add(mismatch_key(case, noise_free=True))
        for lam in NLGPC_LAMBDAS:
            add(lambda_key(lam))
        if disturbances:
            for key in disturbance_keys():
                add(key)
    for key in good_on_cstr.keys() if "C6" in claims else ():
        add(key)
    for key in not_restricted.keys() if "C7" in claims else ():
        add(key)
    return list(tasks.values())


def plan_stage3(
    claims: Sequence[str], seeds: Sequence[int], best: Mapping[str, RunKey]
) -> list[Task]:
    """The persistence runs (C2e-persists and alike): each claim's best-tuned GPC
    (``best[claim]``) and, as ``best[claim + "-map"]``, the tuning map's best, with long
    segments, with and without noise, and noise-free with the paper's segments."""
    tasks: dict[RunKey, Task] = {}
    for c in ("C2", "C3"):
        if c not in claims:
            continue
        for key in (best[c], best[f"{c}-map"]):
            for k in (
                persist_key(key),
                persist_key(key, noise_free=True),
                persist_key(key, noise_free=True, long=False),
            ):
                tasks.setdefault(k, Task(k, tuple(int(s) for s in seeds)))
    return list(tasks.values())


def plan_stage2(
    claims: Sequence[str], seeds: Sequence[int], best_lam: dict[str, float]
) -> list[Task]:
    """The "much tuning" GPC variants at each claim's best λ (``best_lam[claim]``)."""
    tasks = []
    for c in ("C2", "C3"):
        if c in claims:
            gp = HAMMERSTEIN_PAIRS[c][2]
            for variant in GPC_VARIANTS:
                key = gpc_key(gp, best_lam[c], variant)
                tasks.append(Task(key, tuple(int(s) for s in seeds)))
    return tasks
