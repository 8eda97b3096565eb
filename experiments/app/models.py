"""The controller's model from a config: its structure, the GPC's order selection (A15)
and the estimator's identified start (A19).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from omegaconf import DictConfig

from nlgpc import (
    HammersteinPlant,
    ModelStructure,
)
from nlgpc.identification import (
    fit_structure,
    identification_data,
    identification_input,
    select_orders,
    simulate_open_loop,
)

from .entry import ConfigError
from .schemas import GPCConfig
from .validate import key

ORDER_SELECTION_STREAM = 15  # A15: the order-selection data use their own seeded stream


def order_selection(plant: HammersteinPlant, order_seed: int) -> tuple[tuple[int, int], Any]:
    """method §8 / A15: the best-fitting linear ARX orders and the table behind them.

    Like the paper's, the identification experiment is done once per plant, offline:
    its data come from their own stream, seeded by ``order_seed``, not by the run's seed,
    so every GPC run on a plant uses the same orders.
    """
    return _once(select_orders, plant, order_seed)


_CACHE: dict[tuple[Any, ...], Any] = {}  # by function, plant and seed: computed once


def _once(fn: Any, plant: HammersteinPlant, seed: int) -> Any:
    """``fn(plant, rng)`` on the order selection's stream seeded ``seed``, computed once."""
    key_ = (fn, plant.structure, plant.theta.tobytes(), plant.noise_var, int(seed))
    if key_ not in _CACHE:
        _CACHE[key_] = fn(plant, np.random.default_rng([int(seed), ORDER_SELECTION_STREAM]))
    return _CACHE[key_]


def identified_theta(cfg: DictConfig, plant: Any, s: ModelStructure) -> np.ndarray:
    """A19: the estimator's start, a least-squares fit of the controller's model ``s``.

    Fitted (:func:`nlgpc.identification.fit_structure`) on the identification data of
    the §8 order selection: the same seeded stream (``controller.order_seed`` for GPC,
    its default 0 otherwise) and plant (undisturbed), so GPC with the selected orders
    starts from the selected candidate's estimate, and NLGPC from its own structure
    fitted to the same data.
    """
    if cfg.plant.kind == "user":
        return user_identified_theta(cfg, plant, s)
    if getattr(plant, "structure", None) is None:
        raise ConfigError(
            "estimator.start: 'identified' needs a difference-equation plant (the §8 "
            f"identification data), got plant={cfg.plant.name}; use estimator.start=paper"
        )
    base = plant.undisturbed()
    seed = int(cfg.controller.get("order_seed", GPCConfig.order_seed))
    data = _once(identification_data, base, seed)
    return fit_structure(s, data.y_id, data.u_id)


USER_ID_SAMPLES = 400  # the open-loop identification run of a user's plant, samples


def user_identification(
    cfg: DictConfig, plant: Any, seed: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """A short open-loop identification run of a user's plant: ``(y, u)``, controller units.

    A staircase input over ``plant.u_bounds`` (:func:`nlgpc.identification.identification_input`)
    from rest, on the §8 order selection's seeded stream (``controller.order_seed`` for
    GPC, else 0; ``seed`` overrides it): the data :func:`user_identified_theta` fits.
    """
    pc = cfg.plant
    if seed is None:
        seed = int(cfg.controller.get("order_seed", GPCConfig.order_seed))
    rng = np.random.default_rng([int(seed), ORDER_SELECTION_STREAM])
    lo, hi = (float(v) for v in pc.u_bounds)
    u = identification_input(rng, USER_ID_SAMPLES, lo, hi)
    y = simulate_open_loop(plant, u, rng)
    return (y - pc.y_offset) / pc.y_scale, (u - pc.u_offset) / pc.u_scale


def user_identified_theta(cfg: DictConfig, plant: Any, s: ModelStructure) -> np.ndarray:
    """A19 for a user's plant: the controller's model ``s`` fitted by least squares
    (:func:`nlgpc.identification.fit_structure`) to :func:`user_identification`'s run."""
    y, u = user_identification(cfg, plant)
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(u))):
        raise ConfigError(
            "estimator.start: the identification run of the user's plant gave non-finite "
            "outputs; check plant.u_bounds"
        )
    return fit_structure(s, y, u)


def model_structure(cfg: DictConfig, plant: Any) -> ModelStructure:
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
