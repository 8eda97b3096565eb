"""The disturbance sub-claims as claims.csv rows: the per-seed judgement and one scenario."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.claims.rows import COLUMNS
from experiments.claims.verdict import recompute
from experiments.disturbance_claims import judge, row_id, scenario_claim_rows
from experiments.disturbances import SCENARIOS


def test_judge_counts_stable_seeds_within_tau_and_drops_reference_failures() -> None:
    off = np.array([0.01, 0.2, np.inf, np.nan, 0.05])
    unstable = np.array([False, False, True, False, False])
    ref_unstable = np.array([False, False, False, False, True])
    assert judge(off, unstable, ref_unstable, 0.1).tolist() == [True, False, False, False]


def test_row_ids_are_unique_and_tagged() -> None:
    ids = [row_id(sc, m) for sc in SCENARIOS for m in sc.models]
    assert len(ids) == len(set(ids))
    assert "C5-load-model2" in ids and "C5-drift-down-model4" in ids and "C5-Ti-cstr" in ids


@pytest.mark.slow
def test_one_scenario_gives_rows_the_verdict_rule_recomputes() -> None:
    sc = next(s for s in SCENARIOS if s.name == "load_step")
    rows = scenario_claim_rows(sc, [0, 1])
    assert len(rows) == len(sc.models)
    assert all(list(r) == COLUMNS for r in rows)
    assert all(r["counted"] is False and r["n"] <= 2 for r in rows)
    assert recompute(rows) == [r["verdict"] for r in rows]
