"""Structured-config schemas: the one description of every key of `configs/` (Hydra ConfigStore).

Each YAML file of a group extends the schema registered for that group
(``defaults: [hammerstein_schema, _self_]``), so an unknown key or a value of
the wrong type fails at composition, before anything is simulated. A key's type is its
annotation, where it applies is the schema that declares it (``controller.maxiter``: only
``controller=nmpc``), and what it allows beyond its type (a range, a set of values) is its
field's ``metadata["check"]`` (:func:`allows`), which :func:`experiments.app.validate.check_config`
applies in one pass. Each switch that settles an ambiguity of the paper names its ledger id
(method §12).
"""

from __future__ import annotations

import math
import os
import secrets
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from functools import partial
from typing import Any

from omegaconf import MISSING, OmegaConf

from nlgpc.validation import check_bounds, check_choice, check_int, check_lam

# A12: the CSTR controller's units (plant.scaling; the map is nlgpc.loop.Scaling): deviation
# (y = To − 473 K, u = (Fi − 1e4)/1e4) or raw (K and kg/h)
ControllerUnits = StrEnum("ControllerUnits", ["deviation", "raw"])
# A6: the NLGPC predictor: eq. 12–22 with the measured past, or eq. 23's parallel model x̄
Predictor = StrEnum("Predictor", ["finite_memory", "parallel"])
FutureX = StrEnum("FutureX", ["held", "zero"])  # A4: x beyond the control horizon
# A14: the root of x = φ(u) that becomes u: §7's branch where dx/du has the process gain's
# sign, the real root nearest the previous input, or Newton from the previous input
RootRule = StrEnum("RootRule", ["gain_sign", "nearest", "newton"])
# A15: GPC's orders: §8's best-fitting linear ARX orders, or the plant's own linear part
Orders = StrEnum("Orders", ["selected", "plant"])
Regressors = StrEnum("Regressors", ["positional", "incremental"])  # A7: incremental: Δ-differenced
# A10: the sign of the initial b estimates: the process gain's, or positive (the paper, literally)
BSign = StrEnum("BSign", ["gain", "positive"])


# --- what a key allows beyond its type: ``check(name, value)`` raises ValueError("name: ...") --

Check = Callable[[str, Any], object]


def allows(check: Check) -> dict[str, Check]:
    """A schema field's metadata: its value must pass ``check``
    (``x: int = field(default=0, metadata=allows(at_least(0)))``)."""
    return {"check": check}


def at_least(minimum: int) -> Check:
    """An integer >= ``minimum``."""
    return partial(check_int, minimum=minimum)


def one_of(*allowed: str) -> Check:
    """One of the strings ``allowed``."""
    return partial(check_choice, allowed=allowed)


def weight(name: str, v: Any) -> None:
    """λ: finite and >= 0 (the library's rule, :func:`nlgpc.validation.check_lam`)."""
    check_lam(v, name)


def sign(name: str, v: Any) -> None:
    """1 or -1 (a gain's sign)."""
    if v not in (1.0, -1.0):
        raise ValueError(f"{name}: must be 1 or -1, got {v}")


def positive_or_null(name: str, v: Any) -> None:
    """A finite number > 0, or null (none)."""
    if v is None:
        return
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name}: must be a number > 0 or null, got {v!r}")


def positive_finite(name: str, v: Any) -> None:
    """A finite number > 0."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ValueError(f"{name}: must be a number > 0, got {v!r}")
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name}: must be a finite number > 0, got {v:g}")


def ipopt_tol(name: str, v: Any) -> None:
    """IPOPT's tolerance: > 0."""
    if not float(v) > 0.0:
        raise ValueError(f"{name}: must be > 0 (IPOPT's tolerance), got {v}")


def feed_bounds(name: str, v: Any) -> None:
    """The CSTR's feed bounds: ``[low, high]``, low < high, and no negative feed."""
    lo, hi = check_bounds(name, v)
    if lo < 0:
        raise ValueError(f"{name}: the feed Fi must be >= 0 kg/h, got [{lo:g}, {hi:g}]")


MAX_COEFFICIENT = 1e12  # |plant coefficient| above this: a typo, and float64 overflows in a sample


def coefficients(name: str, v: Any, *, nested: bool = False) -> None:
    """Coefficients at most :data:`MAX_COEFFICIENT` in magnitude (``nested``: ``B``'s
    polynomials, named ``B[j]``): ``plant.A=[1,1e308]`` overflows in one sample."""
    polys = {name: list(v or [])}
    if nested:
        polys = {f"{name}[{j}]": b if isinstance(b, list) else [b] for j, b in enumerate(v or [])}
    for label, coefs in polys.items():
        for c in coefs:
            if isinstance(c, int | float) and abs(c) > MAX_COEFFICIENT:
                raise ValueError(
                    f"{label}: coefficients must be at most {MAX_COEFFICIENT:g} in "
                    f"magnitude, got {c:g}"
                )


STARTS = ("paper", "identified")  # A19: estimator.start


@dataclass
class PlantConfig:
    """What every plant has: its input bounds, its output envelope and its setpoints."""

    kind: str = MISSING
    name: str = MISSING
    u_bounds: list[float] = MISSING  # input bounds, plant units
    envelope: list[float] = MISSING  # an output outside stops the run: unstable (method §13)
    gain_sign: float = field(default=1.0, metadata=allows(sign))  # process gain sign, known (A14)
    setpoints: list[float] = MISSING  # A2: the levels the setpoint cycles through


@dataclass
class HammersteinConfig(PlantConfig):
    """A difference-equation plant (method §2.1): ``A y = Σ B_j u^j(t−d−1) + B_bl[u·y] + ξ``."""

    kind: str = "hammerstein"
    name: str = "custom"
    # monic denominator [1, a1, ...]
    A: list[float] = field(default=MISSING, metadata=allows(coefficients))
    # one polynomial per input power u, u², u³, ... (checked as numbers when built; typed Any
    # because OmegaConf rejects an integer such as 0 inside a nested list of floats)
    B: list[Any] = field(default=MISSING, metadata=allows(partial(coefficients, nested=True)))
    # bilinear polynomial on u(t−d−1)·y(t−1−ℓ), or null
    B_bl: list[float] | None = field(default=None, metadata=allows(coefficients))
    # A5: ℓ = 0 pairs u(t−1) with y(t−1) (eq. 1); 1 pairs it with y(t−2)
    bilinear_lag: int = field(default=0, metadata=allows(at_least(0)))
    d: int = 0  # dead time beyond the sample-and-hold delay
    noise_var: float = 1e-3  # A1: variance of the equation noise ξ (paper: 1e-3 and 1e-4)
    u_bounds: list[float] = field(  # input bounds
        default_factory=lambda: [-100.0, 100.0], metadata=allows(check_bounds)
    )
    envelope: list[float] = field(default_factory=lambda: [-100.0, 100.0])  # |y| > 100: unstable
    gain_sign: float = field(default=1.0, metadata=allows(sign))  # process gain sign, known (A14)
    setpoints: list[float] = field(default_factory=lambda: [1.0, 0.0])  # A2: levels 1 ↔ 0
    load_step: list[float] | None = None  # [t, size]: unmeasured output step from sample t on
    drift: list[float] | None = None  # [t0, t1, factor]: B_2 ramps to factor × nominal over t0…t1


@dataclass
class CSTRConfig(PlantConfig):
    """The adiabatic CSTR of method §2.2 (y = To in K, u = Fi in kg/h)."""

    kind: str = "cstr"
    name: str = "cstr"
    Ti: float = 456.0  # feed temperature (unmeasured load), K
    Ts_min: float = 1.0  # A11: sampling interval, min (paper: not given)
    n_sub: int = 20  # RK4 sub-steps per sample (ZOH input); 20 keeps the RK4 error < 1e-4 K
    # (raise it with Ts_min: explicit RK4 needs a sub-step of about 0.5 min or less at Fi = 5e4)
    To0: float | None = None  # A13: initial temperature, K; null: steady state at the 1st setpoint
    noise_std: float = 0.0  # A18: measurement noise std, K (paper: none mentioned)
    Ti_step: list[float] | None = None  # [t, Ti]: the feed temperature becomes Ti K at sample t
    u_bounds: list[float] = field(  # Fi bounds, kg/h
        default_factory=lambda: [10000.0, 50000.0], metadata=allows(feed_bounds)
    )
    envelope: list[float] = field(default_factory=lambda: [300.0, 600.0])  # To outside: runaway
    gain_sign: float = field(default=-1.0, metadata=allows(sign))  # dTo/dFi < 0
    setpoints: list[float] = field(default_factory=lambda: [473.0, 463.0])  # K
    # the controller's model when controller.model leaves it unset: the paper's
    # y + a1 y(t-1) = b1 u(t-1) + b2 u²(t-1) (§3.2); GPC takes its linear part
    model_nA: int = 1
    model_nB: list[int] = field(default_factory=lambda: [0, 0])
    scaling: ControllerUnits = ControllerUnits.deviation  # A12: deviation variables or raw units
    y_offset: float = 473.0  # deviation variables of method §10, K
    y_scale: float = 1.0  # K per controller unit
    u_offset: float = 10000.0  # kg/h
    u_scale: float = 10000.0  # kg/h per controller unit


@dataclass
class UserPlantConfig(PlantConfig):
    """A plant of the user's own: any class with the ``Plant`` protocol of
    ``nlgpc.plants.base`` (``envelope``, ``y_rest``, ``u_rest``, ``reset(rng)``,
    ``step(u)``), built by Hydra's ``instantiate`` from ``_target_`` and ``args``
    (docs/online.md). The controller's model is ``model_nA``/``model_nB`` as for the CSTR."""

    kind: str = "user"
    name: str = "user"
    _target_: str = MISSING  # the class, importable: mymodule.MyPlant
    args: dict[str, Any] = field(default_factory=dict)  # its constructor's keyword arguments
    u_bounds: list[float] = field(default=MISSING, metadata=allows(check_bounds))  # plant units
    # an output outside stops the run; it narrows the plant object's own envelope
    envelope: list[float] = field(default_factory=lambda: [-math.inf, math.inf])
    setpoints: list[float] = MISSING
    # sign of the process gain near the setpoints (A14, A10)
    gain_sign: float = field(default=1.0, metadata=allows(sign))
    model_nA: int = 1
    model_nB: list[int] = field(default_factory=lambda: [0, 0])
    # controller units c = (value − offset) / scale, as the CSTR's deviation variables (A12)
    y_offset: float = 0.0
    y_scale: float = 1.0
    u_offset: float = 0.0
    u_scale: float = 1.0
    offset_band: float | None = None  # offset an ok run may keep; null: 5 % of the setpoint span


@dataclass
class ModelOverride:
    """The controller's model structure; null entries follow the plant's (method §10)."""

    nA: int | None = None  # number of a coefficients
    nB: list[int] | None = None  # degree of each B_j (one entry per input power)
    nBbl: int | None = None  # bilinear degree (ignored unless bilinear is true)
    bilinear: bool | None = None  # null: bilinear if the plant is
    lag: int | None = None  # bilinear lag ℓ (A5)
    d: int | None = None  # dead time


@dataclass
class ControllerConfig:
    """What NLGPC and GPC share: the receding-horizon tuning of Table 1 (method §6, §8)."""

    kind: str = MISSING  # set by the group option (nlgpc | gpc); not to be overridden
    N1: int = 2  # A16: Table 1's N1 = 2 (the text says N1 = d + 1 = 1)
    N2: int = 3
    Nu: int = 1
    lam: float = field(default=1e-4, metadata=allows(weight))  # weight on x (NLGPC) or Δu (GPC)
    P: list[float] = field(default_factory=lambda: [1.0])  # monic, stable output filter of the cost
    T: list[float] = field(default_factory=lambda: [1.0])  # monic, stable observer (C = T)
    preview: bool = True  # A17: the future setpoint is known over the horizon
    memory: int | None = None  # window of the 1/T filters when T ≠ 1; null: the whole run
    # rate limit |u(t) − u(t−1)|, plant units per sample; null: none
    du_max: float | None = field(default=None, metadata=allows(positive_or_null))
    model: ModelOverride = field(default_factory=ModelOverride)


@dataclass
class NLGPCConfig(ControllerConfig):
    """NLGPC (method §5–§7): the cost on the pseudo-input x, then x → u."""

    kind: str = "nlgpc"
    predictor: Predictor = Predictor.finite_memory  # A6
    future_x: FutureX = FutureX.held  # A4
    root_rule: RootRule = RootRule.gain_sign  # A14
    newton_tol: float = 1e-10  # root_rule=newton: residual tolerance, |φ(u) − x| <= tol·(1 + |x|)
    newton_maxiter: int = 50  # root_rule=newton: iterations before the fallback


@dataclass
class GPCConfig(ControllerConfig):
    """Clarke's GPC (method §8) on a linear CARIMA model; lam weights Δu."""

    kind: str = "gpc"
    orders: Orders = Orders.selected  # A15: §8 best-fitting orders, or the plant's linear part
    order_seed: int = 0  # A15: seed of the identification experiment behind "selected" (run once)


@dataclass
class NMPCConfig(ControllerConfig):
    """Nonlinear MPC on the plant's true model (nlgpc.controllers.nmpc): u optimised
    directly by IPOPT (CasADi), bounded; lam weights Δu. A yardstick: needs estimator=fixed and a
    difference-equation plant; P and T must be [1]."""

    kind: str = "nmpc"
    # IPOPT iterations per solve (its cap; a capped solve is counted)
    maxiter: int = field(default=200, metadata=allows(at_least(1)))
    # IPOPT tol (its scaled optimality error), > 0
    tol: float = field(default=1e-10, metadata=allows(ipopt_tol))
    # solves per sample: 1 = local (warm start only); 2 adds u(t-1) held; more adds
    # starts - 2 random inputs inside the bounds, seeded by multistart_seed
    starts: int = field(default=1, metadata=allows(at_least(1)))
    # seed of the random starts (reset with each run), >= 0
    multistart_seed: int = field(default=0, metadata=allows(at_least(0)))


@dataclass
class EstimatorConfig:
    """What every estimator option has: its kind."""

    kind: str = MISSING  # set by the group option (rls | fixed); not to be overridden


@dataclass
class RLSConfig(EstimatorConfig):
    """UD-RLS (method §4)."""

    kind: str = "rls"
    P0: float = 1e4  # initial covariance P0·I
    forgetting: float = 1.0  # A9: forgetting factor, paper "0.98 to unity"
    dead_zone: float = 1e-3  # A8: skip the update when |Δu| < this (controller units); 0 = off
    regressors: Regressors = Regressors.positional  # A7
    theta0_b: float = 1.0  # A10: initial b_0j (times the process gain sign)
    theta0_small: float = 1e-3  # A10: every other initial estimate
    b_sign: BSign = BSign.gain  # A10: initial b carry the gain sign, or positive (paper literal)
    # A19: the initial θ: "paper" (theta0_b, theta0_small, b_sign above) or "identified" (a
    # least-squares fit of the controller's model on the §8 identification data); checked
    # when built, with a one-line error
    start: str = field(default="paper", metadata=allows(one_of(*STARTS)))


@dataclass
class FixedConfig(EstimatorConfig):
    """No estimation: the controller uses the plant's true parameters (structures must match)."""

    kind: str = "fixed"


@dataclass
class Preset:
    """What an ``experiment=`` preset fixes; a group override that contradicts it is refused."""

    plant: str | None = None  # the plant option's name (plant.name)
    controller: str | None = None  # nlgpc | gpc
    estimator: str | None = None  # rls | fixed


@dataclass
class Config:
    """One closed-loop experiment."""

    plant: PlantConfig = MISSING
    controller: ControllerConfig = MISSING
    estimator: EstimatorConfig = MISSING
    experiment: Any = None
    preset: Preset = field(default_factory=Preset)  # set by experiment= presets
    name: str = "run"  # experiment name (fig1 … fig8 for the paper's)
    # seed of the numpy Generator behind all noise
    seed: int = field(default=0, metadata=allows(at_least(0)))
    samples: int = field(default=200, metadata=allows(at_least(1)))
    # A2: setpoint switch period, samples
    period: int = field(default=50, metadata=allows(at_least(1)))
    setpoints: list[float] | None = None  # null: the plant's setpoints (plant.setpoints)
    # refuse a run whose stored trajectory would be larger
    max_trajectory_mb: float = field(default=512.0, metadata=allows(positive_finite))
    # > 1: seeds seed … seed+n_seeds−1 as one batch (experiments/app/batch.py)
    n_seeds: int = field(default=1, metadata=allows(at_least(1)))
    all_trajectories: bool = False  # with n_seeds > 1: also every seed's trajectory (long)
    plot: bool = False  # draw plot.png and plot.pdf into the run's folder at its end (app/plot.py)


RUN_ID = f"{os.getpid():x}{secrets.token_hex(2)}"
"""This process's tag in its output directory's name (``${run_id:}``): pid and 16 random bits."""
APP_PACKAGE = __name__.split(".")[0]  # experiments, or nlgpc_experiments installed


# Hydra's ConfigStore: (group, name) → schema; each YAML option names its schema first in its
# defaults list (``defaults: [hammerstein_schema, _self_]``). experiments.app.compose reads
# the same table.
STORE: dict[tuple[str, str], type] = {
    ("", "base_config"): Config,
    ("plant", "hammerstein_schema"): HammersteinConfig,
    ("plant", "cstr_schema"): CSTRConfig,
    ("plant", "user_schema"): UserPlantConfig,
    ("controller", "nlgpc_schema"): NLGPCConfig,
    ("controller", "gpc_schema"): GPCConfig,
    ("controller", "nmpc_schema"): NMPCConfig,
    ("estimator", "rls_schema"): RLSConfig,
    ("estimator", "fixed_schema"): FixedConfig,
}


SCHEMAS: dict[str, type] = {
    "": Config,
    "controller.model": ModelOverride,
    "preset": Preset,
    **{f"{g}/{n.removesuffix('_schema')}": node for (g, n), node in STORE.items() if g},
}
"""The schema of each node a config may hold, by ``group/option`` or dotted path."""


def register() -> None:
    """Register the schemas in Hydra's ConfigStore, the ``run_id`` and ``nlgpc_app`` resolvers.

    ``${nlgpc_app:}`` is the name this app is imported under (``experiments`` in a
    checkout, ``nlgpc_experiments`` installed), for the callbacks' ``_target_``.
    """
    if not OmegaConf.has_resolver("run_id"):
        OmegaConf.register_new_resolver("run_id", lambda: RUN_ID)
    if not OmegaConf.has_resolver("nlgpc_groups"):  # --help's options (no *_schema entries)
        OmegaConf.register_new_resolver("nlgpc_groups", groups_help)
    if not OmegaConf.has_resolver("nlgpc_app"):
        OmegaConf.register_new_resolver("nlgpc_app", lambda: APP_PACKAGE)
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    if _REGISTERED.get("store") is cs:
        return
    for (group, name), node in STORE.items():
        cs.store(name=name, node=node, group=group or None)
    _REGISTERED["store"] = cs


_REGISTERED: dict[str, object] = {}  # the ConfigStore the schemas are in (a store takes ~10 ms)


# --- options: schemas are not options (what --help lists, what preflight refuses) ---------


def schema_names(group: str) -> set[str]:
    """The ConfigStore schemas of ``group`` (``hammerstein_schema`` …): never an option."""
    return {name for (g, name) in STORE if g == group}


def group_options(group: str) -> list[str]:
    """The options of ``group`` as Hydra finds them, without the schemas."""
    from hydra.core.global_hydra import GlobalHydra

    gh = GlobalHydra.instance()
    if not gh.is_initialized():
        return []
    names = gh.config_loader().get_group_options(group)
    return sorted(set(names) - schema_names(group))


def groups_help() -> str:
    """``--help``'s list of groups and options (Hydra's ``$APP_CONFIG_GROUPS`` less schemas)."""
    from hydra.core.global_hydra import GlobalHydra

    gh = GlobalHydra.instance()
    if not gh.is_initialized() or gh.hydra is None:
        return ""
    groups = [g for g in gh.hydra.list_all_config_groups() if not g.startswith("hydra")]
    return "\n".join(f"{g}: {', '.join(group_options(g))}" for g in sorted(groups))
