"""Compose configs in-process: the config ``python -m experiments.run <overrides>`` would run.

    cfg = compose_config(["experiment=fig3", "controller.lam=0.01"])

Hydra's compose API (:func:`hydra_compose`) is the reference but costs about 0.4 s a call,
and the claims and studies compose hundreds of configs. :func:`compose_config` builds the
same config from the same files with OmegaConf: overrides parsed by Hydra's parser; group
choices resolved as Hydra does (the primary defaults, a preset's ``override /group:``
lines, then the command line's); the merge in Hydra's order (``base_config``, the primary
config, each option's schema then YAML, the preset's keys), cached per choice; then each
``key=value`` applied as Hydra applies it. Anything else (``+key=``, ``~key``,
``hydra.*``, sweeps, ``@package``, an option not a YAML file) and any error goes to
:func:`hydra_compose`, so the fast path never accepts what Hydra refuses
(tests/experiments/test_compose.py compares both).
"""

from __future__ import annotations

import copy
import re
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from .io import CONFIGS
from .schemas import STORE, register

GROUPS = ("plant", "controller", "estimator", "experiment")  # config groups an override selects
PRIMARY = "config"  # configs/config.yaml


def compose_config(overrides: Sequence[str] = ()) -> DictConfig:
    """The config ``python -m experiments.run <overrides>`` would run (a fresh copy each call)."""
    overrides = [str(o) for o in overrides]
    try:
        cfg = _fast(tuple(overrides), CONFIGS)
    except Exception:  # Hydra composes it again and reports its own error
        cfg = None
    return cfg if cfg is not None else hydra_compose(overrides)


def hydra_compose(overrides: Sequence[str] = ()) -> DictConfig:
    """Hydra's compose API on ``configs/``: the reference :func:`compose_config` follows."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    register()
    if not GlobalHydra.instance().is_initialized():
        initialize_config_dir(config_dir=str(CONFIGS), version_base="1.3")
    return compose(config_name=PRIMARY, overrides=list(overrides))


# --- the fast path -----------------------------------------------------------------------------


def _fast(overrides: tuple[str, ...], root: Path) -> DictConfig | None:
    """The composed config, or None where only Hydra can compose ``overrides``."""
    primary = _primary(root)
    if primary is None:
        return None
    planned = _plan(overrides)
    if planned is None:
        return None
    chosen, updates = planned
    choices = dict(primary["choices"])
    if "experiment" in chosen:
        preset = _option(root, "experiment", chosen["experiment"])
        if preset is None:
            return None
        choices.update(preset["choices"])
    choices.update(chosen)
    base = _composed(root, tuple(sorted(choices.items())))
    if base is None:
        return None
    cfg = copy.deepcopy(base)
    for key, value in updates:
        OmegaConf.update(cfg, key, value, merge=True)
    return cfg


@cache
def _parser() -> Any:
    from hydra.core.override_parser.overrides_parser import OverridesParser

    return OverridesParser.create()


@cache
def _parse(override: str) -> Any:
    """One override parsed by Hydra's parser (as ``parse_overrides`` parses each of a list);
    kept, since the project composes the same few hundred strings thousands of times."""
    (ov,) = _parser().parse_overrides([override])
    return ov


@cache
def _plan(overrides: tuple[str, ...]) -> tuple[dict[str, str], tuple[tuple[str, Any], ...]] | None:
    """``(group choices, key updates)`` of plain overrides; None for any other kind."""
    from hydra.core.override_parser.types import OverrideType

    chosen: dict[str, str] = {}
    updates = []
    for ov in map(_parse, overrides):
        if ov.type != OverrideType.CHANGE or ov.package is not None or ov.is_sweep_override():
            return None
        key = ov.key_or_group
        if ov.is_hydra_override() or "/" in key or key == "hydra" or key.startswith("hydra."):
            return None
        value = ov.value()
        if key in GROUPS:
            if key in chosen or not isinstance(value, str):
                return None  # a group given twice or deselected (null): Hydra's to judge
            chosen[key] = value
        else:
            updates.append((key, value))
    return chosen, tuple(updates)


def _header_package(text: str) -> str | None:
    """The ``# @package`` of a YAML file's header (Hydra reads the leading comment lines)."""
    for line in text.splitlines():
        line = line.strip()
        if not line:
            continue
        if not re.match(r"^#\s*@", line):
            return None
        parts = line.lstrip("#").strip().split()
        if parts[0] == "@package" and len(parts) == 2:
            return parts[1]
    return None


@cache
def _primary(root: Path) -> dict[str, Any] | None:
    """configs/config.yaml: its default group choices and its own keys (``hydra`` aside)."""
    path = root / f"{PRIMARY}.yaml"
    node = OmegaConf.load(path)
    if _header_package(path.read_text(encoding="utf-8")) is not None:
        return None
    defaults = list(node.pop("defaults", []))
    node.pop("hydra", None)
    expected = ["base_config", "_self_"]
    if [d for d in defaults if isinstance(d, str)] != expected or defaults[:2] != expected:
        return None
    choices: dict[str, str | None] = {}
    for entry in defaults[2:]:
        if not isinstance(entry, DictConfig) or len(entry) != 1:
            return None
        (group, option), *_ = entry.items()
        if group.startswith("override hydra/"):
            continue  # Hydra's own configuration, dropped from the task's config
        if group not in GROUPS or (option is not None and not isinstance(option, str)):
            return None
        choices[group] = option
    if tuple(choices) != GROUPS:
        return None
    return {"choices": choices, "self": node}


@cache
def _option(root: Path, group: str, name: str) -> dict[str, Any] | None:
    """A group option's YAML: its schema, its own keys and (a preset's) group overrides."""
    path = root / group / f"{name}.yaml"
    if not path.is_file():
        return None  # a ConfigStore entry or a typo: Hydra's to compose or refuse
    package = _header_package(path.read_text(encoding="utf-8"))
    node = OmegaConf.load(path)
    defaults = list(node.pop("defaults", []))
    if group == "experiment":  # a preset: only "override /group: option" lines, keys at the root
        if package != "_global_":
            return None
        choices = {}
        for entry in defaults:
            if not isinstance(entry, DictConfig) or len(entry) != 1:
                return None
            (k, option), *_ = entry.items()
            m = re.fullmatch(r"override /(\w+)", str(k))
            if m is None or m.group(1) not in GROUPS[:3] or not isinstance(option, str):
                return None
            choices[m.group(1)] = option
        return {"choices": choices, "self": node}
    if package is not None or not defaults or defaults[-1:] != ["_self_"] or len(defaults) != 2:
        return None
    schema = STORE.get((group, str(defaults[0])))
    if schema is None:
        return None
    return {"schema": schema, "self": node}


def _embed(package: str, node: Any) -> DictConfig:
    """``node`` placed at ``package`` of an empty config (Hydra's ``_embed_result_config``)."""
    out = OmegaConf.create()
    OmegaConf.update(out, package, node, merge=False)
    return out


@cache
def _composed(root: Path, choices: tuple[tuple[str, str | None], ...]) -> DictConfig | None:
    """The config of these group choices before any key override, in struct mode."""
    primary = _primary(root)
    assert primary is not None
    chosen = dict(choices)
    cfg = OmegaConf.create()
    cfg.merge_with(OmegaConf.structured(STORE[("", "base_config")]))
    cfg.merge_with(primary["self"])
    for group in GROUPS[:3]:
        name = chosen[group]
        option = None if name is None else _option(root, group, name)
        if option is None or "schema" not in option:
            return None
        cfg.merge_with(_embed(group, OmegaConf.structured(option["schema"])))
        cfg.merge_with(_embed(group, option["self"]))
    if chosen["experiment"] is not None:
        preset = _option(root, "experiment", str(chosen["experiment"]))
        if preset is None:
            return None
        cfg.merge_with(preset["self"])
    OmegaConf.set_struct(cfg, True)
    return cfg
