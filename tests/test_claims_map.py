"""The claims' re-reading of C2d/C2e and C3d/C3e at the GPC tuning map's best tuning."""

from __future__ import annotations

import pandas as pd
import pytest

from experiments.app.io import RESULTS
from experiments.claims.plan import HAMMERSTEIN_PAIRS, MAP_BEST_GPC, map_best_key
from experiments.claims.table import BEYOND, row

MAP_COLUMNS = {  # results/gpc_best_vs_nlgpc.csv column → the setting it names
    "gpc_lam": "controller.lam",
    "gpc_N2": "controller.N2",
    "gpc_Nu": "controller.Nu",
    "gpc_T": "controller.T",
    "gpc_orders": "controller.orders",
    "gpc_forgetting": "estimator.forgetting",
}


def _setting(col: str, v: object) -> object:
    if col == "gpc_T":  # "1 -0.8" in the CSV, "[1,-0.8]" as an override
        return "[" + ",".join(f"{float(x):g}" for x in str(v).split()) + "]"
    if col in ("gpc_N2", "gpc_Nu"):
        return int(v)  # type: ignore[call-overload]
    return float(v) if col != "gpc_orders" else str(v)  # type: ignore[arg-type]


@pytest.mark.parametrize("claim", sorted(MAP_BEST_GPC))
def test_map_best_is_the_committed_tuning_maps_best(claim: str) -> None:
    """Fails when `make studies` finds another best tuning: update plan.MAP_BEST_GPC."""
    best = pd.read_csv(RESULTS / "gpc_best_vs_nlgpc.csv")
    plant = HAMMERSTEIN_PAIRS[claim][0]
    (r,) = best[best["model"] == plant].to_dict("records")
    want = {MAP_COLUMNS[c]: _setting(c, r[c]) for c in MAP_COLUMNS}
    assert dict(MAP_BEST_GPC[claim]) == want


@pytest.mark.parametrize("claim", sorted(MAP_BEST_GPC))
def test_map_rows_are_beyond_the_paper_and_not_counted(claim: str) -> None:
    for suffix in ("d-map", "e-map"):
        r = row(f"{claim}{suffix}")
        assert not r.counted and r.statement.startswith(BEYOND)
    assert map_best_key(claim).group == "map"  # kept out of C2's run count and λ summary


def test_committed_claims_hold_the_map_and_disturbance_rows() -> None:
    claims = pd.read_csv(RESULTS / "claims.csv")
    ids = list(claims["claim"])
    for rid in ("C2d-map", "C2e-map", "C3d-map", "C3e-map", "C5-load-model2", "C5-Ti-cstr"):
        assert rid in ids, rid
    beyond = claims[claims["statement"].str.startswith(BEYOND)]
    assert not beyond["counted"].any()
    # the disturbance rows sit after C5's own rows and before C6
    first_c6 = ids.index("C6")
    assert max(ids.index(r) for r in ids if r.startswith("C5-")) < first_c6
    assert min(ids.index(r) for r in ids if r.startswith("C5-")) > ids.index("C5λ")


def test_disturbance_rows_come_after_c5s_own_rows_in_the_table() -> None:
    from experiments.claims.table import rows_of

    ids = [r.id for r in rows_of("C5")]
    first = next(i for i, r in enumerate(ids) if r.startswith("C5-"))
    assert ids[:first] == ["C5a", "C5b", "C5c", "C5d", "C5e", "C5λ"]
    assert all(r.startswith("C5-") for r in ids[first:])
