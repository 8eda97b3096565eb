"""The disturbance sub-claims (C5 beyond model error) as rows of ``claims.csv``.

:mod:`experiments.disturbances` judges each scenario by its median offset. The
claims table has one verdict rule (:mod:`experiments.claims.verdict`): one
pass/fail per run, ``rule = fraction``. So the rows here are judged per seed on
the same runs and the same threshold τ: a seed passes if it stays stable with
the disturbance and the largest |offset| of the segments after the disturbance
is at most τ (:func:`experiments.build.run_offset_threshold`). A seed that is
unstable without the disturbance too is left out of ``n`` (it says nothing about
the disturbance; the same exclusion as ``new_unstable`` in disturbances.csv).
The rows are beyond the paper: ``kind = claim``, ``counted = false``, their
statements start with "Beyond the paper:". GPC's median offset (same scenario,
the GPC tuning of disturbances.py) is given in the reason for comparison.

    from experiments.disturbance_claims import disturbance_claim_rows
    rows = disturbance_claim_rows(range(20))   # a DataFrame in claims.csv's columns
    table = with_disturbance_rows(claims_table, range(20))  # inserted after C5's rows

Time: 8 s at 200 seeds (the batched engine; measured on 2 cores).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from experiments.claims.rows import COLUMNS, quantile
from experiments.claims.table import BEYOND
from experiments.claims.verdict import FRACTION, fraction_verdict, wilson_interval
from experiments.disturbances import (
    GPC_OVERRIDES,
    N_SEEDS,
    NLGPC_PRESET,
    SCENARIOS,
    Scenario,
    _run,
    offsets_after,
)
from experiments.post import finite_median

PREFIX = BEYOND  # "Beyond the paper:", as the claims table marks its rows beyond the paper


def row_id(sc: Scenario, model: str) -> str:
    """``C5-load-model2``: the scenario's claim tag and the model."""
    tag = sc.claim.split(":", 1)[0]
    if sc.name.startswith("drift_"):
        tag += "-" + sc.name.removeprefix("drift_")
    return f"{tag}-{model}"


def _label(model: str) -> str:
    """``model2`` → ``model 2`` (as the claims table writes it), ``cstr`` → ``CSTR``."""
    return "CSTR" if model == "cstr" else model.replace("model", "model ")


def judge(
    off: np.ndarray, unstable: np.ndarray, unstable_ref: np.ndarray, tau: float
) -> np.ndarray:
    """Per counted seed: passed (stable, offset after ≤ ``tau``); seeds unstable without
    the disturbance are left out."""
    keep = ~unstable_ref
    ok = ~unstable & np.isfinite(off) & (off <= tau)
    return ok[keep]


def scenario_claim_rows(sc: Scenario, seeds: Sequence[int]) -> list[dict[str, object]]:
    """One claims.csv row per model of scenario ``sc`` (NLGPC judged, GPC for comparison)."""
    rows = []
    for model in sc.models:
        base = [f"experiment={NLGPC_PRESET[model]}", f"samples={sc.samples}"]
        dist, tau = _run([*base, *sc.overrides], seeds)
        ref, _ = _run(base, seeds)
        gbase = [f"plant={model}", "controller=gpc", *GPC_OVERRIDES[model], f"samples={sc.samples}"]
        gdist, _ = _run([*gbase, *sc.overrides], seeds)
        off = offsets_after(dist, sc.after)
        passed = judge(off, dist.unstable, ref.unstable, tau)
        vals = off[~ref.unstable]
        n, n_pass = int(passed.size), int(passed.sum())
        left_out = int(ref.unstable.sum())
        gpc = ", ".join(GPC_OVERRIDES[model]) or "Table 1's tuning"
        rows.append(
            {
                "claim": row_id(sc, model),
                "kind": "claim",
                "statement": f"{PREFIX} {_label(model)}: {sc.claim.split(':', 1)[1].strip()}",
                "metric": f"max |offset| of the setpoint segments from sample {sc.after} "
                f"({' '.join(sc.overrides)}; inf if unstable)",
                "median": quantile(list(vals), 0.5),
                "q10": quantile(list(vals), 0.1),
                "q90": quantile(list(vals), 0.9),
                "n": n,
                "n_pass": n_pass,
                "threshold": f"stable and <= {tau:.3g}",
                "threshold_value": tau,
                "rule": FRACTION,
                "counted": False,
                "verdict": fraction_verdict(n_pass, n),
                **dict(zip(("ci_low", "ci_high"), wilson_interval(n_pass, n), strict=True)),
                "reason": f"{n_pass}/{n} seeds stable and within {tau:.3g} after the "
                f"disturbance ({left_out} seed(s) unstable without it left out); GPC "
                f"({gpc}) median offset after {finite_median(offsets_after(gdist, sc.after)):.3g}.",
            }
        )
    return [{k: r[k] for k in COLUMNS} for r in rows]  # in claims.csv's column order


def disturbance_claim_rows(seeds: Sequence[int] = range(N_SEEDS)) -> pd.DataFrame:
    """Every scenario's rows, in claims.csv's columns (append them to the claims table)."""
    rows = [r for sc in SCENARIOS for r in scenario_claim_rows(sc, list(seeds))]
    return pd.DataFrame(rows, columns=COLUMNS)


def with_disturbance_rows(table: pd.DataFrame, seeds: Sequence[int]) -> pd.DataFrame:
    """``table`` (claims.csv's rows) with :func:`disturbance_claim_rows` after C5's rows."""
    rows = disturbance_claim_rows(seeds)
    ids = table["claim"].astype(str)
    c5 = np.flatnonzero(ids.str.match(r"^C5(?![0-9])").to_numpy())
    at = int(c5[-1]) + 1 if c5.size else len(table)
    parts = [table.iloc[:at], rows, table.iloc[at:]]
    return pd.concat([p for p in parts if not p.empty], ignore_index=True)
