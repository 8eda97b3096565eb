"""The ledger's alternative readings as switches of the multiverse, each with its reason.

A switch is a set of config settings plus the plants and controllers it applies to
(:data:`SWITCHES`, with a reason per option): the configs refuse unknown keys, and some
readings only exist for some plants (A11 Ts is a CSTR key, A15 GPC's orders a GPC key,
A3 is model 1's A). :func:`applies` says whether a switch reaches a run (its composed
config holds every key, its plant and controller are the switch's, and the run does not
set one of the keys itself):
:mod:`experiments.studies.multiverse` runs every switch of :data:`SWITCHES`, so a
reading added here reaches the CSV, the robustness labels and the report with no other
edit.

The joint primary readings (:data:`JOINT`, method §12.1) put every ledger entry at a
primary value of :func:`experiments.paper.grades.primary` at once: one composite per
combination of the tied entries' primary values (:func:`joint_readings`, derived from
:data:`~experiments.paper.grades.READINGS` and :data:`SWITCHES`). A run gets only the
settings of the values whose switch reaches it (:func:`joint_settings`, by
:func:`applies`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cache

from ..app.compose import compose_config
from ..app.schemas import CSTRConfig
from ..app.settings import has_keys, settings
from ..claims.keys import RunKey, Value
from ..claims.robust import JOINT
from ..paper.grades import DEFAULT_VALUE, READINGS, Reading, primary

DIFF_PLANTS = ("model1", "model2", "model3", "model4", "custom")  # difference-equation plants
DEFAULT = DEFAULT_VALUE  # the option name of the ledger's default reading


@dataclass(frozen=True)
class Switch:
    """One alternative reading of one ledger item, as config settings.

    Attributes
    ----------
    ledger
        The ledger id (A1 … A19).
    option
        A short name of the reading (also the figure's column label).
    settings
        The config settings that make the reading.
    reason
        Why this is the alternative reading and why it applies where it does.
    plants
        Plant names (``cfg.plant.name``) it applies to; ``None``: every plant with the keys.
    controllers
        Controller kinds it applies to; ``None``: every controller with the keys.
    """

    ledger: str
    option: str
    settings: tuple[tuple[str, Value], ...]
    reason: str
    plants: tuple[str, ...] | None = None
    controllers: tuple[str, ...] | None = None

    @property
    def label(self) -> str:
        """``A1 noise_var=0.0001``: the ledger id and the option."""
        return f"{self.ledger} {self.option}"


def _cstr_ts(ts: float) -> tuple[tuple[str, Value], ...]:
    """Ts = ``ts`` min with the RK4 sub-step kept at the default's (as C6d's sweep does)."""
    h = CSTRConfig.Ts_min / CSTRConfig.n_sub
    return (("plant.Ts_min", float(ts)), ("plant.n_sub", max(CSTRConfig.n_sub, math.ceil(ts / h))))


SWITCHES: tuple[Switch, ...] = (
    Switch(
        "A1",
        "noise_var=1e-4",
        (("plant.noise_var", 1e-4),),
        "The other printed variance (§3.1); the CSTR has no equation noise (A18).",
        plants=DIFF_PLANTS,
    ),
    Switch(
        "A2",
        "period=25",
        (("period", 25),),
        "Half the default period: eight setpoint segments in 200 samples; the paper "
        "gives no period for models 1–4 and the CSTR's is applied everywhere by default.",
    ),
    Switch(
        "A2",
        "period=100",
        (("period", 100),),
        "Twice the default period: two segments, more time to settle each step.",
    ),
    Switch(
        "A3",
        "A=[1,-0.7771]",
        (("plant.A", "[1.0,-0.7771]"),),
        "Table 1's printed model-1 A read as first order (the two q^-1 terms summed); "
        "only model 1 is concerned.",
        plants=("model1",),
    ),
    Switch(
        "A4",
        "future_x=zero",
        (("controller.future_x", "zero"),),
        "The other convention for x beyond Nu; an NLGPC key.",
        controllers=("nlgpc",),
    ),
    Switch(
        "A5",
        "bilinear_lag=1",
        (("plant.bilinear_lag", 1),),
        "Eq. 61 as printed pairs u(t−1) with y(t−2); only model 4 is bilinear (the "
        "controller's model follows the plant's lag).",
        plants=("model4",),
    ),
    Switch(
        "A6",
        "predictor=parallel",
        (("controller.predictor", "parallel"),),
        "Eq. 23's parallel-model form under adaptation; an NLGPC key.",
        controllers=("nlgpc",),
    ),
    Switch(
        "A7",
        "regressors=incremental",
        (("estimator.regressors", "incremental"),),
        "Δ-differenced regressors, the other usual RLS form; an RLS key (not the fixed estimator).",
    ),
    Switch(
        "A8",
        "dead_zone=0",
        (("estimator.dead_zone", 0.0),),
        "No dead zone: the adaptation never switches off.",
    ),
    Switch(
        "A8",
        "dead_zone=0.01",
        (("estimator.dead_zone", 1e-2),),
        "Ten times the default threshold (C6's sweep range).",
    ),
    Switch(
        "A9",
        "forgetting=0.98",
        (("estimator.forgetting", 0.98),),
        "The low end of the paper's range 0.98–1.",
    ),
    Switch(
        "A10",
        "b_sign=positive",
        (("estimator.b_sign", "positive"),),
        "Paper-literal b_0j = +1 also for the CSTR (negative gain); models 1–4 have a "
        "positive gain, so there it changes nothing.",
    ),
    Switch(
        "A10",
        "theta0_small=1e-6",
        (("estimator.theta0_small", 1e-6),),
        '"Very small numbers" read as 1e-6 instead of 1e-3.',
    ),
    Switch(
        "A10",
        "theta0_b=0.001",
        (("estimator.theta0_b", 1e-3),),
        '§3.2: the CSTR\'s "a1, b1, and b2 were initialized to small numbers": b = −0.001 '
        "(the gain's sign, with a1 at the default 1e-3) instead of −1; a CSTR reading.",
        plants=("cstr",),
    ),
    Switch(
        "A10",
        "theta0_b=-0.001",
        (("estimator.theta0_b", -1e-3),),
        "§3.2's small numbers with the other sign (b = +0.001: the text gives none); a CSTR "
        "reading.",
        plants=("cstr",),
    ),
    Switch(
        "A11",
        "Ts=0.5",
        _cstr_ts(0.5),
        "Half the default CSTR sampling interval; a CSTR key.",
        plants=("cstr",),
    ),
    Switch(
        "A11",
        "Ts=2",
        _cstr_ts(2.0),
        "Twice the default CSTR sampling interval (RK4 sub-step kept); a CSTR key.",
        plants=("cstr",),
    ),
    Switch(
        "A12",
        "scaling=raw",
        (("plant.scaling", "raw"),),
        "Raw units (K, kg/h) with the paper's tuning as printed; a CSTR key.",
        plants=("cstr",),
    ),
    Switch(
        "A13",
        "To0=483",
        (("plant.To0", 483.0),),
        "A start 10 K (one setpoint step) above the first setpoint; a CSTR key.",
        plants=("cstr",),
    ),
    Switch(
        "A14",
        "root_rule=nearest",
        (("controller.root_rule", "nearest"),),
        "Any real root in bounds closest to u(t−1); an NLGPC key.",
        controllers=("nlgpc",),
    ),
    Switch(
        "A14",
        "root_rule=newton",
        (("controller.root_rule", "newton"),),
        "Paper-literal Newton iteration (eq. 55–57); an NLGPC key.",
        controllers=("nlgpc",),
    ),
    Switch(
        "A15",
        "orders=plant",
        (("controller.orders", "plant"),),
        "GPC's orders from the plant's linear part instead of the §8 selection; a GPC key.",
        controllers=("gpc",),
    ),
    Switch(
        "A16",
        "N1=1",
        (("controller.N1", 1),),
        "The text's rule N1 = d + 1 = 1; not on C7's plants, whose horizons are set "
        "for their own dead time.",
        plants=(*DIFF_PLANTS[:4], "cstr"),
    ),
    Switch(
        "A17",
        "preview=false",
        (("controller.preview", False),),
        "No setpoint preview: w held at its current value over the horizon.",
    ),
    Switch(
        "A18",
        "noise_std=0.1",
        (("plant.noise_std", 0.1),),
        "Measurement noise σ = 0.1 K on the CSTR (C6b's level); a CSTR key.",
        plants=("cstr",),
    ),
    Switch(
        "A19",
        "start=identified",
        (("estimator.start", "identified"),),
        "GPC (and NLGPC, for symmetry) started from a least-squares fit of its own model on "
        'the §8 identification data (§3.1: the best-fitting CARMA models "were used in the '
        'GPC design routine") instead of b_0j = 1 and 1e-3; an RLS key, difference-equation '
        "plants only (the CSTR has no identification experiment).",
        plants=DIFF_PLANTS,
    ),
    Switch(
        "A19",
        "start=identified_gpc",
        (("estimator.start", "identified"),),
        "GPC alone started from its fitted CARMA model (§3.1: the best-fitting CARMA models "
        '"were used in the GPC design routine"), NLGPC from b01 = b02 = 1 and very small '
        "numbers as §3.1 prints: the asymmetric reading; difference-equation plants only.",
        plants=DIFF_PLANTS,
        controllers=("gpc",),
    ),
)


@cache
def _config(key: RunKey):
    return compose_config(list(key.overrides()))


def applies(switch: Switch, key: RunKey) -> bool:
    """Whether ``switch`` is applied to the run ``key`` (see the module docstring)."""
    own = {k for k, _ in key.settings}
    if any(k in own for k, _ in switch.settings):
        return False
    cfg = _config(key)
    s = settings(cfg)
    if switch.plants is not None and s.plant not in switch.plants:
        return False
    if switch.controllers is not None and s.controller not in switch.controllers:
        return False
    return has_keys(cfg, (k for k, _ in switch.settings))


PLANT_GROUPS: dict[str, tuple[str, ...]] = {"models 1–4": DIFF_PLANTS, "the CSTR": ("cstr",)}
"""The plants a value competes on (method §12.1): a reading that reaches only some plants
(A10's small starts: the CSTR) is primary only there, and the rest keep their own."""


@dataclass(frozen=True)
class JointReading:
    """Every ledger entry at one of its primary values at once (method §12.1).

    Attributes
    ----------
    name
        ``P1``, ``P2`` …, in the order of :func:`joint_readings`.
    values
        ``(entry, value, group)`` for every entry whose primary reading is not the
        default alone, in :data:`~experiments.paper.grades.READINGS`'s order; ``group`` is
        ``""`` where the entry's primary values are the same on every plant group, else
        the :data:`PLANT_GROUPS` key the value is chosen for (A10: one value on models 1–4,
        one on the CSTR). The other entries are at the default.
    """

    name: str
    values: tuple[tuple[str, str, str], ...]

    @property
    def ledger(self) -> str:
        """:data:`JOINT`: the multiverse's ``ledger`` column."""
        return JOINT

    @property
    def option(self) -> str:
        """``P1[A1 default on models 1–4; A4 future_x=zero; …]``: the multiverse's
        ``option`` column (:func:`experiments.claims.headline.parse_joint` reads it back)."""
        parts = [f"{e} {v}" + (f" on {g}" if g else "") for e, v, g in self.values]
        return f"{self.name}[{'; '.join(parts)}]"

    @property
    def label(self) -> str:
        """The option (as :attr:`Switch.label` is the ledger id and option)."""
        return self.option


def switch_of(entry: str, value: str, switches: tuple[Switch, ...] = SWITCHES) -> Switch | None:
    """The switch of ``entry``'s ``value`` (``None`` for the default); ``ValueError`` if none."""
    if value == DEFAULT_VALUE:
        return None
    for sw in switches:
        if sw.ledger == entry and sw.option == value:
            return sw
    raise ValueError(f"readings {entry}: value {value!r} has no switch in SWITCHES")


def reaches(entry: str, value: str, plants: tuple[str, ...],
            switches: tuple[Switch, ...] = SWITCHES) -> bool:  # fmt: skip
    """Whether ``value`` of ``entry`` can reach a run on one of ``plants`` (the default and
    an analysis choice, X1–X4, reach every run)."""
    sw = None if entry.startswith("X") else switch_of(entry, value, switches)
    return sw is None or sw.plants is None or bool(set(sw.plants) & set(plants))


def primary_by_group(
    entry: str,
    values: tuple[Reading, ...],
    switches: tuple[Switch, ...] = SWITCHES,
) -> dict[str, tuple[str, ...]]:
    """``group → primary value(s)`` of ``entry``: the rule applied per plant group to the
    values that reach it (:data:`PLANT_GROUPS`)."""
    return {
        g: primary(tuple(r for r in values if reaches(entry, r.value, p, switches)))
        for g, p in PLANT_GROUPS.items()
    }


def joint_readings(
    readings: dict[str, tuple[Reading, ...]] = READINGS,
    switches: tuple[Switch, ...] = SWITCHES,
) -> tuple[JointReading, ...]:
    """The joint primary readings: the product of every ledger entry's primary values.

    Per entry the rule is applied on each plant group (:func:`primary_by_group`); where
    every group has the same primary values the entry is one factor, else one factor per
    group whose primary is not the default alone. Only the entries with a switch
    (A1–A19) take part: an analysis choice (X1–X4) re-judges runs and its primary value
    must be the default (``ValueError`` otherwise, so a grade that moves one is not
    silently dropped).
    """
    ledgers = {sw.ledger for sw in switches}
    axes: list[list[tuple[str, str, str]]] = []
    for entry, values in readings.items():
        if entry not in ledgers:
            chosen = primary(values)
            if chosen != (DEFAULT_VALUE,):
                raise ValueError(
                    f"readings {entry}: primary {chosen} is not the default, and the joint "
                    "reading runs only the ledger's switches"
                )
            continue
        bad = [r.value for r in values if " " in r.value]
        if bad:
            raise ValueError(f"readings {entry}: values {bad} hold a space")
        by = primary_by_group(entry, values, switches)
        sets = set(by.values())
        groups = [("", sets.pop())] if len(sets) == 1 else list(by.items())
        for g, chosen in groups:
            if chosen != (DEFAULT_VALUE,):
                axes.append([(entry, v, g) for v in chosen])
    return tuple(
        JointReading(f"P{i}", tuple(combo))
        for i, combo in enumerate(itertools.product(*axes), start=1)
    )


def joint_settings(
    joint: JointReading,
    key: RunKey,
    switches: tuple[Switch, ...] = SWITCHES,
) -> tuple[tuple[str, Value], ...]:
    """The settings ``joint`` gives the run ``key``, in :data:`SWITCHES`'s order.

    A value is applied where its switch reaches the run (:func:`applies`) and, if it was
    chosen for a plant group, the run's plant is in that group. Settings come in
    :data:`SWITCHES`'s order, so two joint readings that give a run the same values give
    it the same key (the run is made once).
    """
    plant = settings(_config(key)).plant
    use: set[Switch] = set()
    for entry, value, group in joint.values:
        sw = switch_of(entry, value, switches)
        if sw is None or (group and plant not in PLANT_GROUPS[group]):
            continue
        if applies(sw, key):
            use.add(sw)
    return tuple(kv for sw in switches if sw in use for kv in sw.settings)


JOINT_READINGS: tuple[JointReading, ...] = joint_readings()
"""The joint primary readings of :data:`~experiments.paper.grades.READINGS` (``P1`` …)."""
