"""Config → library objects. The one place that knows both the YAML keys and `nlgpc`.

Every library constructor validates its own arguments; here each call is wrapped
so that its ``ValueError`` comes back as a :class:`ConfigError` naming the config
key (``plant.A: must be monic ...``). Everything is built, and so checked,
before anything is simulated.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from nlgpc import (
    GPC,
    NLGPC,
    CSTRParams,
    CSTRPlant,
    HammersteinPlant,
    Inverter,
    ModelStructure,
    Result,
    RLSEstimator,
    Scaling,
    Tuning,
    compute_metrics,
    run_closed_loop,
)
from nlgpc.controllers.nmpc import NMPC
from nlgpc.metrics import OFFSET_WINDOW, SETTLE_BAND, OffsetWindow
from nlgpc.noise import NOISE_K, offset_threshold
from nlgpc.plants.cstr import steady_state_feed
from nlgpc.validation import check_bounds, check_choice, check_int

from .errors import ConfigError
from .limits import check_size
from .prerun import plant_label

ORDER_SELECTION_STREAM = 15  # A15: the order-selection data use their own seeded stream


@contextmanager
def key(prefix: str) -> Iterator[None]:
    """Re-raise a library ``ValueError`` as a :class:`ConfigError` under ``prefix``."""
    try:
        yield
    except ConfigError:
        raise
    except ValueError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else "invalid value"
        raise ConfigError(f"{prefix}.{msg}" if prefix else msg) from None


def setpoint_levels(cfg: DictConfig) -> list[float]:
    """The setpoint levels: the top-level ``setpoints`` or else the plant's (A2)."""
    levels = cfg.setpoints if cfg.setpoints is not None else cfg.plant.setpoints
    return [float(v) for v in levels]


def setpoint_schedule(levels: list[float], period: int, samples: int) -> np.ndarray:
    """Setpoint cycling through ``levels``, each held ``period`` samples (A2)."""
    if len(levels) < 1:
        raise ConfigError("setpoints: must list at least one level, got []")
    with key(""):
        check_int("period", period, minimum=1)
        check_int("samples", samples, minimum=1)
    lv = np.asarray(levels, dtype=float)
    if not np.all(np.isfinite(lv)):
        raise ConfigError(f"setpoints: must be finite, got {levels}")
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

    def run(self) -> Result:
        """Simulate; the same experiment gives the same numbers bit for bit."""
        return run_closed_loop(
            self.plant,
            self.controller,
            self.w,
            rng=np.random.default_rng(self.seed),
            bounds=self.bounds,
            estimator=self.estimator,
            theta=self.theta,
            scaling=self.scaling,
            u_init=self.u_init,
            y_init=self.y_init,
            true_theta=self.true_theta,
        )


def _plant(pc: DictConfig, samples: int, w0: float) -> tuple[Any, Scaling, float, float | None]:
    kind = pc.kind
    with key("plant"):
        check_choice("kind", kind, ("hammerstein", "cstr"))
    if kind == "hammerstein":
        _check_magnitudes(pc)
        with key("plant"):
            check_int("bilinear_lag", pc.bilinear_lag, minimum=0)  # named as in the config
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
            _check_gain_sign(pc.gain_sign)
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
        _check_gain_sign(pc.gain_sign)
        scaling = (
            Scaling(pc.y_offset, pc.y_scale, pc.u_offset, pc.u_scale)
            if pc.scaling == "deviation"
            else Scaling()
        )
    return plant, scaling, float(steady_state_feed(To0, params)), float(To0)


MAX_COEFFICIENT = 1e12  # |plant coefficient| above this: a typo, and float64 overflows in a sample


def _check_magnitudes(pc: DictConfig) -> None:
    """Refuse coefficients so large that one sample overflows (``plant.A=[1,1e308]``)."""
    polys = {"A": list(pc.A), "B_bl": list(pc.B_bl or [])}
    for j, b in enumerate(OmegaConf.to_container(pc.B) or []):
        polys[f"B[{j}]"] = b if isinstance(b, list) else [b]
    for name, coefs in polys.items():
        for c in coefs:
            if isinstance(c, int | float) and abs(c) > MAX_COEFFICIENT:
                raise ConfigError(
                    f"plant.{name}: coefficients must be at most {MAX_COEFFICIENT:g} in "
                    f"magnitude, got {c:g}"
                )


def _check_gain_sign(v: float) -> None:
    if v not in (1.0, -1.0):
        raise ValueError(f"gain_sign: must be 1 or -1, got {v}")


def order_selection(plant: HammersteinPlant, order_seed: int) -> tuple[tuple[int, int], Any]:
    """method §8 / A15: the best-fitting linear ARX orders and the table behind them.

    Like the paper's, the identification experiment is done once per plant, offline:
    its data come from their own stream, seeded by ``order_seed``, not by the run's seed,
    so every GPC run on a plant uses the same orders.
    """
    key_ = (plant.structure, plant.theta.tobytes(), plant.noise_var, int(order_seed))
    if key_ not in _ORDER_CACHE:
        from nlgpc.identification import select_orders

        rng = np.random.default_rng([int(order_seed), ORDER_SELECTION_STREAM])
        _ORDER_CACHE[key_] = select_orders(plant, rng)
    return _ORDER_CACHE[key_]


_ORDER_CACHE: dict[tuple[Any, ...], tuple[tuple[int, int], Any]] = {}

STARTS = ("paper", "identified")  # A19: estimator.start


def identified_theta(cfg: DictConfig, plant: Any, s: ModelStructure) -> np.ndarray:
    """A19: the estimator's start, a least-squares fit of the controller's model ``s``.

    Fitted (:func:`nlgpc.identification.fit_structure`) on the identification data of
    the §8 order selection: the same seeded stream (``controller.order_seed`` for GPC,
    its default 0 otherwise) and plant (undisturbed), so GPC with the selected orders
    starts from the selected candidate's estimate, and NLGPC from its own structure
    fitted to the same data.
    """
    from nlgpc.identification import fit_structure, identification_data

    from .schemas import GPCConfig

    if getattr(plant, "structure", None) is None:
        raise ConfigError(
            "estimator.start: 'identified' needs a difference-equation plant (the §8 "
            f"identification data), got plant={cfg.plant.name}; use estimator.start=paper"
        )
    base = plant.undisturbed()
    seed = int(cfg.controller.get("order_seed", GPCConfig.order_seed))
    key_ = (base.structure, base.theta.tobytes(), base.noise_var, seed)
    if key_ not in _DATA_CACHE:
        rng = np.random.default_rng([seed, ORDER_SELECTION_STREAM])
        _DATA_CACHE[key_] = identification_data(base, rng)
    data = _DATA_CACHE[key_]
    return fit_structure(s, data.y_id, data.u_id)


_DATA_CACHE: dict[tuple[Any, ...], Any] = {}


def _structure(cfg: DictConfig, plant: Any) -> ModelStructure:
    """The controller's model structure (method §10).

    Each ``controller.model`` key that is set wins; the others follow the plant's
    structure, except GPC's orders, which by default come from the §8 selection (A15).
    """
    cc, ov = cfg.controller, cfg.controller.model
    base: ModelStructure | None = getattr(plant, "structure", None)
    gpc = cc.kind == "gpc"
    if base is not None:
        nA, nB = base.nA, list(base.nB)
    else:  # the CSTR: the paper's Hammerstein model unless controller.model says otherwise
        nA, nB = cfg.plant.model_nA, list(cfg.plant.model_nB)
    if gpc:
        nB = nB[:1]  # GPC's linear model: the linear part
    # A15: GPC's orders from the §8 selection; it needs a difference-equation plant
    if gpc and cc.orders == "selected" and base is not None and (ov.nA is None or ov.nB is None):
        try:
            (sA, sB), _ = order_selection(plant.undisturbed(), cc.order_seed)
        except (ValueError, RuntimeError) as exc:
            raise ConfigError(
                f"controller.orders: the §8 order selection failed for this plant ({exc}); "
                "set controller.orders=plant or controller.model.nA and controller.model.nB"
            ) from None
        nA, nB = sA, [sB]
    if ov.nA is not None:
        nA = ov.nA
    if ov.nB is not None:
        nB = list(ov.nB)
    plant_bl = base is not None and base.nBbl is not None
    bilinear = ov.bilinear if ov.bilinear is not None else (plant_bl and not gpc)
    nBbl = None
    if bilinear:
        nBbl = ov.nBbl if ov.nBbl is not None else (base.nBbl if plant_bl else 0)  # type: ignore[union-attr]
    lag = ov.lag if ov.lag is not None else (base.lag if base is not None else 0)
    d = ov.d if ov.d is not None else (base.d if base is not None else 0)
    if gpc and (len(nB) != 1 or nBbl is not None):
        raise ConfigError(
            "controller.model: GPC needs a linear model (one input power, no bilinear term), "
            f"got nB = {list(nB)}, bilinear = {bool(bilinear)}"
        )
    with key("controller.model"):
        return ModelStructure(nA=nA, nB=tuple(nB), nBbl=nBbl, lag=lag, d=d)


def check_known_keys(cfg: DictConfig) -> None:
    """Reject keys the option's schema does not declare (``+plant.foo=1`` gets past Hydra).

    Each group option has its own schema (NLGPC vs GPC, RLS vs fixed, Hammerstein vs
    CSTR), so a key that belongs to another option (``controller=gpc
    controller.root_rule=newton``) is refused too, naming the option it belongs to.
    """
    from dataclasses import fields

    from .schemas import SCHEMAS

    _check_kinds(cfg)
    nodes = {
        "": ("", cfg),
        "plant": (f"plant/{cfg.plant.get('kind', 'hammerstein')}", cfg.plant),
        "controller": (f"controller/{cfg.controller.get('kind', 'nlgpc')}", cfg.controller),
        "controller.model": ("controller.model", cfg.controller.model),
        "estimator": (f"estimator/{cfg.estimator.get('kind', 'rls')}", cfg.estimator),
        "preset": ("preset", cfg.preset),
    }
    for path, (schema_key, node) in nodes.items():
        if schema_key not in SCHEMAS:
            group, _, kind = schema_key.partition("/")
            options = sorted(k.split("/")[1] for k in SCHEMAS if k.startswith(group + "/"))
            raise ConfigError(f"{group}.kind: must be one of {', '.join(options)}, got {kind!r}")
        allowed = {f.name for f in fields(SCHEMAS[schema_key])}
        extra = sorted(set(node.keys()) - allowed)
        if extra:
            where = f"{path}.{extra[0]}" if path else str(extra[0])
            owners = [
                k.split("/")[1]
                for k, sc in SCHEMAS.items()
                if k.startswith(f"{path}/") and extra[0] in {f.name for f in fields(sc)}
            ]
            if owners:
                raise ConfigError(
                    f"{where}: belongs to {path}={'/'.join(owners)}, not to the chosen "
                    f"{path}={schema_key.split('/')[1]}"
                )
            raise ConfigError(f"{where}: unknown key; allowed: {', '.join(sorted(allowed))}")
    _check_preset(cfg)


def _check_kinds(cfg: DictConfig) -> None:
    """``kind`` is set by the group option; overriding it by hand would mismatch the schema."""
    for group in ("plant", "controller", "estimator"):
        node = cfg[group]
        schema = OmegaConf.get_type(node)
        default = getattr(schema, "kind", None) if schema is not None else None
        if isinstance(default, str) and default != "???" and node.kind != default:
            raise ConfigError(
                f"{group}.kind: is set by the option; choose {group}={node.kind} instead of "
                f"overriding {group}.kind (the schema is {schema.__name__})"
            )


def _check_preset(cfg: DictConfig) -> None:
    """An ``experiment=`` preset names what it fixes; a contradicting group override is refused."""
    pr = cfg.preset
    ran = {
        "plant": cfg.plant.name,
        "controller": cfg.controller.kind,
        "estimator": cfg.estimator.kind,
    }
    for group, want in (
        ("plant", pr.plant),
        ("controller", pr.controller),
        ("estimator", pr.estimator),
    ):
        if want is not None and ran[group] != want:
            raise ConfigError(
                f"{group}: experiment={cfg.name} fixes {group}={want}, got {group}={ran[group]}; "
                f"drop experiment= to run {group}={ran[group]} under another name"
            )


def build(cfg: DictConfig) -> Experiment:
    """Build (and so validate) every object of one experiment from its config."""
    check_known_keys(cfg)
    with key(""):
        check_int("samples", cfg.samples, minimum=1)
        check_int("seed", cfg.seed, minimum=0)
    check_size(cfg)
    pc = cfg.plant
    w = setpoint_schedule(setpoint_levels(cfg), cfg.period, cfg.samples)
    plant, scaling, u_init, y_init = _plant(pc, cfg.samples, float(w[0]))
    with key("plant"):
        bounds = check_bounds("u_bounds", list(pc.u_bounds))
    lo, hi = bounds
    if pc.kind == "cstr" and lo < 0:
        raise ConfigError(f"plant.u_bounds: the feed Fi must be >= 0 kg/h, got [{lo:g}, {hi:g}]")
    cc, ec = cfg.controller, cfg.estimator
    s = _structure(cfg, plant)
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
            _check_nmpc(cfg)
            controller = NMPC(s, tuning, (b_lo, b_hi), maxiter=cc.maxiter, tol=cc.tol)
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
            check_choice("start", ec.start, STARTS)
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


def _check_nmpc(cfg: DictConfig) -> None:
    """``controller=nmpc`` is a true-model yardstick: a difference-equation plant, θ fixed."""
    if cfg.plant.kind != "hammerstein":
        raise ConfigError(
            f"controller.kind: nmpc needs a difference-equation plant's true model, got "
            f"plant={cfg.plant.name} ({cfg.plant.kind})"
        )
    if cfg.estimator.kind != "fixed":
        raise ConfigError(
            "estimator.kind: controller=nmpc uses the plant's true model; choose estimator=fixed"
        )
    if cfg.controller.get("du_max") is not None:
        raise ConfigError("controller.du_max: nmpc has no rate limit; leave it null")


def _du_max(v: Any, scaling: Scaling) -> float | None:
    """controller.du_max (plant units per sample) in controller units, or None."""
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v) or v <= 0:
        raise ConfigError(f"controller.du_max: must be a number > 0 or null, got {v!r}")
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
            f"setpoints: {outside} lie outside the plant's envelope [{lo:g}, {hi:g}]: "
            "the output cannot reach them without the run being stopped as unstable"
        )
    return out


def trajectory_frame(result: Result, scaling: Scaling) -> pd.DataFrame:
    """``result.to_frame()`` with every signal column in plant units or named ``*_dev``.

    ``t, w, y, u`` are in plant units already; the predictions ``yhat_<i>`` are
    mapped back to plant units; ``x`` (the pseudo-input, which has no plant unit)
    becomes ``x_dev`` when the controller works in scaled units (the CSTR's
    deviation variables, A12). θ̂ columns are the parameters of the controller's
    model (in its units, see docs/data.md).
    """
    df = result.to_frame()
    if scaling == Scaling():
        return df
    yhat = [c for c in df.columns if c.startswith("yhat_")]
    df[yhat] = df[yhat] * scaling.y_scale + scaling.y_offset
    return df.rename(columns={"x": "x_dev"})
