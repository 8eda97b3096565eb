"""The settings of one run as typed values: where the rest of the app reads a config.

:func:`settings` reads a composed config or a run's stored one (plain containers) into a
:class:`Settings`, so that key names and defaults are known in this layer only
(tests/experiments/test_layout.py fails on a module outside ``experiments/app`` that reads
a key itself). :func:`with_seed` (in place) and :func:`with_values` (a copy) change a
composed config; :func:`has_keys` tells whether a config has some keys.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from omegaconf import DictConfig, OmegaConf

DISTURBANCES = ("load_step", "drift", "Ti_step")  # the plant keys of a disturbance (null: none)


@dataclass(frozen=True)
class Settings:
    """The values of one run's config that the app reads (units as in the config).

    Attributes
    ----------
    seed, samples, plant, plant_kind, controller, estimator
        The run's seed, length, plant name (``model1`` … ``cstr``) and kind, controller
        and estimator kinds.
    N1, N2, Nu, lam, P, T, preview, du_max, orders
        The controller's tuning (du_max None: no rate limit); orders is GPC's rule (A15),
        ``""`` for the others.
    forgetting, dead_zone, P0
        The estimator's; NaN for a fixed model.
    noise_var, noise_std, disturbed, u_bounds
        The plant's noises (0: none), whether a disturbance is set, the input bounds.
    Ts_min, A, B1, bilinear, d
        The CSTR's sampling interval (None otherwise); the difference equation's A, B_1,
        bilinear term and dead time (None, None, False, 0 for the CSTR).
    """

    seed: int
    samples: int
    plant: str
    plant_kind: str
    controller: str
    estimator: str
    N1: int
    N2: int
    Nu: int
    lam: float
    P: tuple[float, ...]
    T: tuple[float, ...]
    preview: bool
    du_max: float | None
    orders: str
    forgetting: float
    dead_zone: float
    P0: float
    noise_var: float
    noise_std: float
    disturbed: bool
    u_bounds: tuple[float, float]
    Ts_min: float | None
    A: tuple[float, ...] | None
    B1: tuple[float, ...] | None
    bilinear: bool
    d: int

    @property
    def is_cstr(self) -> bool:
        """Whether the plant is the CSTR (kelvin and kg/h, a settling band for τ)."""
        return self.plant_kind == "cstr"

    @property
    def deterministic(self) -> bool:
        """Whether the run cannot depend on its seed: the seed's Generator feeds only the
        plant's noise (equation noise ``noise_var``, measurement noise ``noise_std``)."""
        return self.noise_var == 0.0 and self.noise_std == 0.0


def _number(node: Any, key: str, default: float) -> float:
    value = node.get(key, default)
    return default if value is None else float(value)


def _floats(values: Iterable[Any]) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


def settings(cfg: DictConfig | Mapping[str, Any]) -> Settings:
    """The :class:`Settings` of a composed config or of a run's stored config (plain
    containers, :func:`experiments.paper.stored.read_config`)."""
    p, c, e = cfg["plant"], cfg["controller"], cfg["estimator"]
    kind = str(p["kind"])
    cstr = kind == "cstr"
    du_max = c.get("du_max")
    fixed = str(e["kind"]) == "fixed"
    return Settings(
        seed=int(cfg["seed"]),
        samples=int(cfg["samples"]),
        plant=str(p["name"]),
        plant_kind=kind,
        controller=str(c["kind"]),
        estimator=str(e["kind"]),
        N1=int(c["N1"]),
        N2=int(c["N2"]),
        Nu=int(c["Nu"]),
        lam=float(c["lam"]),
        P=_floats(c["P"]),
        T=_floats(c["T"]),
        preview=bool(c["preview"]),
        du_max=None if du_max is None else float(du_max),
        orders=str(c["orders"]) if str(c["kind"]) == "gpc" else "",
        forgetting=math.nan if fixed else _number(e, "forgetting", math.nan),
        dead_zone=math.nan if fixed else _number(e, "dead_zone", math.nan),
        P0=math.nan if fixed else _number(e, "P0", math.nan),
        noise_var=_number(p, "noise_var", 0.0),
        noise_std=_number(p, "noise_std", 0.0),
        disturbed=any(p.get(k) is not None for k in DISTURBANCES),
        u_bounds=(float(p["u_bounds"][0]), float(p["u_bounds"][1])),
        Ts_min=float(p["Ts_min"]) if cstr else None,
        A=None if cstr else _floats(p["A"]),
        B1=None if cstr else _floats(p["B"][0]),
        bilinear=not cstr and p.get("B_bl") is not None,
        d=0 if cstr else int(p["d"]),
    )


def has_keys(cfg: DictConfig, keys: Iterable[str]) -> bool:
    """Whether every dotted key of ``keys`` (``controller.root_rule``) is in ``cfg``."""
    missing = object()
    return all(OmegaConf.select(cfg, k, default=missing) is not missing for k in keys)


def with_seed(cfg: DictConfig, seed: int) -> DictConfig:
    """``cfg`` with ``seed`` in place (the config itself: the claims run one config over
    many seeds, and a copy per seed would cost ~20 ms)."""
    cfg["seed"] = int(seed)
    return cfg


def with_values(cfg: DictConfig, values: Mapping[str, Any]) -> DictConfig:
    """A copy of ``cfg`` with each dotted key of ``values`` set (``controller.lam``)."""
    out = copy.deepcopy(cfg)
    for key, value in values.items():
        OmegaConf.update(out, key, value, merge=False)
    return out
