"""Compose configs in-process (Hydra's compose API), for reproduce, claims and tests."""

from __future__ import annotations

from collections.abc import Sequence

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig

from .io import CONFIGS
from .schemas import register


def compose_config(overrides: Sequence[str] = ()) -> DictConfig:
    """The config ``python -m experiments.run <overrides>`` would run."""
    register()
    if not GlobalHydra.instance().is_initialized():
        initialize_config_dir(config_dir=str(CONFIGS), version_base="1.3")
    return compose(config_name="config", overrides=list(overrides))
