"""The unmeasured disturbances (C5 beyond model error) as data: each scenario and the two
controllers it is run with.

One definition for the two places that use them: the claims table judges each
(scenario, model, controller) over the claims' seeds (:mod:`experiments.claims.disturbance`,
rows ``C5-load-model2`` …), and :mod:`experiments.studies.disturbances` draws the same
configurations over a few seeds. "After" is every setpoint segment that starts at or
after the first setpoint change once the disturbance has reached its final value.

GPC runs at Table 1's tuning where that is stable (the CSTR) and at the heavily
penalised λ = 1 on models 2–4, where Table 1's λ = 1e-4 leaves the envelope within a
few samples (results/yardsticks.csv); NLGPC at each model's paper preset.
"""

from __future__ import annotations

from dataclasses import dataclass

from .keys import RunKey, Settings

NLGPC_PRESET = {"model2": "fig3", "model3": "fig5", "model4": "fig7", "cstr": "fig8"}
GPC_SETTINGS: dict[str, Settings] = {  # λ = 1 on models 2–4 (module docstring)
    "model2": (("controller.lam", 1.0),),
    "model3": (("controller.lam", 1.0),),
    "model4": (("controller.lam", 1.0),),
    "cstr": (),
}
CONTROLLERS = ("nlgpc", "gpc")  # the sub-claim's controller first, then the comparison


@dataclass(frozen=True)
class Scenario:
    """One disturbance: its config overrides, the run length and where "after" starts."""

    name: str
    claim: str
    models: tuple[str, ...]
    overrides: tuple[str, ...]
    samples: int
    after: int


DE_MODELS = ("model2", "model3", "model4")
SCENARIOS = (
    Scenario(
        "load_step",
        "C5-load: NLGPC removes the offset after an unmeasured output step",
        DE_MODELS,
        ("plant.load_step=[125,0.2]",),
        250,
        150,
    ),
    Scenario(
        "drift_up",
        "C5-drift: NLGPC recovers (no offset) after B_2 drifts to 1.5x",
        DE_MODELS,
        ("plant.drift=[50,200,1.5]",),
        300,
        200,
    ),
    Scenario(
        "drift_down",
        "C5-drift: NLGPC recovers (no offset) after B_2 drifts to 0.5x",
        DE_MODELS,
        ("plant.drift=[50,200,0.5]",),
        300,
        200,
    ),
    Scenario(
        "Ti_step",
        "C5-Ti: NLGPC removes the offset after a feed-temperature step (CSTR)",
        ("cstr",),
        ("plant.Ti_step=[125,458.0]",),
        250,
        150,
    ),
)


# --- The rows' names (one per scenario, model and controller) ------------------------------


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


def base_key(model: str, controller: str, samples: int, group: str = "") -> RunKey:
    """The undisturbed configuration of ``controller`` on ``model``, ``samples`` long."""
    length = (("samples", int(samples)),)
    if controller == "nlgpc":
        return RunKey(NLGPC_PRESET[model], length, group)
    if controller != "gpc":
        raise ValueError(f"controller: must be 'nlgpc' or 'gpc', got {controller!r}")
    head = (("plant", model), ("controller", "gpc"), *GPC_SETTINGS[model])
    return RunKey("", (*head, *length), group)


def scenario_key(
    sc: Scenario, model: str, controller: str, disturbed: bool = True, group: str = ""
) -> RunKey:
    """Scenario ``sc``'s run of ``controller`` on ``model`` (``disturbed``) or its reference
    without the disturbance."""
    key = base_key(model, controller, sc.samples, group)
    if not disturbed:
        return key
    return key.with_(*((k, v) for k, v in (o.split("=", 1) for o in sc.overrides)))
