"""Which runs the claims need, as typed keys, and running them over seeds.

A :class:`RunKey` is one configuration: an experiment preset and the typed
settings on top of it (``controller.lam = 0.01``, ``plant.Ts_min = 2.0`` …).
Its command-line overrides are derived from it, never parsed back: the claim
code reads ``key.get("plant.Ts_min")``. One task is a key and the seeds to run
it with; the worker composes the overrides once and sets ``seed`` on the
experiment once and runs every seed of the task as one batch of the batched
engine (:func:`experiments.app.batch.run_experiment_batch`): member ``s`` is the
single run with ``seed=<s>`` to 1e-9 (tests/test_batch.py; tests/test_claims.py
checks a task's batched records against its single-run records). Every run is
seeded, so the numbers do not depend on ``workers``.

**Deterministic runs once** (method §11). A configuration whose outcome cannot
depend on the seed (:func:`~experiments.claims.records.is_deterministic`: no
equation noise, no measurement noise; nothing else in a run draws from the
seed's Generator) is run with the first seed only and counts as one run
(``n = 1``), whatever seeds its task names: :func:`run_task` applies the rule to
the configuration it composes, so a ledger reading that adds noise to a
noise-free run (A18) gets every seed, and one that removes it gets one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import pandas as pd

from ..app.batch import member_row, run_experiment_batch
from ..app.build import build, run_config
from ..app.compose import compose_config
from ..app.entry import ignore_sigint
from ..app.progress import progress
from ..app.schemas import CSTRConfig, GPCConfig
from .records import config_fields, is_deterministic, run_record

if TYPE_CHECKING:
    from ..studies.disturbances import Scenario

Value = str | int | float | bool


@dataclass(frozen=True)
class RunKey:
    """One configuration the claims run: ``experiment`` and typed ``settings`` on top.

    ``group`` tells runs with the same settings apart by purpose (``"c5"``,
    ``"c7"`` …); it is not an override. An empty ``experiment`` composes the
    primary config with the settings alone (the C7 plants).
    """

    experiment: str
    settings: tuple[tuple[str, Value], ...] = ()
    group: str = ""

    def overrides(self) -> tuple[str, ...]:
        """The command-line overrides that compose this configuration."""
        head = (f"experiment={self.experiment}",) if self.experiment else ()
        return (*head, *(f"{k}={_text(v)}" for k, v in self.settings))

    def get(self, name: str, default: Value | None = None) -> Value | None:
        """The value of setting ``name`` (``default`` if the key does not set it)."""
        return next((v for k, v in self.settings if k == name), default)

    def with_(self, *settings: tuple[str, Value]) -> RunKey:
        """This key with more settings."""
        return RunKey(self.experiment, (*self.settings, *settings), self.group)

    def __str__(self) -> str:
        parts = [self.group] if self.group else []
        parts += [self.experiment] if self.experiment else []
        parts += [f"{k}={_text(v)}" for k, v in self.settings]
        return "/".join(parts)


def _text(v: Value) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


@dataclass(frozen=True)
class Task:
    """One key and the seeds it runs with."""

    key: RunKey
    seeds: tuple[int, ...]


# --- The runs ----------------------------------------------------------------------------------
# GPC's λ weights Δu²; model 2's static gain dy/du is ≈ 0.7 at y = 1 (u ≈ 2.1), so λ = 100
# weighs a unit input move like an output error of ~7 units: the grid runs from Table 1's
# loose tuning to very heavy penalisation, in decades.
GPC_LAMBDAS = (1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0)
# "After much tuning": at the best λ also the lowest forgetting factor of A9 and the other
# choice of GPC's model orders (A15), alone and together.
OTHER_ORDERS = "plant" if GPCConfig.orders == "selected" else "selected"
GPC_VARIANTS: dict[str, tuple[tuple[str, Value], ...]] = {
    "forgetting=0.98": (("estimator.forgetting", 0.98),),
    f"orders={OTHER_ORDERS}": (("controller.orders", OTHER_ORDERS),),
    f"forgetting=0.98,orders={OTHER_ORDERS}": (
        ("estimator.forgetting", 0.98),
        ("controller.orders", OTHER_ORDERS),
    ),
}
# "After much tuning", the wide search: the best GPC tuning of the tuning map
# (results/gpc_best_vs_nlgpc.csv, :mod:`experiments.studies.tuning_map`: 418 tunings of λ, N2, Nu,
# T, forgetting and orders, 20 seeds each) per Hammerstein claim. Copied here so the claims
# do not depend on a study's output; tests/test_claims_map.py fails when the committed map
# names a different best tuning (then update this table and `make results`).
_MAP_BEST = (  # the same best tuning on models 2 and 3
    ("controller.lam", 1.0),
    ("controller.N2", 3),
    ("controller.Nu", 1),
    ("controller.T", "[1,-0.8]"),
    ("controller.orders", "selected"),
    ("estimator.forgetting", 0.98),
)
MAP_BEST_GPC: dict[str, tuple[tuple[str, Value], ...]] = {"C2": _MAP_BEST, "C3": _MAP_BEST}
NLGPC_LAMBDAS = (1e-4, 1e-3, 1e-2, 0.1, 1.0)  # C5λ, NLGPC's weight on x itself (eq. 33)
CSTR_TS = (0.25, 0.5, 1.0, 2.0, 4.0)  # A11 sweep, min ("0.25–4 min")
CSTR_DEAD_ZONES = (0.0, 1e-3, 1e-2)  # A8 sweep: off, the default, ten times the default
# CSTR with measurement noise (A18 switch): σ = 0.1 K, 1 % of the 10 K step, a thermocouple's
# typical resolution; its 10-sample mean has a standard error of 0.03 K, far below 0.5 K.
CSTR_NOISE_STD = 0.1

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

# C7: plants that are not in the paper. With dead time d the horizons of Table 1 are shifted
# by d (N1 = d + 2, N2 = d + 3), so the cost looks at the same part of the response as
# Table 1 does for d = 0 (the text's rule N1 = d + 1, A16, shifted like Table 1's N1 = 2).
# Setpoints stay 0 ↔ 1: each plant reaches y = 1 at a moderate input (|u| < 2), well inside
# the bounds ±100; every static input map is monotone increasing on u >= -1.
_CUSTOM = (("plant", "custom"),)
NEW_PLANTS: dict[str, tuple[str, tuple[tuple[str, Value], ...]]] = {
    "third_order_A": (
        "third-order A (roots 0.9, 0.5, -0.3), quadratic input",
        (
            *_CUSTOM,
            ("plant.A", "[1.0,-1.1,0.03,0.135]"),
            ("plant.B", "[[0.02,0.01],[0.01,0.005]]"),
        ),
    ),
    "cubic_input": (
        "cubic input nonlinearity (n = 3, monotone: b02² < 3 b01 b03)",
        (
            *_CUSTOM,
            ("plant.A", "[1.0,-1.2,0.35]"),
            ("plant.B", "[[0.05,0.02],[0.02,0.01],[0.01,0.004]]"),
        ),
    ),
    "model2_d1": (
        "model 2 with dead time d = 1 (N1 = 3, N2 = 4)",
        (("plant", "model2"), ("plant.d", 1), ("controller.N1", 3), ("controller.N2", 4)),
    ),
    "model3_d2": (
        "model 3 with dead time d = 2 (N1 = 4, N2 = 5)",
        (("plant", "model3"), ("plant.d", 2), ("controller.N1", 4), ("controller.N2", 5)),
    ),
    "high_nB": (
        "nB = 3 on both input powers",
        (
            *_CUSTOM,
            ("plant.A", "[1.0,-1.2,0.35]"),
            ("plant.B", "[[0.03,0.02,0.01,0.005],[0.01,0.005,0.003,0.002]]"),
        ),
    ),
}

NOISE_FREE: tuple[str, Value] = ("plant.noise_var", 0)


def gpc_key(exp: str, lam: float, variant: str = "") -> RunKey:
    """GPC experiment ``exp`` at weight ``lam``, optionally with a :data:`GPC_VARIANTS` entry."""
    extra = GPC_VARIANTS[variant] if variant else ()
    return RunKey(exp, (("controller.lam", float(lam)), *extra))


def map_best_key(claim: str) -> RunKey:
    """GPC of ``claim`` (C2, C3) at the tuning map's best tuning (:data:`MAP_BEST_GPC`)."""
    return RunKey(HAMMERSTEIN_PAIRS[claim][2], MAP_BEST_GPC[claim], "map")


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


def cstr_noise_key(dead_zone: float | None = None) -> RunKey:
    """C6b/C6c: the CSTR with measurement noise, with the default dead zone or ``dead_zone``."""
    key = RunKey("fig8", (("plant.noise_std", CSTR_NOISE_STD),))
    return key if dead_zone is None else key.with_(("estimator.dead_zone", float(dead_zone)))


def cstr_sweep_key(ts: float, dead_zone: float) -> RunKey:
    """C6d/C6e: the noise-free CSTR at sampling interval ``ts`` and dead zone ``dead_zone``.

    The RK4 sub-step stays at the default's (or finer): ``n_sub`` grows with ``ts``.
    """
    h = CSTRConfig.Ts_min / CSTRConfig.n_sub
    n_sub = max(CSTRConfig.n_sub, math.ceil(ts / h - 1e-9))
    return RunKey(
        "fig8",
        (
            ("plant.Ts_min", float(ts)),
            ("plant.n_sub", n_sub),
            ("estimator.dead_zone", float(dead_zone)),
        ),
    )


def new_plant_key(case: str) -> RunKey:
    """C7 case ``case`` (of :data:`NEW_PLANTS`)."""
    return RunKey("", (*NEW_PLANTS[case][1], ("name", f"c7_{case}")), "c7")


DISTURBANCE_GROUP = "dist"
# The GPC the disturbance rows compare with (the tuning of experiments.studies.disturbances)
DISTURBANCE_GPC: dict[str, tuple[tuple[str, Value], ...]] = {
    "model2": (("controller.lam", 1.0),),
    "model3": (("controller.lam", 1.0),),
    "model4": (("controller.lam", 1.0),),
    "cstr": (),
}
DISTURBANCE_NLGPC = {"model2": "fig3", "model3": "fig5", "model4": "fig7", "cstr": "fig8"}


def disturbance_key(sc: Scenario, model: str, controller: str, disturbed: bool = True) -> RunKey:
    """A disturbance scenario's run (``disturbed``) or its reference without the disturbance.

    NLGPC: the model's paper preset; GPC: :data:`DISTURBANCE_GPC` (λ = 1 on models 2–4,
    where Table 1's λ leaves the envelope; Table 1 on the CSTR), as
    :mod:`experiments.studies.disturbances` runs them.
    """
    dist: tuple[tuple[str, Value], ...] = ()
    if disturbed:
        dist = tuple((k, v) for k, v in (o.split("=", 1) for o in sc.overrides))
    length = (("samples", int(sc.samples)),)
    if controller == "nlgpc":
        return RunKey(DISTURBANCE_NLGPC[model], (*length, *dist), DISTURBANCE_GROUP)
    if controller != "gpc":
        raise ValueError(f"controller: must be 'nlgpc' or 'gpc', got {controller!r}")
    head = (("plant", model), ("controller", "gpc"), *DISTURBANCE_GPC[model])
    return RunKey("", (*head, *length, *dist), DISTURBANCE_GROUP)


def disturbance_keys() -> list[RunKey]:
    """Every run of the disturbance rows: per scenario, model and controller, with and
    without the disturbance."""
    from ..studies.disturbances import SCENARIOS

    keys = []
    for sc in SCENARIOS:
        for model in sc.models:
            for ctl in ("nlgpc", "gpc"):
                keys += [disturbance_key(sc, model, ctl, d) for d in (True, False)]
    return list(dict.fromkeys(keys))


def plan_stage1(
    claims: Sequence[str], seeds: Sequence[int], disturbances: bool = True
) -> list[Task]:
    """Every run the claims need before the best GPC λ is known.

    Every task names every seed; :func:`execute` runs a deterministic one once.
    ``disturbances``: with C5, also the disturbance rows' runs.
    """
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
            add(map_best_key(c))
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
    if "C6" in claims:
        add(RunKey("fig8"))  # noise-free (A18): one run stands for every seed
        add(cstr_noise_key())
        add(cstr_noise_key(dead_zone=0.0))
        for ts in CSTR_TS:
            for dz in CSTR_DEAD_ZONES:
                add(cstr_sweep_key(ts, dz))
    if "C7" in claims:
        for case in NEW_PLANTS:
            add(new_plant_key(case))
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


def run_task(task: Task) -> list[dict[str, Any]]:
    """Worker: build the key's experiment once, run all its seeds as one batch (seed order).

    A deterministic configuration (:func:`experiments.claims.records.is_deterministic`)
    runs the first seed only: one run stands for every seed.
    """
    overrides = list(task.key.overrides())
    cfg = compose_config(overrides)
    cfg.seed = int(task.seeds[0])  # the labels' seed; each member's row gets its own
    exp = build(cfg)
    seeds = task.seeds[:1] if is_deterministic(cfg) else task.seeds
    res = run_experiment_batch(exp, seeds)
    fields = config_fields(cfg, exp)  # the same for every seed
    out = []
    for i, s in enumerate(seeds):
        result = res.member(i)
        row = member_row(exp, result)
        row["seed"] = int(s)
        out.append(_record(task, overrides, cfg, result, row, fields))
    return out


def run_task_single(task: Task) -> list[dict[str, Any]]:
    """:func:`run_task` one single run per seed (the reference the batch is tested against)."""
    overrides = list(task.key.overrides())
    cfg = compose_config(overrides)
    out = []
    for s in task.seeds[:1] if is_deterministic(cfg) else task.seeds:
        cfg.seed = int(s)  # run_config never mutates cfg; a copy per seed would cost ~20 ms
        result, row = run_config(cfg)
        out.append(_record(task, overrides, cfg, result, row))
    return out


def _record(
    task: Task,
    overrides: Sequence[str],
    cfg: Any,
    result: Any,
    row: dict[str, Any],
    fields: Any = None,
) -> dict[str, Any]:
    rec: dict[str, Any] = {"key": str(task.key), "overrides": " ".join(overrides)}
    rec.update(run_record(cfg, result, row, fields))
    return rec


def execute(tasks: Sequence[Task], workers: int) -> dict[RunKey, pd.DataFrame]:
    """Run every task; the records of each key in seed order, whatever ``workers`` is.

    A deterministic task runs its first seed only (:func:`run_task`).
    """
    if workers < 1:
        raise ValueError(f"workers: must be >= 1, got {workers}")
    if not tasks:
        return {}
    # Longest tasks (most seeds) first, so that the workers finish together; the records
    # go back to the tasks' own order, so nothing downstream sees the schedule.
    order = sorted(range(len(tasks)), key=lambda i: -len(tasks[i].seeds))
    if workers == 1:
        done = [run_task(tasks[i]) for i in order]
    else:
        with ProcessPoolExecutor(max_workers=workers, initializer=ignore_sigint) as pool:
            done = list(
                progress(
                    pool.map(run_task, [tasks[i] for i in order]),
                    total=len(order),
                    desc="claims: configs run",
                )
            )
    results: list[list[dict[str, Any]]] = [[] for _ in tasks]
    for i, recs in zip(order, done, strict=True):
        results[i] = recs
    return {t.key: pd.DataFrame(recs) for t, recs in zip(tasks, results, strict=True)}
