"""The disturbance sub-claims: the rows' ids, the floor each offset is judged
against (checked against closed forms and a simulation), and the rows of one evaluation."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.app.build import build
from experiments.app.compose import compose_config
from experiments.app.steady import reachable
from experiments.claims.disturbance import floor_of, row_id
from experiments.studies.disturbances import SCENARIOS
from nlgpc.plants.cstr import CSTRParams, steady_state_feed


def test_row_ids_are_unique_and_tagged_for_both_controllers() -> None:
    ids = [row_id(sc, m, c) for sc in SCENARIOS for m in sc.models for c in ("nlgpc", "gpc")]
    assert len(ids) == len(set(ids))
    assert "C5-load-model2" in ids and "C5-drift-down-model4" in ids and "C5-Ti-cstr" in ids
    assert "C5-load-model2-gpc" in ids and "C5-Ti-cstr-gpc" in ids


def test_floor_is_the_distance_to_the_reachable_outputs() -> None:
    floor = floor_of((0.054, 3.0))
    assert floor(0.0) == pytest.approx(0.054)
    assert floor(1.0) == 0.0
    assert floor(3.5) == pytest.approx(0.5)


def test_model2_floor_after_the_output_step_is_the_closed_form() -> None:
    # y_ss(u) = (B1(1) u + B2(1) u²) / A(1): minimum −B1(1)² / (4 B2(1) A(1)) at the vertex
    exp = build(compose_config(["experiment=fig3", "samples=250", "plant.load_step=[125,0.2]"]))
    b1, b2, a1 = 0.0290 + 0.0269, 0.0210 + 0.0030, 1.0 + 0.0220 - 0.7991
    lo, hi = reachable(exp, 249)
    assert lo == pytest.approx(0.2 - b1**2 / (4 * b2 * a1), abs=2e-6)  # ≈ 0.054
    assert hi == pytest.approx(0.2 + (b1 * 100 + b2 * 100**2) / a1, rel=1e-9)
    assert reachable(exp, 100)[0] == pytest.approx(lo - 0.2, abs=1e-12)  # before the step


def test_drift_moves_the_floor_with_b2() -> None:
    exp = build(compose_config(["experiment=fig3", "samples=300", "plant.drift=[50,200,1.5]"]))
    b1, b2, a1 = 0.0290 + 0.0269, 1.5 * (0.0210 + 0.0030), 1.0 + 0.0220 - 0.7991
    assert reachable(exp, 299)[0] == pytest.approx(-(b1**2) / (4 * b2 * a1), abs=2e-6)


def _settles(exp, u: float, steps: int = 3000) -> float | None:
    """The noise-free output of ``exp``'s plant under a constant input, or None if it does
    not settle (an independent check of the frozen-input stability test)."""
    plant = exp.plant
    plant.noise_var = 0.0
    plant._sigma = 0.0
    plant.reset(np.random.default_rng(0))
    ys = []
    with np.errstate(all="ignore"):
        for _ in range(steps):
            ys.append(plant.step(u))
            if not np.isfinite(ys[-1]) or abs(ys[-1]) > 1e6:
                return None
    tail = np.asarray(ys[-50:])
    if not np.all(np.isfinite(tail)) or np.ptp(tail) > 1e-8 or abs(tail[-1]) > 1e6:
        return None
    return float(tail[-1])


def test_bilinear_floor_keeps_only_inputs_that_settle() -> None:
    exp = build(compose_config(["experiment=fig7", "samples=250"]))
    lo, hi = reachable(exp, 249)
    grid = np.linspace(-100, 100, 401)
    settled = [y for u in grid if (y := _settles(exp, float(u))) is not None]
    assert min(settled) == pytest.approx(lo, abs=2e-3)
    assert max(settled) <= hi + 1e-6
    # the steady states beyond the bilinear pole (u ≈ 9.3) do not settle and are left out
    assert _settles(exp, 50.0) is None


def test_cstr_floor_after_the_feed_step() -> None:
    exp = build(compose_config(["experiment=fig8", "samples=250", "plant.Ti_step=[125,458.0]"]))
    lo, hi = reachable(exp, 249)
    p = CSTRParams(Ti=458.0)
    # both setpoints are steady states with a feed inside the bounds: no floor
    for To in (463.0, 473.0):
        assert 1e4 <= steady_state_feed(To, p) <= 5e4
        assert lo <= To <= hi
        assert floor_of((lo, hi))(To) == 0.0


@pytest.mark.slow
def test_the_rows_of_one_evaluation_follow_the_verdict_rule() -> None:
    from experiments.claims import evaluate_claims
    from experiments.claims.verdict import recompute

    table = evaluate_claims(seeds=[0, 1], workers=1, claims=["C5"]).table
    rows = table[table["claim"].str.startswith("C5-")].to_dict("records")
    assert len(rows) == 2 * sum(len(sc.models) for sc in SCENARIOS)
    assert all(r["counted"] is False or r["counted"] == 0 for r in rows)
    assert recompute(rows) == [r["verdict"] for r in rows]
    cstr = next(r for r in rows if r["claim"] == "C5-Ti-cstr")
    assert cstr["n"] == 1 and cstr["deterministic"]  # noise-free: one run, not two
