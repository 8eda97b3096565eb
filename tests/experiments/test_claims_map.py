"""The claims' re-reading of C2d/C2e and C3d/C3e at the GPC tuning map's best tuning."""

from __future__ import annotations

import pandas as pd
import pytest

from experiments.app.io import RESULTS
from experiments.claims.evaluate import plan_stage1
from experiments.claims.inputs import TUNING_MAP_BEST, MissingProduct, map_best_gpc
from experiments.claims.plan import (
    HAMMERSTEIN_PAIRS,
    MAP_GROUP,
    map_best_key,
    map_best_settings,
)
from experiments.claims.table import BEYOND, row

# The committed map's best tuning on models 2 and 3, written out by hand from
# results/gpc_best_vs_nlgpc.csv: an independent reading of the file's columns.
COMMITTED_BEST = {
    "controller.lam": 1.0,
    "controller.N2": 3,
    "controller.Nu": 1,
    "controller.T": "[1,-0.8]",
    "controller.orders": "selected",
    "estimator.forgetting": 0.98,
}


@pytest.mark.parametrize("claim", sorted(HAMMERSTEIN_PAIRS))
def test_map_best_is_read_from_the_tuning_maps_csv(claim: str) -> None:
    settings = map_best_settings([claim])[claim]
    assert dict(settings) == COMMITTED_BEST
    assert [type(v) for _, v in settings] == [float, int, int, str, str, float]
    # the key's overrides are the ones the hand-copied table used to give
    assert map_best_key(claim, settings).overrides()[1:] == (
        "controller.lam=1.0",
        "controller.N2=3",
        "controller.Nu=1",
        "controller.T=[1,-0.8]",
        "controller.orders=selected",
        "estimator.forgetting=0.98",
    )


def test_map_best_follows_the_csv(tmp_path) -> None:
    """Another best tuning in the file is another run: nothing is copied."""
    df = pd.read_csv(RESULTS / TUNING_MAP_BEST, dtype={"gpc_lam": float, "gpc_T": str})
    df.loc[df["model"] == "model3", ["gpc_lam", "gpc_T"]] = [0.1, "1 -0.5"]
    df.to_csv(tmp_path / TUNING_MAP_BEST, index=False)
    best = map_best_settings(["C2", "C3"], tmp_path)
    assert dict(best["C2"]) == COMMITTED_BEST
    assert dict(best["C3"])["controller.lam"] == 0.1
    assert dict(best["C3"])["controller.T"] == "[1,-0.5]"
    keys = [t.key for t in plan_stage1(["C3"], [0], results_dir=tmp_path)]
    (key,) = [k for k in keys if k.group == MAP_GROUP]
    assert key.get("controller.lam") == 0.1


def test_missing_tuning_map_is_a_one_line_error_naming_file_and_target(tmp_path) -> None:
    with pytest.raises(MissingProduct) as e:
        plan_stage1(["C2"], [0], results_dir=tmp_path)
    msg = str(e.value)
    assert "\n" not in msg and str(tmp_path / TUNING_MAP_BEST) in msg and "make studies" in msg
    # a claim without -map rows does not need the file
    assert plan_stage1(["C1"], [0], results_dir=tmp_path)


def test_a_model_missing_from_the_csv_is_a_one_line_error(tmp_path) -> None:
    df = pd.read_csv(RESULTS / TUNING_MAP_BEST)
    df[df["model"] != "model2"].to_csv(tmp_path / TUNING_MAP_BEST, index=False)
    with pytest.raises(MissingProduct, match="expected one row for model2, found 0"):
        map_best_gpc(("model2",), tmp_path)


@pytest.mark.parametrize("claim", sorted(HAMMERSTEIN_PAIRS))
def test_map_rows_are_beyond_the_paper_and_not_counted(claim: str) -> None:
    for suffix in ("d-map", "e-map"):
        r = row(f"{claim}{suffix}")
        assert not r.counted and r.statement.startswith(BEYOND)
    # kept out of C2's run count and λ summary
    assert map_best_key(claim, map_best_settings([claim])[claim]).group == "map"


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
