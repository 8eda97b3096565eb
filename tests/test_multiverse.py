"""The multiverse over the ledger: its option table, the flip detection, a small run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from omegaconf import ListConfig, OmegaConf

from experiments.claims.extra import with_extra
from experiments.claims.plan import RunKey, Task
from experiments.compose import compose_config
from experiments.ledger import LEDGER
from experiments.multiverse import (
    DEFAULT,
    SWITCHES,
    applies,
    flips,
    flips_by_claim,
    multiverse_section,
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
    assert "| C1a | reproduced | A1 noise_var=1e-4 |" in text
    assert "| C2d | reproduced | A9 forgetting=0.98 |" in text
    assert "figures/multiverse.png" in text and "5 noise seeds" in text


def test_section_without_the_csv(tmp_path) -> None:
    assert "Not run" in multiverse_section(tmp_path, tmp_path, tmp_path)


@pytest.mark.slow
def test_small_multiverse_end_to_end() -> None:
    a9 = next(s for s in SWITCHES if s.label == "A9 forgetting=0.98")
    a18 = next(s for s in SWITCHES if s.ledger == "A18")
    df = run_multiverse([0, 1], workers=1, switches=[a9, a18], claims=["C1"])
    assert set(df["option"]) == {DEFAULT, a9.option, a18.option}
    assert (df["seeds"] == 2).all()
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
    from experiments.io import RESULTS
    from experiments.multiverse import write

    df = pd.read_csv(RESULTS / "multiverse.csv")
    for k in ("a", "b"):
        write(df, tmp_path / k / "results", tmp_path / k / "figures")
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
    assert (tmp_path / "a" / "results" / "multiverse.csv").read_bytes() == (
        RESULTS / "multiverse.csv"
    ).read_bytes()
