"""Config → library objects. The one place that knows both the YAML keys and `nlgpc`.

Every library constructor validates its own arguments; here each call is wrapped
so that its ``ValueError`` comes back as a :class:`ConfigError` naming the config
key (``plant.A: must be monic ...``). Everything is built, and so checked,
before anything is simulated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from nlgpc import (
    GPC,
    NLGPC,
    CSTRParams,
    CSTRPlant,
    HammersteinPlant,
    Inverter,
    OnlineController,
    Plant,
    Result,
    RLSEstimator,
    Scaling,
    Tuning,
    compute_metrics,
    run_closed_loop,
)
from nlgpc.controllers.nmpc import NMPC
from nlgpc.metrics import OFFSET_WINDOW, SETTLE_BAND
from nlgpc.noise import NOISE_K, offset_threshold
from nlgpc.plants.cstr import steady_state_feed

from .entry import ConfigError
from .limits import check_size
from .models import identified_theta, model_structure
from .prerun import plant_label, tuning_warnings
from .validate import check_config, key, setpoint_levels


def setpoint_schedule(levels: list[float], period: int, samples: int) -> np.ndarray:
    """Setpoint cycling through ``levels``, each held ``period`` samples (A2); the levels,
    ``period`` and ``samples`` are checked by :func:`~experiments.app.validate.check_config`."""
    lv = np.asarray(levels, dtype=float)
    return lv[(np.arange(samples) // period) % lv.size]


@dataclass
class Experiment:
    """A fully built closed-loop experiment, ready to :meth:`run`."""

    name: str
    plant: Any
    controller: NLGPC | GPC | NMPC
    estimator: RLSEstimator | None
    theta: np.ndarray | None
    w: np.ndarray
    bounds: tuple[float, float]
    scaling: Scaling
    u_init: float
    y_init: float | None
    true_theta: np.ndarray | None
    seed: int
    labels: dict[str, Any]
    offset_threshold: float = math.nan
    warnings: list[str] = field(default_factory=list)

    def loop_args(self) -> dict[str, Any]:
        """The keyword arguments of :func:`nlgpc.run_closed_loop` and :func:`nlgpc.run_batch`
        after the plant, controller, setpoints and seeds."""
        return {k: getattr(self, k) for k in LOOP_ARGS}

    def run(self) -> Result:
        """Simulate; the same experiment gives the same numbers bit for bit."""
        rng = np.random.default_rng(self.seed)
        return run_closed_loop(self.plant, self.controller, self.w, rng=rng, **self.loop_args())


LOOP_ARGS = ("bounds", "estimator", "theta", "scaling", "u_init", "y_init", "true_theta")


PLANT_MEMBERS = tuple(
    sorted({n for n in dir(Plant) if not n.startswith("_")} | set(Plant.__annotations__))
)
"""What the ``Plant`` protocol (nlgpc.plants.base) asks of a user's plant class."""


def check_plant(obj: Any, target: str) -> None:
    """Refuse, in one line, an object that does not meet the ``Plant`` protocol."""
    missing = [m for m in PLANT_MEMBERS if not hasattr(obj, m)]
    missing += [
        f"{m} (not callable)"
        for m in ("reset", "step")
        if hasattr(obj, m) and not callable(getattr(obj, m))
    ]
    if missing:
        raise ConfigError(
            f"plant._target_: {target} does not meet the Plant protocol of nlgpc.plants.base "
            f"({', '.join(PLANT_MEMBERS)}): missing {', '.join(missing)}"
        )
    try:
        lo, hi = (float(v) for v in obj.envelope)
        rest = (float(obj.y_rest), float(obj.u_rest))
    except (TypeError, ValueError):
        raise ConfigError(
            f"plant._target_: {target}'s envelope must be (low, high) and y_rest, u_rest numbers"
        ) from None
    if not lo < hi or not all(math.isfinite(v) for v in rest):
        raise ConfigError(
            f"plant._target_: {target} needs envelope low < high and finite y_rest, u_rest; "
            f"got envelope ({lo:g}, {hi:g}), y_rest {rest[0]:g}, u_rest {rest[1]:g}"
        )


def user_plant(pc: DictConfig) -> Any:
    """``plant=user`` (or a user's YAML of that schema): Hydra's ``instantiate`` of
    ``plant._target_`` with ``plant.args``, checked against the ``Plant`` protocol; the
    config's envelope narrows the plant's own."""
    from hydra.errors import InstantiationException
    from hydra.utils import instantiate

    target = str(pc._target_)
    args = OmegaConf.to_container(pc.args, resolve=True)
    try:
        plant = instantiate({"_target_": target, **args}, _convert_="all")  # type: ignore[dict-item]
    except InstantiationException as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"plant._target_: cannot build {target}: {first}") from None
    check_plant(plant, target)
    lo, hi = (float(v) for v in plant.envelope)
    c_lo, c_hi = (float(v) for v in pc.envelope)
    if c_lo > lo or c_hi < hi:
        plant.envelope = (max(lo, c_lo), min(hi, c_hi))
    return plant


def _plant(pc: DictConfig, samples: int, w0: float) -> tuple[Any, Scaling, float, float | None]:
    kind = pc.kind
    if kind == "user":
        plant = user_plant(pc)
        with key("plant"):
            scaling = Scaling(pc.y_offset, pc.y_scale, pc.u_offset, pc.u_scale)
        return plant, scaling, float(plant.u_rest), float(plant.y_rest)
    if kind == "hammerstein":
        with key("plant"):
            plant = HammersteinPlant(
                list(pc.A),
                OmegaConf.to_container(pc.B),  # the plant checks it is a list of polynomials
                None if pc.B_bl is None else list(pc.B_bl),
                lag=pc.bilinear_lag,
                d=pc.d,
                noise_var=pc.noise_var,
                envelope=list(pc.envelope),
                samples=samples + 1,
                load_step=None if pc.load_step is None else list(pc.load_step),
                drift=None if pc.drift is None else list(pc.drift),
            )
        return plant, Scaling(), 0.0, None
    with key("plant"):
        params = CSTRParams(Ti=pc.Ti)
        if pc.To0 is None and not w0 > params.Ti:
            raise ValueError(
                f"Ti: must be below the first setpoint {w0:g} K, where the reactor starts "
                f"(an adiabatic exothermic reactor runs hotter than its feed), got {params.Ti:g}"
            )
        To0 = w0 if pc.To0 is None else pc.To0
        plant = CSTRPlant(
            params,
            Ts_min=pc.Ts_min,
            n_sub=pc.n_sub,
            To0=To0,
            noise_std=pc.noise_std,
            envelope=tuple(pc.envelope),
            Ti_step=None if pc.Ti_step is None else list(pc.Ti_step),
        )
        scaling = (
            Scaling(pc.y_offset, pc.y_scale, pc.u_offset, pc.u_scale)
            if pc.scaling == "deviation"
            else Scaling()
        )
    return plant, scaling, float(steady_state_feed(To0, params)), float(To0)


def build(cfg: DictConfig) -> Experiment:
    """Build (and so validate) every object of one experiment from its config: first the
    one pass over its keys (:func:`~experiments.app.validate.check_config`), then what
    the library's constructors check."""
    check_config(cfg)
    check_size(cfg)
    pc = cfg.plant
    w = setpoint_schedule(setpoint_levels(cfg), cfg.period, cfg.samples)
    plant, scaling, u_init, y_init = _plant(pc, cfg.samples, float(w[0]))
    lo, hi = bounds = (float(pc.u_bounds[0]), float(pc.u_bounds[1]))  # checked: check_config
    cc, ec = cfg.controller, cfg.estimator
    s = model_structure(cfg, plant)
    b_lo, b_hi = sorted(float(v) for v in scaling.u_to([lo, hi]))
    du_max = _du_max(cc.get("du_max"), scaling)
    with key("controller"):
        tuning = Tuning(
            N1=cc.N1,
            N2=cc.N2,
            Nu=cc.Nu,
            lam=cc.lam,
            P=tuple(cc.P),
            T=tuple(cc.T),
            preview=cc.preview,
        )
        if cc.kind == "nlgpc":
            inverter = Inverter(
                (b_lo, b_hi),
                gain_sign=pc.gain_sign,
                rule=str(cc.root_rule),
                newton_tol=cc.newton_tol,
                newton_maxiter=cc.newton_maxiter,
            )
            controller: NLGPC | GPC | NMPC = NLGPC(
                s,
                tuning,
                inverter,
                predictor=str(cc.predictor),
                future_x=str(cc.future_x),
                memory=cc.memory,
                du_max=du_max,
            )
        elif cc.kind == "nmpc":
            controller = NMPC(
                s,
                tuning,
                (b_lo, b_hi),
                maxiter=cc.maxiter,
                tol=cc.tol,
                starts=cc.starts,
                seed=cc.multistart_seed,
            )
        else:
            controller = GPC(s, tuning, (b_lo, b_hi), memory=cc.memory, du_max=du_max)
    base = getattr(plant, "structure", None)
    true_theta = plant.theta if base is not None and base == s else None
    estimator, theta = None, None
    if ec.kind == "fixed":
        if true_theta is None:
            raise ConfigError(
                "estimator.kind: 'fixed' uses the plant's true parameters, so the controller's "
                "model structure must equal the plant's (a difference-equation plant)"
            )
        theta = true_theta
    else:
        sign = pc.gain_sign if ec.b_sign == "gain" else 1.0
        with key("estimator"):
            if ec.start == "identified":
                theta0 = identified_theta(cfg, plant, s)
            else:
                theta0 = s.initial_theta(b_lead=ec.theta0_b * sign, small=ec.theta0_small)
            estimator = RLSEstimator(
                theta0,
                P0=ec.P0,
                forgetting=ec.forgetting,
                dead_zone=ec.dead_zone,
                incremental=ec.regressors == "incremental",
            )
    labels = {
        "name": cfg.name,
        "plant": plant_label(pc),  # "model1 (modified: A)" when a paper plant was changed
        "controller": cc.kind,
        "estimator": ec.kind,
        "seed": int(cfg.seed),
    }
    return Experiment(
        offset_threshold=run_offset_threshold(cfg),
        warnings=tuning_warnings(cfg, s, w, plant.envelope),
        name=cfg.name,
        plant=plant,
        controller=controller,
        estimator=estimator,
        theta=theta,
        w=w,
        bounds=bounds,
        scaling=scaling,
        u_init=u_init,
        y_init=y_init,
        true_theta=true_theta,
        seed=int(cfg.seed),
        labels=labels,
    )


def online_controller(exp: Experiment) -> OnlineController:
    """The :class:`~nlgpc.OnlineController` of a built experiment: its controller, estimator
    (or fixed θ), bounds, scaling, rest and the plant's envelope; driven by the plant's
    outputs it gives :meth:`Experiment.run`'s numbers bit for bit."""
    y_init = exp.y_init if exp.y_init is not None else getattr(exp.plant, "y_rest", None)
    return OnlineController(
        exp.controller,
        bounds=exp.bounds,
        estimator=exp.estimator,
        theta=exp.theta,
        scaling=exp.scaling,
        u_init=exp.u_init,
        y_init=y_init,
        envelope=tuple(exp.plant.envelope),
    )


def _du_max(v: Any, scaling: Scaling) -> float | None:
    """controller.du_max (plant units per sample, checked > 0 or null) in controller units."""
    if v is None:
        return None
    return float(v) / scaling.u_scale


def run_offset_threshold(cfg: DictConfig) -> float:
    """The steady-state offset a run may keep and still be ``ok`` (method §13), plant units.

    Difference-equation plants: :func:`nlgpc.noise.offset_threshold` (what the
    equation noise leaves in a window mean, at least 1 % of the setpoint span).
    The CSTR: the 5 % settling band of the setpoint span, or what its
    measurement noise leaves in a window mean if that is larger.
    """
    levels = setpoint_levels(cfg)
    span = (max(levels) - min(levels)) or max(1.0, abs(levels[0]))
    pc = cfg.plant
    if pc.kind == "user":
        return SETTLE_BAND * span if pc.offset_band is None else float(pc.offset_band)
    if pc.kind == "cstr":
        return max(SETTLE_BAND * span, NOISE_K * float(pc.noise_std) / math.sqrt(OFFSET_WINDOW))
    return offset_threshold(list(pc.A), float(pc.noise_var), span, window=OFFSET_WINDOW)


def measure(exp: Experiment, result: Result) -> dict[str, Any]:
    """The metrics row of one run of ``exp``.

    The labels, the method §13 metrics, ``offset_threshold``, the run's ``status``
    (:func:`nlgpc.metrics.run_status`) and ``reason``.
    """
    row: dict[str, Any] = dict(exp.labels)
    metrics = compute_metrics(
        result, offset_threshold=exp.offset_threshold, adaptive=exp.estimator is not None
    )
    row.update(metrics)
    row["reason"] = result.reason
    return row


def run_config(cfg: DictConfig) -> tuple[Result, dict[str, Any]]:
    """Build, run and measure one experiment: ``(result, metrics row)`` (:func:`measure`)."""
    exp = build(cfg)
    return (result := exp.run()), measure(exp, result)
