"""The claims' runs as typed keys: one configuration (:class:`RunKey`) and the seeds it
runs with (:class:`Task`).

A :class:`RunKey` is an experiment preset and the typed settings on top of it
(``controller.lam = 0.01``, ``plant.Ts_min = 2.0`` …). Its command-line overrides are
derived from it, never parsed back: the claim code reads ``key.get("plant.Ts_min")``.
"""

from __future__ import annotations

from dataclasses import dataclass

Value = str | int | float | bool
Settings = tuple[tuple[str, Value], ...]
NOISE_FREE: tuple[str, Value] = ("plant.noise_var", 0)  # a run without the plant's noise


@dataclass(frozen=True)
class RunKey:
    """One configuration the claims run: ``experiment`` and typed ``settings`` on top.

    ``group`` tells runs with the same settings apart by purpose (``"c5"``,
    ``"c7"`` …); it is not an override. An empty ``experiment`` composes the
    primary config with the settings alone (the C7 plants).
    """

    experiment: str
    settings: Settings = ()
    group: str = ""

    def overrides(self) -> tuple[str, ...]:
        """The command-line overrides that compose this configuration."""
        head = (f"experiment={self.experiment}",) if self.experiment else ()
        return (*head, *(f"{k}={_text(v)}" for k, v in self.settings))

    def get(self, name: str, default: Value | None = None) -> Value | None:
        """The value of setting ``name`` (``default`` if the key does not set it)."""
        return next((v for k, v in self.settings if k == name), default)

    def with_(self, *settings: tuple[str, Value]) -> RunKey:
        """This key with more settings."""
        return RunKey(self.experiment, (*self.settings, *settings), self.group)

    def __str__(self) -> str:
        parts = [self.group] if self.group else []
        parts += [self.experiment] if self.experiment else []
        parts += [f"{k}={_text(v)}" for k, v in self.settings]
        return "/".join(parts)


def _text(v: Value) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


@dataclass(frozen=True)
class Task:
    """One key and the seeds it runs with."""

    key: RunKey
    seeds: tuple[int, ...]
