"""The fast composition (experiments.app.compose) gives Hydra's config for every pattern used.

:func:`compose_config` builds configs with OmegaConf instead of Hydra's compose API
(milliseconds instead of ~0.4 s); it must give the config Hydra gives, node for
node: the same values, the same node types (a structured ``HammersteinConfig``
keeps refusing a string for ``A``), the same flags. The patterns are read off the
project itself: every preset of the registry, every combination of the group
options, a preset with a group override, the claims' runs (both stages), every
multiverse switch on every claims run it applies to, the constraints study's
cases, the tuning map's structural settings, the yardsticks' and disturbances'
runs, and the hand-written overrides of the tests (about 1800 lists). Hydra is
asked (~0.3 s each) for the patterns that exercise something new: a combination
of group choices, or a key of a group option with a value of a new shape
(``controller.lam=0.1`` and ``=1.0`` are one shape), about 70.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest
from omegaconf import DictConfig, ListConfig, OmegaConf

from experiments.app import compose
from experiments.app.compose import compose_config, hydra_compose
from experiments.app.io import CONFIGS
from experiments.paper.registry import EXPERIMENTS

GROUP_OPTIONS = {g: sorted(p.stem for p in (CONFIGS / g).glob("*.yaml")) for g in compose.GROUPS}

HAND = [  # from the tests and the README: custom plants, types that convert, nulls, bools
    ["plant=custom", "plant.A=[1,-1.2,0.35]", "plant.B=[[0.5,0.2],[0.1],[0.05]]", "plant.d=1"],
    ["plant=custom", "plant.A=[1,-0.5]", "plant.B=[[1,0],[0]]"],
    ["plant=model2", "plant.B=[[0.01,0.05,0.04],[0.021,0.003]]"],
    ["plant=model2", "setpoints=[0.5,-2.0]", "controller.lam=0.5"],
    ["experiment=fig3", "samples=250", "plant.load_step=[125,0.2]"],
    ["experiment=fig3", "samples=300", "plant.drift=[50,200,1.5]"],
    ["experiment=fig8", "samples=250", "plant.Ti_step=[125,458.0]"],
    ["experiment=fig8", "controller.du_max=500", "samples=60"],
    ["experiment=fig1", "seed=5", "n_seeds=3", "all_trajectories=true"],
    ["plant=cstr", "plant.To0=null", "plant.scaling=raw", "controller.model.nA=2"],
    ["plant=model3", "controller=gpc", "controller.orders=plant", "controller.model.nB=[1]"],
    ["experiment=fig3", "estimator.start=identified", "controller.T=[1.0,-0.8]"],
    ["experiment=fig3", "plant=model1"],  # the command line's group wins over the preset's
    ["experiment=fig8", "controller=gpc"],
    ["experiment=fig3", "name=other", "max_trajectory_mb=1"],
]


def _project_patterns() -> Iterator[tuple[str, ...]]:
    yield ()
    for name in EXPERIMENTS:
        yield (f"experiment={name}",)
    for p in GROUP_OPTIONS["plant"]:
        for c in GROUP_OPTIONS["controller"]:
            for e in GROUP_OPTIONS["estimator"]:
                yield (f"plant={p}", f"controller={c}", f"estimator={e}")
    for ov in HAND:
        yield tuple(ov)
    from experiments.claims import CLAIMS
    from experiments.claims.evaluate import plan_stage1
    from experiments.claims.plan import variant_keys

    keys = [t.key for t in plan_stage1(CLAIMS, (0,))]
    keys += [k for c in ("C2", "C3") for k in variant_keys(c, 1.0)]
    for key in keys:
        yield key.overrides()
    from experiments.studies.multiverse import SWITCHES, applies

    for sw in SWITCHES:
        for key in keys:
            if applies(sw, key):
                yield key.with_(*sw.settings).overrides()
    from experiments.studies.constraints import NU_CASES, NU_RATE_CASES, RATE_CASES

    for _, _, preset, ov in RATE_CASES + NU_CASES + NU_RATE_CASES:
        yield (f"experiment={preset}", *ov)
    from experiments.studies.tuning_map import MODELS, structurals

    for st in structurals():
        for model in MODELS:
            yield (f"plant={model}", "controller=gpc", *st.overrides())
    from experiments.studies.yardsticks import PRESETS  # (the disturbances: in the claims' runs)

    for pair in PRESETS.values():
        for ov in pair:
            yield tuple(ov)
            if "plant=cstr" not in ov and "experiment=fig8" not in ov:
                yield (*ov, "estimator=fixed", "plant.noise_var=0")


def _shape(value: Any) -> str:
    if isinstance(value, list):
        return "[" + ",".join(sorted({_shape(v) for v in value})) + "]"
    return type(value).__name__


def _features(overrides: tuple[str, ...]) -> set[tuple[Any, ...]]:
    """What a pattern exercises: its resolved group choices (preset and command line), and
    per key override the key, its group's option and the shape of its value."""
    planned = compose._plan(overrides)
    assert planned is not None, f"the fast path does not take {overrides}"
    chosen, updates = planned
    primary = compose._primary(CONFIGS)
    assert primary is not None
    choices = dict(primary["choices"])
    if "experiment" in chosen:
        preset = compose._option(CONFIGS, "experiment", chosen["experiment"])
        assert preset is not None
        choices.update(preset["choices"])
    choices.update(chosen)
    out: set[tuple[Any, ...]] = {("choices", tuple(sorted(choices.items())))}
    for k, v in updates:
        out.add((k, choices.get(k.split(".")[0]), _shape(v)))
    return out


def _patterns() -> list[tuple[str, ...]]:
    """The project's patterns, each kept if it exercises something no earlier one did."""
    seen: set[tuple[Any, ...]] = set()
    kept = []
    for ov in dict.fromkeys(tuple(p) for p in _project_patterns()):
        new = _features(ov) - seen
        if new:
            seen |= new
            kept.append(ov)
    return kept


def assert_same_node(a: Any, b: Any, path: str = "") -> None:
    """Same Python type, metadata (types, flags) and value at every node of two configs."""
    assert type(a) is type(b), (path, type(a), type(b))
    ma, mb = a._metadata, b._metadata
    for name in ("ref_type", "object_type", "optional", "key", "flags", "key_type", "element_type"):
        assert getattr(ma, name, None) == getattr(mb, name, None), (path, name)
    if isinstance(a, DictConfig | ListConfig):
        assert (a._is_none(), a._is_missing()) == (b._is_none(), b._is_missing()), path
        if a._is_none() or a._is_missing():
            return
        keys = list(a.keys()) if isinstance(a, DictConfig) else list(range(len(a)))
        assert keys == (list(b.keys()) if isinstance(b, DictConfig) else list(range(len(b)))), path
        for k in keys:
            assert_same_node(a._get_node(k), b._get_node(k), f"{path}.{k}")
    else:
        assert repr(a._value()) == repr(b._value()), (path, a._value(), b._value())


PATTERNS = _patterns()


@pytest.mark.slow
@pytest.mark.parametrize("overrides", PATTERNS, ids=" ".join)
def test_fast_composition_is_hydras(overrides: tuple[str, ...]) -> None:
    fast = compose._fast(tuple(overrides), CONFIGS)
    assert fast is not None, f"the fast path does not compose {overrides}"
    ref = hydra_compose(list(overrides))
    assert OmegaConf.to_yaml(fast) == OmegaConf.to_yaml(ref)
    assert_same_node(fast, ref)


def test_the_patterns_cover_the_project() -> None:
    """A guard on the enumeration: every preset, claim family and study contributes."""
    assert len(PATTERNS) > 40
    flat = {o for p in PATTERNS for o in p}
    for name in EXPERIMENTS:
        assert f"experiment={name}" in flat
    for group in ("plant", "controller", "estimator"):
        assert {f"{group}={o}" for o in GROUP_OPTIONS[group]} <= flat


def test_a_copy_each_call_and_hydras_errors() -> None:
    """The cache never leaks a caller's change; what only Hydra composes goes to Hydra."""
    from hydra.errors import ConfigCompositionException

    a = compose_config(["experiment=fig3"])
    a.seed = 7
    a.controller.lam = 3.0
    b = compose_config(["experiment=fig3"])
    assert (b.seed, b.controller.lam) == (0, 1e-4)
    for bad in (["plant.foo=1"], ["controller.root_rule=bogus"], ["plant=nosuch"], ["seed=x"]):
        with pytest.raises(ConfigCompositionException):  # Hydra's exception, Hydra's message
            compose_config(bad)
    others = (["+extra=1"], ["seed=0,1"], ["hydra.run.dir=x"], ["plant=model1", "plant=model2"])
    for other in others:
        assert compose._plan(tuple(other)) is None
    assert OmegaConf.select(compose_config(["+extra=1"]), "extra") == 1  # Hydra composes it
