"""The command line's overrides checked before Hydra sees them: one line per mistake.

Hydra reports an unknown key (``plant.foo=1``), a value of the wrong type
(``controller.N1=abc``) or a missing option (``plant=nosuch``) in several lines and
exit status 1, and lists the schemas among the options. :func:`check_overrides` finds
the same mistakes first, on the config :func:`~experiments.app.compose.compose_config`
builds, and raises a :class:`~experiments.app.errors.ConfigError` whose one line names
the key and what is allowed (exit status 2, nothing created). Overrides it does not
model (``+key=``, ``~key``, ``hydra.*``, ``key@pkg=``, range or glob sweeps) are left to
Hydra. A choice sweep (``controller.lam=0.1,1``) is checked value by value.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from .compose import GROUPS, compose_config
from .errors import ConfigError
from .io import CONFIGS


def options(group: str) -> list[str]:
    """The options of a config group a user may choose (the YAML files, schemas excluded)."""
    return sorted(p.stem for p in (CONFIGS / group).glob("*.yaml"))


def _values(ov: Any) -> list[Any] | None:
    """The values of one override: one, the choices of a choice sweep, None otherwise."""
    from hydra.core.override_parser.types import ChoiceSweep

    if not ov.is_sweep_override():
        return [ov.value()]
    value = ov.value()
    return list(value.list) if isinstance(value, ChoiceSweep) else None


def _allowed(cfg: DictConfig, key: str) -> str:
    parent = key.rpartition(".")[0]
    node = OmegaConf.select(cfg, parent) if parent else cfg
    if isinstance(node, DictConfig):
        where = parent or "the config"
        return f"not a key of {where}; allowed: " + ", ".join(str(k) for k in node)
    return f"{parent} holds no keys"


def check_overrides(args: Sequence[str]) -> None:
    """Raise :class:`ConfigError` (one line) for the first override Hydra would refuse.

    ``args`` are the command line's arguments after the program name; flags (``-m``,
    ``--help`` …) are skipped.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.core.override_parser.types import OverrideType
    from hydra.errors import HydraException

    words = [a for a in args if not a.startswith("-")]
    if not words:
        return
    try:
        parsed = OverridesParser.create().parse_overrides(words)
    except HydraException as e:
        first = str(e).strip().splitlines()[0]
        raise ConfigError(f"command line: {first}") from None
    choices: list[str] = []
    updates: list[tuple[str, list[Any]]] = []
    for ov in parsed:
        key = ov.key_or_group
        if (
            ov.type != OverrideType.CHANGE
            or ov.package is not None
            or ov.is_hydra_override()
            or key == "hydra"
            or key.startswith("hydra.")
        ):
            continue
        values = _values(ov)
        if values is None:
            continue
        if key in GROUPS:
            allowed = options(key)
            for v in values:
                if not isinstance(v, str) or v not in allowed:
                    raise ConfigError(f"{key}: no option {v!r}; allowed: {', '.join(allowed)}")
            choices.append(f"{key}={values[0]}")
        elif "/" not in key:
            updates.append((key, values))
    if not updates:
        return
    base = compose_config(choices)
    for key, values in updates:
        for v in values:
            cfg = copy.deepcopy(base)
            try:
                OmegaConf.update(cfg, key, v, merge=True)
            except OmegaConfBaseException as e:
                full = getattr(e, "full_key", None) or key
                msg = str(e).strip().splitlines()[0]
                if "not in" in msg or "Key '" in msg:
                    raise ConfigError(f"{key}: {_allowed(base, key)}") from None
                raise ConfigError(f"{full}: {msg}") from None
