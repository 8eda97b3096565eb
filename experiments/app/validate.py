"""Config checks that are not a library constructor's: known keys, kinds, presets, sizes.

:func:`key` turns a library ``ValueError`` into a :class:`ConfigError` naming the config
key; the rest refuse what no constructor sees (a key a schema does not know, a plant
kind the controller cannot use, coefficients that overflow, the NMPC's settings).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from omegaconf import DictConfig, OmegaConf

from .entry import ConfigError
from .schemas import SCHEMAS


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


def setpoints_key(cfg: DictConfig) -> str:
    """The key the setpoint levels come from, as the user types it: the top-level
    ``setpoints`` when set, else ``plant.setpoints`` (A2)."""
    return "setpoints" if cfg.get("setpoints") is not None else "plant.setpoints"


MAX_COEFFICIENT = 1e12  # |plant coefficient| above this: a typo, and float64 overflows in a sample


def check_magnitudes(pc: DictConfig) -> None:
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


def check_gain_sign(v: float) -> None:
    if v not in (1.0, -1.0):
        raise ValueError(f"gain_sign: must be 1 or -1, got {v}")


def check_known_keys(cfg: DictConfig) -> None:
    """Reject keys the option's schema does not declare (``+plant.foo=1`` gets past Hydra).

    Each group option has its own schema (NLGPC vs GPC, RLS vs fixed, Hammerstein vs
    CSTR), so a key that belongs to another option (``controller=gpc
    controller.root_rule=newton``) is refused too, naming the option it belongs to.
    """
    from dataclasses import fields

    check_kinds(cfg)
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
    check_preset(cfg)


def check_kinds(cfg: DictConfig) -> None:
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


def check_preset(cfg: DictConfig) -> None:
    """An ``experiment=`` preset names what it fixes; a contradicting group override is refused."""
    ran = (cfg.plant.name, cfg.controller.kind, cfg.estimator.kind)
    for group, got in zip(("plant", "controller", "estimator"), ran, strict=True):
        want = cfg.preset[group]
        if want is not None and got != want:
            raise ConfigError(
                f"{group}: experiment={cfg.name} fixes {group}={want}, got {group}={got}; "
                f"drop experiment= to run {group}={got} under another name"
            )


def check_nmpc(cfg: DictConfig) -> None:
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
    for key, low in (("maxiter", 1), ("starts", 1), ("multistart_seed", 0)):
        if int(cfg.controller[key]) < low:
            raise ConfigError(
                f"controller.{key}: must be an integer >= {low}, got {cfg.controller[key]}"
            )
    if not float(cfg.controller.tol) > 0.0:
        raise ConfigError(
            f"controller.tol: must be > 0 (IPOPT's tolerance), got {cfg.controller.tol}"
        )
