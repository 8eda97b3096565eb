"""The multiverse over the ledger: its option table, the flip detection, a small run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from omegaconf import ListConfig, OmegaConf

from experiments.app.compose import compose_config
from experiments.claims.execute import with_extra
from experiments.claims.keys import RunKey, Task
from experiments.claims.robust import flips, flips_by_claim
from experiments.paper.ledger import LEDGER
from experiments.report.multiverse import multiverse_section
from experiments.studies.multiverse import (
    DEFAULT,
    SWITCHES,
    applies,
    run_multiverse,
)

# A run of each (plant, controller) the claims use: plant name → experiment presets.
RUNS = {
    ("model1", "nlgpc"): RunKey("fig1"),
    ("model1", "gpc"): RunKey("fig2"),
    ("model2", "nlgpc"): RunKey("fig3"),
    ("model2", "gpc"): RunKey("fig4"),
    ("model3", "nlgpc"): RunKey("fig5"),
    ("model3", "gpc"): RunKey("fig6"),
    ("model4", "nlgpc"): RunKey("fig7"),
    ("model4", "gpc"): RunKey("model4_gpc"),
    ("cstr", "nlgpc"): RunKey("fig8"),
    ("custom", "nlgpc"): RunKey("", (("plant", "custom"), ("name", "c7_x")), "c7"),
}
HELPER_KEYS = {"plant.n_sub"}  # set together with a ledger key (A11: the RK4 sub-step)


def test_every_ledger_item_has_a_switch() -> None:
    assert {a.id for a in LEDGER} == {s.ledger for s in SWITCHES}


def test_switches_set_their_ledger_items_keys_and_give_reasons() -> None:
    keys = {a.id: {s.key for s in a.settings} for a in LEDGER}
    for sw in SWITCHES:
        own = {k for k, _ in sw.settings} - HELPER_KEYS
        assert own and own <= keys[sw.ledger], sw.label
        assert len(sw.reason) > 20, sw.label
    labels = [s.label for s in SWITCHES]
    assert len(labels) == len(set(labels))


@pytest.mark.parametrize("sw", SWITCHES, ids=lambda s: s.label)
def test_each_switch_composes_where_it_applies(sw) -> None:
    hit = 0
    for (plant, ctl), key in RUNS.items():
        ok = applies(sw, key)
        in_scope = (sw.plants is None or plant in sw.plants) and (
            sw.controllers is None or ctl in sw.controllers
        )
        if ok:
            hit += 1
            assert in_scope, (sw.label, plant, ctl)
            cfg = compose_config(list(key.with_(*sw.settings).overrides()))
            for k, v in sw.settings:
                got = cfg
                for part in k.split("."):
                    got = got[part]
                if isinstance(got, ListConfig):
                    got = OmegaConf.to_container(got)
                assert str(got).replace(" ", "") == str(v), (sw.label, k, got)
    assert hit > 0, f"{sw.label} applies to no run of the claims"


def test_a_switch_never_overrides_a_key_the_run_sets() -> None:
    a8 = next(s for s in SWITCHES if s.ledger == "A8")
    assert applies(a8, RunKey("fig8"))
    assert not applies(a8, RunKey("fig8", (("estimator.dead_zone", 0.0),)))


def test_cstr_and_gpc_keys_stay_off_other_runs() -> None:
    by = {s.label: s for s in SWITCHES}
    assert not applies(by["A11 Ts=2"], RunKey("fig3"))
    assert not applies(by["A15 orders=plant"], RunKey("fig3"))
    assert applies(by["A15 orders=plant"], RunKey("fig4"))
    assert not applies(by["A3 A=[1,-0.7771]"], RunKey("fig3"))


def test_with_extra_files_runs_under_their_own_keys() -> None:
    seen = []

    def fake(tasks, workers):
        seen.extend(t.key for t in tasks)
        return {t.key: pd.DataFrame({"k": [str(t.key)]}) for t in tasks}

    k = RunKey("fig1")
    out = with_extra(fake, lambda key: (("period", 25),))([Task(k, (0,))], 1)
    assert seen == [k.with_(("period", 25))]
    assert list(out) == [k] and out[k]["k"].iloc[0] == "fig1/period=25"
    calls = []

    def counting(tasks, workers):
        calls.append([t.key for t in tasks])
        return fake(tasks, workers)

    same = with_extra(counting, lambda key: () if key.settings else (("period", 25),))
    k25 = k.with_(("period", 25))
    out = same([Task(k, (0,)), Task(k25, (0,)), Task(k25, (0, 1))], 1)
    assert calls == [[k25], [k25]]  # one config per round: (0,) and (0, 1) are two runs
    assert set(out) == {k, k25}


def _synthetic() -> pd.DataFrame:
    rows = []
    table = {
        (DEFAULT, DEFAULT): {"C1a": "reproduced", "C2d": "reproduced"},
        ("A1", "noise_var=1e-4"): {"C1a": "partly", "C2d": "reproduced"},
        ("A9", "forgetting=0.98"): {"C1a": "reproduced", "C2d": "not reproduced"},
    }
    for (led, opt), verdicts in table.items():
        for c, v in verdicts.items():
            rows.append(
                {
                    "ledger": led, "option": opt, "claim": c, "verdict": v, "n": 5,
                    "n_pass": 3, "median": 1.5, "q10": 1.2, "q90": 1.8,
                    "default": led == DEFAULT, "applied": led != DEFAULT, "seeds": 5,
                }
            )  # fmt: skip
    return pd.DataFrame(rows)


def test_flips_on_a_synthetic_csv(tmp_path) -> None:
    df = _synthetic()
    f = flips(df)
    assert list(zip(f["option"], f["claim"], strict=True)) == [
        ("noise_var=1e-4", "C1a"),
        ("forgetting=0.98", "C2d"),
    ]
    assert f["default_verdict"].tolist() == ["reproduced", "reproduced"]
    assert flips_by_claim(df) == {"C1a": ["A1 noise_var=1e-4"], "C2d": ["A9 forgetting=0.98"]}
    df.to_csv(tmp_path / "multiverse.csv", index=False)
    text = multiverse_section(tmp_path, tmp_path / "figures", tmp_path)
    assert "| C1a | reproduced | A1 noise_var=1e-4 → partly |" in text
    assert "| C2d | reproduced | A9 forgetting=0.98 → not reproduced |" in text
    assert "figures/multiverse.png" in text and "5 noise seeds" in text


def test_robustness_labels_name_every_flip() -> None:
    from experiments.claims.robust import ROBUST, apply_labels, flips_of, labels

    df = _synthetic()
    lab = labels(df)
    assert lab["C1a"] == ("reproduced", "A1 noise_var=1e-4 → partly")
    assert lab["C2d"] == ("reproduced", "A9 forgetting=0.98 → not reproduced")
    assert flips_of(lab["C1a"][1]) == [("A1 noise_var=1e-4", "partly")]
    # a row no reading moves is robust; a table whose verdict the multiverse does not give
    # (an older multiverse) is not labelled
    df.loc[(df["ledger"] == "A1") & (df["claim"] == "C1a"), "verdict"] = "reproduced"
    assert labels(df)["C1a"][1] == ROBUST
    table = pd.DataFrame({"claim": ["C1a", "C2d"], "verdict": ["reproduced", "partly"]})
    got = apply_labels(table, df)["robust"].tolist()
    assert got[0] == ROBUST and got[1].startswith("unknown")
    assert apply_labels(table, None)["robust"].str.startswith("unknown").all()


def test_committed_labels_reflect_every_flip_of_the_committed_multiverse() -> None:
    """results/claims.csv's ``robust`` column is results/multiverse.csv's flips, row by row:
    a flip that the label does not name (or a label that names none) fails here. A
    summary's label names its own flips and every reading that flips a counted row."""
    from experiments.app.io import RESULTS
    from experiments.claims.robust import ROBUST, counted_rows, flips_of

    mv = pd.read_csv(RESULTS / "multiverse.csv")
    claims = pd.read_csv(RESULTS / "claims.csv").set_index("claim")
    f = flips(mv)
    for claim, label in claims["robust"].items():
        moved = f[f["claim"] == claim]
        want = [(f"{r.ledger} {r.option}", r.verdict) for r in moved.itertuples()]
        got = flips_of(label)
        if claims.loc[claim, "kind"] != "summary":
            assert got == want, claim
            assert (label == ROBUST) == (not want), claim
            continue
        subs = f[f["claim"].isin(counted_rows(mv, str(claim)))]
        named = {reading for reading, _ in got}
        assert set(want) <= set(got), claim
        assert {f"{r.ledger} {r.option}" for r in subs.itertuples()} <= named, claim
        assert (label == ROBUST) == (not want and subs.empty), claim
    base = mv[mv["default"].astype(bool)].set_index("claim")
    assert (base["verdict"] == claims.loc[base.index, "verdict"]).all()  # one verdict per row
    assert set(base.index) == set(claims.index)


def test_every_switch_and_analysis_choice_is_in_the_committed_multiverse() -> None:
    """A reading added to SWITCHES (or an analysis option) must reach the CSV: make multiverse
    runs them all, with no list of its own to update."""
    from experiments.app.io import RESULTS
    from experiments.claims.analysis import ANALYSIS_SWITCHES

    mv = pd.read_csv(RESULTS / "multiverse.csv")
    present = set(mv["ledger"] + " " + mv["option"])
    for sw in (*SWITCHES, *ANALYSIS_SWITCHES):
        assert sw.label in present, sw.label


def test_section_without_the_csv(tmp_path) -> None:
    assert multiverse_section(tmp_path, tmp_path, tmp_path) == ""  # REPORT.md has no section


def test_reusing_runs_only_what_the_cache_lacks(monkeypatch) -> None:
    import experiments.studies.multiverse as mv

    ran = []
    monkeypatch.setattr(
        mv, "execute", lambda tasks, w: ran.extend(t.key for t in tasks) or {
            t.key: pd.DataFrame({"k": [str(t.key)]}) for t in tasks
        }
    )  # fmt: skip
    a, b = RunKey("fig1"), RunKey("fig2")
    cache = {a: pd.DataFrame({"k": ["cached"]})}
    out = mv.memo(cache, {}, {})([Task(a, (0,)), Task(b, (0,))], 1)
    assert ran == [b] and out[a]["k"].iloc[0] == "cached" and out[b]["k"].iloc[0] == "fig2"


@pytest.mark.slow
def test_small_multiverse_end_to_end(monkeypatch) -> None:
    import experiments.studies.multiverse as mv
    from experiments.claims.analysis import ANALYSIS_SWITCHES

    a9 = next(s for s in SWITCHES if s.label == "A9 forgetting=0.98")
    a18 = next(s for s in SWITCHES if s.ledger == "A18")
    new = mv.Switch(
        "A99", "period=30", (("period", 30),), "a reading added", controllers=("nlgpc",)
    )
    x3 = next(s for s in ANALYSIS_SWITCHES if s.ledger == "X3")
    runs: list[int] = []
    real = mv.execute
    monkeypatch.setattr(mv, "execute", lambda t, w: runs.append(len(t)) or real(t, w))
    df = run_multiverse(
        [0, 1],
        workers=1,
        switches=[a9, a18, new],
        claims=["C1"],
        analysis_switches=[x3],
        joints=[],
    )
    assert set(df["option"]) == {DEFAULT, a9.option, a18.option, new.option, x3.option}
    assert (df["seeds"] == 2).all()
    # after the default's, A9 runs C1's 4 configurations again (an estimator key), A18 none
    # (a CSTR key: every run is the default's), the new switch NLGPC's 2 (GPC's are the
    # default's), the analysis choice none
    assert sum(runs) == 4 + 0 + 2
    assert df[df["option"] == x3.option]["applied"].all()
    base = df[df["default"]].set_index("claim")
    alt = df[df["option"] == a9.option].set_index("claim")
    assert alt["applied"].all()
    assert not np.allclose(base.loc["C1a", "median"], alt.loc["C1a", "median"])
    cstr = df[df["option"] == a18.option].set_index("claim")
    assert not cstr["applied"].any()  # a CSTR key reaches no model-1 run
    assert np.allclose(base["median"].astype(float), cstr["median"].astype(float), equal_nan=True)


def test_written_files_are_deterministic(tmp_path: Path) -> None:
    """The CSV and both figures, written twice from the same rows, are byte-identical
    (the figures once carried a PDF creation date; the CSV now has the fixed float format)."""
    from experiments.app.io import RESULTS, write_csv
    from experiments.studies.multiverse import write
    from experiments.studies.multiverse_figures import HEADLINE

    df = pd.read_csv(RESULTS / "multiverse.csv")
    # the figures of a few claims rows under every reading: what could make two draws
    # differ (metadata, the order of the readings) does not depend on how many rows
    few = df[df["claim"].isin([*HEADLINE, *df["claim"].drop_duplicates().iloc[:4]])]
    for k in ("a", "b"):
        write(few, tmp_path / k / "results", tmp_path / k / "figures")
    for rel in (
        "results/multiverse.csv",
        "figures/multiverse.png",
        "figures/multiverse.pdf",
        "figures/multiverse_spec_curve.png",
        "figures/multiverse_spec_curve.pdf",
    ):
        a = (tmp_path / "a" / rel).read_bytes()
        assert a == (tmp_path / "b" / rel).read_bytes(), rel
        assert b"CreationDate" not in a, rel
    # the committed CSV is what write() writes of its own rows
    write_csv(df, tmp_path / "all.csv")
    assert (tmp_path / "all.csv").read_bytes() == (RESULTS / "multiverse.csv").read_bytes()
