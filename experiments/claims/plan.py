"""The GPC runs the claims share, as typed keys (:mod:`experiments.claims.keys`).

The grids and cases of the GPC λ sweeps (C2–C4) and the "much tuning" variants, and the
key of each run: those of C2 and C3's later stages too, :func:`variant_keys` (the variants
at the best λ) and :func:`persist_keys` (the persistence runs). Stage 1, every run before
the best GPC λ is known, is each claim's ``keys``, the later stages its ``later``
(:class:`~experiments.claims.spec.Claim`, gathered by
:func:`experiments.claims.evaluate.run_claims`);
:mod:`experiments.claims.execute` runs them. The ``-map`` runs take the tuning map's best
tuning from its CSV (:func:`experiments.claims.inputs.map_best_gpc`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from ..app.io import RESULTS
from ..app.schemas import GPCConfig
from .inputs import map_best_gpc
from .keys import NOISE_FREE, RunKey, Settings

# --- The runs ----------------------------------------------------------------------------------
# GPC's λ weights Δu²; model 2's static gain dy/du is ≈ 0.7 at y = 1 (u ≈ 2.1), so λ = 100
# weighs a unit input move like an output error of ~7 units: the grid runs from Table 1's
# loose tuning to very heavy penalisation, in decades.
GPC_LAMBDAS = (1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0)
# "After much tuning": at the best λ also the lowest forgetting factor of A9 and the other
# choice of GPC's model orders (A15), alone and together.
OTHER_ORDERS = "plant" if GPCConfig.orders == "selected" else "selected"
GPC_VARIANTS: dict[str, Settings] = {
    "forgetting=0.98": (("estimator.forgetting", 0.98),),
    f"orders={OTHER_ORDERS}": (("controller.orders", OTHER_ORDERS),),
    f"forgetting=0.98,orders={OTHER_ORDERS}": (
        ("estimator.forgetting", 0.98),
        ("controller.orders", OTHER_ORDERS),
    ),
}

# claim → (plant, NLGPC experiment, GPC experiment)
HAMMERSTEIN_PAIRS = {"C2": ("model2", "fig3", "fig4"), "C3": ("model3", "fig5", "fig6")}
# claim → (plant, GPC experiment) of every GPC λ sweep (C4's shows GPC on model 4 at its best λ)
GPC_SWEEPS = {
    "C2": ("model2", "fig4"),
    "C3": ("model3", "fig6"),
    "C4": ("model4", "model4_gpc"),
}


def gpc_key(exp: str, lam: float, variant: str = "") -> RunKey:
    """GPC experiment ``exp`` at weight ``lam``, optionally with a :data:`GPC_VARIANTS` entry."""
    extra = GPC_VARIANTS[variant] if variant else ()
    return RunKey(exp, (("controller.lam", float(lam)), *extra))


MAP_GROUP = "map"  # the runs at the tuning map's best tuning (the -map rows)
# "A persistent offset" (C2e-persists, C3e-persists): the best-tuned GPC again with setpoint
# segments PERSIST_PERIOD samples long, eight times the paper's 50, for the start-up and four
# segments (two of each level): an offset still there at their ends is no slow transient.
PERSIST_GROUP = "persist"
PERSIST_PERIOD = 400
PERSIST_SAMPLES = 5 * PERSIST_PERIOD


def persist_key(key: RunKey, noise_free: bool = False, long: bool = True) -> RunKey:
    """GPC run ``key`` in the persistence group: with :data:`PERSIST_PERIOD`-sample segments
    (``long``) or the paper's, with the paper's noise or without (``noise_free``)."""
    extra: Settings = (("period", PERSIST_PERIOD), ("samples", PERSIST_SAMPLES)) if long else ()
    nf: Settings = (NOISE_FREE,) if noise_free else ()
    return RunKey(key.experiment, (*key.settings, *extra, *nf), PERSIST_GROUP)


def map_best_key(claim: str, settings: Settings) -> RunKey:
    """GPC of ``claim`` (C2, C3) at the tuning map's best tuning ``settings``
    (:func:`map_best_settings`)."""
    return RunKey(HAMMERSTEIN_PAIRS[claim][2], settings, MAP_GROUP)


def map_best_settings(claims: Sequence[str], results_dir: Path = RESULTS) -> dict[str, Settings]:
    """Per claim of ``claims`` with ``-map`` rows (C2, C3): the tuning map's best GPC
    tuning on its plant, read from the map's CSV (refuses with one line without it)."""
    which = [c for c in HAMMERSTEIN_PAIRS if c in claims]
    if not which:
        return {}
    best = map_best_gpc(tuple(HAMMERSTEIN_PAIRS[c][0] for c in which), results_dir)
    return {c: best[HAMMERSTEIN_PAIRS[c][0]] for c in which}


def map_key_of(keys: Sequence[RunKey] | Mapping[RunKey, object], claim: str) -> RunKey:
    """The ``-map`` run of ``claim`` among ``keys`` (the one its stage 1 planned)."""
    gp = HAMMERSTEIN_PAIRS[claim][2]
    (key,) = [k for k in keys if k.group == MAP_GROUP and k.experiment == gp]
    return key


def persist_keys(key: RunKey) -> tuple[RunKey, ...]:
    """The persistence runs of GPC run ``key``: long segments with the paper's noise and
    without, and noise-free with the paper's segments (:func:`persist_key`)."""
    return (
        persist_key(key),
        persist_key(key, noise_free=True),
        persist_key(key, noise_free=True, long=False),
    )


def variant_keys(claim: str, lam: float) -> list[RunKey]:
    """The "much tuning" GPC runs of ``claim`` (C2, C3): each :data:`GPC_VARIANTS` at ``lam``."""
    return [gpc_key(HAMMERSTEIN_PAIRS[claim][2], lam, variant) for variant in GPC_VARIANTS]
