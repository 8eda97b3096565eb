"""Disturbances beyond model error (claim C5): does NLGPC remove the offset after an
unmeasured load and recover after a drift of the plant? GPC compared.

Scenarios (:data:`SCENARIOS`), each on the usual setpoint schedule (A2: 1 ↔ 0 every 50
samples; the CSTR 473 ↔ 463 K), :data:`N_SEEDS` seeds, the batched engine:

- ``load_step``: an unmeasured output step of +0.2 (20 % of the setpoint span) at
  t = 125, mid-segment (``plant.load_step``), models 2, 3, 4;
- ``drift_up`` / ``drift_down``: the nonlinear gain B_2 ramps from nominal to 1.5× /
  0.5× between t = 50 and t = 200 (``plant.drift``), models 2, 3, 4;
- ``Ti_step``: the CSTR's feed temperature steps from 456 to 458 K at t = 125
  (``plant.Ti_step``; a step down to 451 K would put the 473 K setpoint's steady feed
  below the 1e4 kg/h bound, i.e. out of any controller's reach).

"After" is every setpoint segment that starts at least one segment after the
disturbance has reached its final value (t >= 150 for the steps, t >= 200 for the
drifts). Per run the *offset after* is the largest |steady-state offset| of those
segments (method §13 windows, :func:`nlgpc.metrics.segment_offsets`); the same run
without the disturbance gives the reference.

Verdict per (scenario, model, controller): ``pass`` if the disturbance made no seed
unstable that is stable without it (``new_unstable == 0``; a seed unstable in the
undisturbed run too says nothing about the disturbance; a first version counted it and
so failed rows for a reason unrelated to the disturbance) and the median offset after
(an unstable seed counting ``inf``) is at most the run's offset threshold τ
(:func:`experiments.build.run_offset_threshold`: what the noise alone leaves in a
window mean, at least 1 % of the setpoint span; the CSTR: 5 % of its 10 K step).
Reason for τ: an offset below it cannot be told from the noise in a 10-sample mean,
and it is the threshold every other offset verdict of the project uses, fixed before
these runs. The NLGPC rows are the sub-claims (``claim`` column); the GPC rows are the
comparison. GPC runs at Table 1's tuning where that is stable (the CSTR) and at the
heavily penalised λ = 1 of the project's presets on models 2–4, where Table 1's
λ = 1e-4 leaves the envelope within a few samples (results/yardsticks.csv).

    python -m experiments.disturbances     # writes results/disturbances.csv

Time: about 15 s of CPU time.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.batch import run_experiment_batch
from experiments.build import build, run_offset_threshold
from experiments.compose import compose_config
from experiments.io import RESULTS, write_csv
from experiments.post import finite_median
from nlgpc.batch import BatchResult
from nlgpc.metrics import OffsetWindow, segment_offsets

N_SEEDS = 20
NLGPC_PRESET = {"model2": "fig3", "model3": "fig5", "model4": "fig7", "cstr": "fig8"}
GPC_OVERRIDES = {  # see the module docstring for why λ = 1 on models 2–4
    "model2": ["controller.lam=1.0"],
    "model3": ["controller.lam=1.0"],
    "model4": ["controller.lam=1.0"],
    "cstr": [],
}


@dataclass(frozen=True)
class Scenario:
    """One disturbance: its config overrides, the run length and where "after" starts."""

    name: str
    claim: str
    models: tuple[str, ...]
    overrides: tuple[str, ...]
    samples: int
    after: int


DE_MODELS = ("model2", "model3", "model4")
SCENARIOS = (
    Scenario(
        "load_step",
        "C5-load: NLGPC removes the offset after an unmeasured output step",
        DE_MODELS,
        ("plant.load_step=[125,0.2]",),
        250,
        150,
    ),
    Scenario(
        "drift_up",
        "C5-drift: NLGPC recovers (no offset) after B_2 drifts to 1.5x",
        DE_MODELS,
        ("plant.drift=[50,200,1.5]",),
        300,
        200,
    ),
    Scenario(
        "drift_down",
        "C5-drift: NLGPC recovers (no offset) after B_2 drifts to 0.5x",
        DE_MODELS,
        ("plant.drift=[50,200,0.5]",),
        300,
        200,
    ),
    Scenario(
        "Ti_step",
        "C5-Ti: NLGPC removes the offset after a feed-temperature step (CSTR)",
        ("cstr",),
        ("plant.Ti_step=[125,458.0]",),
        250,
        150,
    ),
)


def offsets_after(res: BatchResult, first: int) -> np.ndarray:
    """Per member: the largest |offset| of the segments starting at or after ``first``
    (``inf`` for a member stopped early, NaN if none has a steady window)."""
    window = OffsetWindow.for_loop(res.horizon[1], res.d, res.preview)
    out = np.full(res.size, np.inf)
    for i in range(res.size):
        if res.stop[i] < res.samples:
            continue
        e = res.w - res.y[:, i]
        offs = [abs(o) for _, o in segment_offsets(e, res.w, res.samples, window, first=first)]
        out[i] = max(offs) if offs else np.nan
    return out


def _run(overrides: list[str], seeds: Sequence[int]) -> tuple[BatchResult, float]:
    """The batch of one configuration over ``seeds`` and its offset threshold τ."""
    cfg = compose_config(overrides)
    return run_experiment_batch(build(cfg), list(seeds)), run_offset_threshold(cfg)


def scenario_rows(sc: Scenario, seeds: Sequence[int]) -> list[dict[str, object]]:
    """The rows of one scenario: per model, NLGPC (the sub-claim) and GPC."""
    rows = []
    for model in sc.models:
        for ctl in ("nlgpc", "gpc"):
            if ctl == "nlgpc":
                base = [f"experiment={NLGPC_PRESET[model]}"]
            else:
                base = [f"plant={model}", "controller=gpc", *GPC_OVERRIDES[model]]
            base.append(f"samples={sc.samples}")
            dist, tau = _run([*base, *sc.overrides], seeds)
            ref, _ = _run(base, seeds)
            off = offsets_after(dist, sc.after)
            off_ref = offsets_after(ref, sc.after)
            unstable = float(np.mean(dist.unstable))
            new_unstable = int(np.sum(dist.unstable & ~ref.unstable))
            med = finite_median(off)
            ok = new_unstable == 0 and med <= tau
            rows.append(
                {
                    "scenario": sc.name,
                    "model": model,
                    "controller": ctl,
                    "disturbance": " ".join(sc.overrides),
                    "after": sc.after,
                    "seeds": len(seeds),
                    "unstable_frac": unstable,
                    "new_unstable": new_unstable,
                    "median_offset_after": med,
                    "median_offset_after_undisturbed": finite_median(off_ref),
                    "undisturbed_unstable_frac": float(np.mean(ref.unstable)),
                    "threshold": tau,
                    "verdict": "pass" if ok else "fail",
                    "claim": sc.claim if ctl == "nlgpc" else "",
                }
            )
    return rows


def disturbances(seeds: Sequence[int] = range(N_SEEDS)) -> pd.DataFrame:
    """Every scenario of :data:`SCENARIOS`."""
    return pd.DataFrame([r for sc in SCENARIOS for r in scenario_rows(sc, list(seeds))])


def main(seeds: Sequence[int] = range(N_SEEDS), results: Path = RESULTS) -> pd.DataFrame:
    """Write ``results/disturbances.csv``; return it."""
    t0 = time.perf_counter()
    df = disturbances(seeds)
    write_csv(df, Path(results) / "disturbances.csv")
    print(f"disturbances: {len(df)} rows in {time.perf_counter() - t0:.1f} s")
    print(df.drop(columns=["claim", "disturbance"]).to_string(index=False))
    return df


if __name__ == "__main__":
    main()
