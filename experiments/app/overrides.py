"""The command line's overrides checked before Hydra sees them: one line per mistake.

Hydra reports an unknown key, a wrong type or a missing option in several lines and
status 1, listing the schemas among the options. :func:`check_overrides` finds them first
on the config :func:`~experiments.app.compose.compose_config` builds, with each value
checked as the run checks it (:func:`~experiments.app.validate.check_value`), and raises a
one-line :class:`~experiments.app.entry.ConfigError` (status 2, nothing created). Overrides it does
not model (``+key=``, ``~key``, ``hydra.*``, ``key@pkg=``, range or glob sweeps) are left
to Hydra; ``hydra.searchpath`` adds a user's options; a choice sweep is checked value by
value.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from .compose import GROUPS, compose_config
from .entry import ConfigError
from .io import CONFIGS
from .validate import check_value, unknown_key


def options(group: str, searchpath: Sequence[str] = ()) -> list[str]:
    """The options of a config group a user may choose (the YAML files, schemas excluded),
    with those of the user's config folders on ``hydra.searchpath`` (``file://`` and
    ``pkg://`` entries)."""
    found = {p.stem for p in (CONFIGS / group).glob("*.yaml")}
    for folder in searchpath_dirs(searchpath):
        found |= {p.stem for p in (folder / group).glob("*.yaml")}
    return sorted(found)


def searchpath_dirs(searchpath: Sequence[str]) -> list[Path]:
    """The folders of ``hydra.searchpath`` entries (``file://DIR``, ``pkg://PACKAGE``)."""
    import importlib.util

    out = []
    for entry in searchpath:
        entry = str(entry)
        if entry.startswith("file://"):
            out.append(Path(entry.removeprefix("file://")))
        elif entry.startswith("pkg://"):
            try:
                spec = importlib.util.find_spec(entry.removeprefix("pkg://").replace("/", "."))
            except (ImportError, ValueError):
                spec = None
            if spec is not None:  # else Hydra reports the unknown package itself
                out.extend(Path(p) for p in spec.submodule_search_locations or ())
    return out


def _values(ov: Any) -> list[Any] | None:
    """The values of one override: one, the choices of a choice sweep, None otherwise."""
    from hydra.core.override_parser.types import ChoiceSweep

    if not ov.is_sweep_override():
        return [ov.value()]
    value = ov.value()
    return list(value.list) if isinstance(value, ChoiceSweep) else None


# Hydra's flags that each choose what the command does: at most one of them
_MODE_FLAGS = ("--run -r", "--multirun -m", "--cfg -c", "--info -i", "--shell-completion -sc")
_MODES = {flag: pair.split()[0] for pair in _MODE_FLAGS for flag in pair.split()}


def override_words(args: Sequence[str]) -> list[str]:
    """The overrides among a command line's arguments: Hydra's flags and their values
    (``--cfg job``, ``-p controller``, ``--info defaults``, ``-cn NAME``) left out.

    Two of the flags that choose what the command does (``-m --cfg job``) are a
    :class:`ConfigError` here (Hydra's own refusal is a traceback).
    """
    from hydra._internal.utils import get_args_parser

    takes: dict[str, str | int | None] = {}
    for action in get_args_parser()._actions:
        for flag in action.option_strings:
            takes[flag] = action.nargs
    modes = sorted({_MODES[a.partition("=")[0]] for a in args if a.partition("=")[0] in _MODES})
    if len(modes) > 1:
        raise ConfigError(
            f"command line: {' and '.join(modes)} together; give one of --run, --multirun, "
            "--cfg, --info, --shell-completion"
        )
    words, skip = [], False
    for i, arg in enumerate(args):
        if skip:
            skip = False
            continue
        if arg.startswith("-"):
            nargs = takes.get(arg, 0)  # "--cfg=job" is one word
            following = args[i + 1] if i + 1 < len(args) else None
            if nargs is None or (nargs == "?" and following and "=" not in following):
                skip = following is not None and not following.startswith("-")
            continue
        words.append(arg)
    return words


def check_overrides(args: Sequence[str]) -> None:
    """Raise :class:`ConfigError` (one line) for the first override Hydra would refuse.

    ``args`` are the command line's arguments after the program name; flags (``-m``,
    ``--help`` …) are skipped.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.core.override_parser.types import OverrideType
    from hydra.errors import HydraException

    words = override_words(args)
    if not words:
        return
    try:
        parsed = OverridesParser.create().parse_overrides(words)
    except HydraException as e:
        first = str(e).strip().splitlines()[0]
        raise ConfigError(f"command line: {first}") from None
    choices: list[str] = []
    updates: list[tuple[str, list[Any]]] = []
    searchpath: list[str] = []
    for ov in parsed:
        key = ov.key_or_group
        if key == "hydra.searchpath" and ov.type == OverrideType.CHANGE:
            value = ov.value()
            searchpath = [str(v) for v in value] if isinstance(value, list) else [str(value)]
            choices.append(ov.input_line)
            continue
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
            allowed = options(key, searchpath)
            for v in values:
                if not isinstance(v, str) or v not in allowed:
                    raise ConfigError(f"{key}: no option {v!r}; allowed: {', '.join(allowed)}")
            choices.append(f"{key}={values[0]}")
        elif "/" not in key:
            updates.append((key, values))
    if not updates:
        return
    from hydra.core.global_hydra import GlobalHydra

    started = GlobalHydra.instance().is_initialized()
    base = compose_config(choices)  # with a searchpath: Hydra's compose, which starts Hydra
    if searchpath and not started:
        GlobalHydra.instance().clear()  # the app's hydra.main starts its own
    for key, values in updates:
        for v in values:
            cfg = copy.deepcopy(base)
            try:
                OmegaConf.update(cfg, key, v, merge=True)
            except OmegaConfBaseException as e:
                full = getattr(e, "full_key", None) or key
                msg = str(e).strip().splitlines()[0]
                if "not in" in msg or "Key '" in msg:
                    raise ConfigError(unknown_key(base, key)) from None
                raise ConfigError(f"{full}: {msg}") from None
            except ValueError:  # OmegaConf's own, for a key under a list (plant.A.x=1)
                raise ConfigError(unknown_key(base, key)) from None
            # the run's own check of the key (experiments.app.schemas), the same one line:
            # a sweep's bad value (-m controller.lam=1,inf) is refused before job 0 runs
            check_value(cfg, key)
