"""The one pass that checks a composed config against its description (:func:`check_config`).

The description is :mod:`experiments.app.schemas`: each key's type, where it applies
(the schema of the chosen option) and what it allows (its field's check). Called once,
first thing in :func:`experiments.app.build.build`, so before anything is simulated;
:func:`check_value` is also what the command line's overrides are checked with
(:mod:`experiments.app.overrides`), so a sweep's bad value is refused before job 0.
What only a library constructor can judge (``plant.A`` monic, the horizons) comes from
:func:`key`, which turns its ``ValueError`` into a :class:`ConfigError` naming the key.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import fields

from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from .entry import ConfigError
from .schemas import SCHEMAS, Check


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


def setpoint_levels(cfg: DictConfig) -> list[float]:
    """The setpoint levels: the top-level ``setpoints`` or else the plant's (A2)."""
    levels = cfg.setpoints if cfg.setpoints is not None else cfg.plant.setpoints
    return [float(v) for v in levels]


def check_setpoints(cfg: DictConfig) -> None:
    """At least one setpoint level, each finite, named by :func:`setpoints_key`."""
    levels, name = setpoint_levels(cfg), setpoints_key(cfg)
    if len(levels) < 1:
        raise ConfigError(f"{name}: must list at least one level, got []")
    if not all(math.isfinite(v) for v in levels):
        raise ConfigError(f"{name}: must be finite, got {levels}")


def nodes(cfg: DictConfig) -> dict[str, tuple[str, DictConfig]]:
    """Each node of ``cfg`` by dotted path, with the key of its schema in :data:`SCHEMAS`
    (``plant`` → ``plant/cstr``): where each key applies."""
    return {
        "": ("", cfg),
        "plant": (f"plant/{cfg.plant.get('kind', 'hammerstein')}", cfg.plant),
        "controller": (f"controller/{cfg.controller.get('kind', 'nlgpc')}", cfg.controller),
        "controller.model": ("controller.model", cfg.controller.model),
        "estimator": (f"estimator/{cfg.estimator.get('kind', 'rls')}", cfg.estimator),
        "preset": ("preset", cfg.preset),
    }


def check_config(cfg: DictConfig) -> None:
    """The one pass over a composed config, before anything is built or simulated.

    Against the schemas' description (:mod:`experiments.app.schemas`): the kinds, the
    keys each chosen option declares (:func:`check_known_keys`), each key's allowed
    values (:func:`check_value`); then the rules between keys (the setpoint levels,
    an ``experiment=`` preset, ``controller=nmpc``). The first mistake is a one-line
    :class:`ConfigError` naming the key as typed.
    """
    check_kinds(cfg)
    check_known_keys(cfg)
    check_required(cfg)
    for path, (schema_key, node) in nodes(cfg).items():
        for name, check in CHECKS[schema_key].items():
            _check(check, path, node, name)
    check_setpoints(cfg)
    check_preset(cfg)
    if cfg.controller.kind == "nmpc":
        check_nmpc(cfg)


CHECKS = {
    k: {f.name: f.metadata["check"] for f in fields(sc) if "check" in f.metadata}
    for k, sc in SCHEMAS.items()
}
"""Each schema's checked keys: ``{schema key: {field: check}}`` (the fields' metadata)."""


def check_required(cfg: DictConfig) -> None:
    """Refuse a key the chosen option leaves without a value (``???``)."""
    for path, (schema_key, node) in nodes(cfg).items():
        # a user plant's class first: its other keys mean nothing without it
        for f in sorted(fields(SCHEMAS[schema_key]), key=lambda f: f.name != "_target_"):
            if f.default == MISSING and OmegaConf.is_missing(node, f.name):
                where = f"{path}.{f.name}" if path else f.name
                if path == "plant" and cfg.plant.kind == "user":
                    raise ConfigError(
                        f"{where}: missing; plant=user needs plant._target_ (the class, e.g. "
                        "mymodule.MyPlant), plant.u_bounds and plant.setpoints"
                    )
                raise ConfigError(f"{where}: missing; give it a value ({where}=...)")


def check_value(cfg: DictConfig, dotted: str) -> None:
    """Refuse the value of the key ``dotted`` of ``cfg`` if its schema field's check
    does not allow it; a key without a check, or of no known node, passes."""
    path, _, name = dotted.rpartition(".")
    schema_key, node = nodes(cfg).get(path, ("", None))
    check = CHECKS.get(schema_key, {}).get(name) if node is not None else None
    if check is not None:
        _check(check, path, node, name)


def _check(check: Check, path: str, node: DictConfig, name: str) -> None:
    if name not in node or OmegaConf.is_missing(node, name):
        return
    try:  # an interpolation (seed=${oc.env:SEED}) resolves here
        value = node[name]
        if isinstance(value, DictConfig | ListConfig):
            value = OmegaConf.to_container(value, resolve=True)
    except OmegaConfBaseException as exc:
        where = f"{path}.{name}" if path else name
        raise ConfigError(f"{where}: {str(exc).strip().splitlines()[0]}") from None
    with key(path):
        check(name, value)


def check_known_keys(cfg: DictConfig) -> None:
    """Reject keys the option's schema does not declare (``+plant.foo=1`` gets past Hydra).

    Each group option has its own schema (NLGPC vs GPC, RLS vs fixed, Hammerstein vs
    CSTR), so a key that belongs to another option (``controller=gpc
    controller.root_rule=newton``) is refused too, naming the option it belongs to.
    """
    for path, (schema_key, node) in nodes(cfg).items():
        if schema_key not in SCHEMAS:
            group, _, kind = schema_key.partition("/")
            options = sorted(k.split("/")[1] for k in SCHEMAS if k.startswith(group + "/"))
            raise ConfigError(f"{group}.kind: must be one of {', '.join(options)}, got {kind!r}")
        allowed = {f.name for f in fields(SCHEMAS[schema_key])}
        extra = sorted(set(node.keys()) - allowed)
        if extra:
            raise ConfigError(unknown_key(cfg, f"{path}.{extra[0]}" if path else str(extra[0])))


_ABSENT = object()


def unknown_key(cfg: DictConfig, dotted: str) -> str:
    """The one-line message for the key ``dotted`` that ``cfg``'s chosen options do not
    declare: the option it belongs to, else the keys allowed there."""
    path, _, name = dotted.rpartition(".")
    where = nodes(cfg).get(path)
    if where is None or where[0] not in SCHEMAS:
        node = OmegaConf.select(cfg, path, default=_ABSENT) if path else cfg
        if node is _ABSENT:  # plant.args.x under plant=hammerstein: plant.args is the mistake
            return unknown_key(cfg, path)
        if isinstance(node, DictConfig):
            return f"{dotted}: not a key of {path}; allowed: " + ", ".join(map(str, node))
        return f"{dotted}: {path} holds no keys"
    schema_key = where[0]
    owners = [
        k.split("/")[1]
        for k, sc in SCHEMAS.items()
        if k.startswith(f"{path}/") and name in {f.name for f in fields(sc)}
    ]
    if owners:
        return (
            f"{dotted}: belongs to {path}={'/'.join(owners)}, not to the chosen "
            f"{path}={schema_key.split('/')[1]}"
        )
    allowed = sorted(f.name for f in fields(SCHEMAS[schema_key]))
    return f"{dotted}: unknown key; allowed: {', '.join(allowed)}"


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
    """``controller=nmpc`` is a true-model yardstick: a difference-equation plant, θ fixed,
    no rate limit."""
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
