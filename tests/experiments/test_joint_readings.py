"""The joint primary readings (method §12.1): their construction from the graded ledger,
the settings each run gets, the splice of ``--readings`` into the multiverse CSV, and the
headline taken from them."""

from __future__ import annotations

import itertools

import pandas as pd
import pytest

from experiments.app.entry import ConfigError
from experiments.claims.headline import AT, DEPENDS, NOT_RUN, headlines, parse_joint
from experiments.claims.keys import RunKey, Task
from experiments.claims.robust import JOINT, flips, labels
from experiments.paper.grades import (
    CONTRARY,
    CONVENTION,
    DEFAULT_VALUE,
    IMPLIED,
    READINGS,
    SILENT,
    STATED,
    Reading,
    primary,
)
from experiments.studies.readings import (
    JOINT_READINGS,
    PLANT_GROUPS,
    SWITCHES,
    JointReading,
    Switch,
    applies,
    joint_readings,
    joint_settings,
    switch_of,
)
from tests.helpers import multiverse_rows

D = DEFAULT_VALUE
FIG1, FIG2, FIG7, FIG8 = RunKey("fig1"), RunKey("fig2"), RunKey("fig7"), RunKey("fig8")


def r(value: str, support: str, specific: bool = False) -> Reading:
    return Reading(value, '§0: "words"' if support != CONVENTION else SILENT, support, specific)


# ------------------------------------------------------------------ the construction


def _reach(entry: str, value: str, plants: tuple[str, ...]) -> bool:
    if value == D:
        return True
    sw = switch_of(entry, value)
    return sw is not None and (sw.plants is None or bool(set(sw.plants) & set(plants)))


def test_the_joint_readings_are_the_product_of_the_committed_primary_values():
    """Derived, not listed: per plant group the rule on the values that reach it; the
    tied values in every combination, once each; the single non-default primaries in
    every one of them; never a contrary value."""
    ledgers = {s.ledger for s in SWITCHES}
    axes = []
    for e, vals in READINGS.items():
        if e not in ledgers:
            continue
        by = {}
        for g, plants in PLANT_GROUPS.items():
            here = [x for x in vals if _reach(e, x.value, plants)]
            by[g] = primary(here)
        if len(set(by.values())) == 1:
            by = {"": by[next(iter(by))]}
        axes += [[(e, v, g) for v in p] for g, p in by.items() if p != (D,)]
    want = set(itertools.product(*axes))
    got = {j.values for j in JOINT_READINGS}
    assert got == want and len(JOINT_READINGS) == len(want)
    assert [j.name for j in JOINT_READINGS] == [f"P{i}" for i in range(1, len(want) + 1)]
    grade = {(e, x.value): x.support for e in READINGS for x in READINGS[e]}
    for j in JOINT_READINGS:
        assert parse_joint(j.option) == (j.name, j.values)
        assert all(grade[(e, v)] != CONTRARY for e, v, _ in j.values)
    # the committed grades: A10 competes per plant group (the CSTR's small starts; on
    # models 1–4 the default and 1e-6 tie), A4 is one factor for every plant
    a10 = {(v, g) for j in JOINT_READINGS for e, v, g in j.values if e == "A10"}
    assert ("theta0_b=0.001", "the CSTR") in a10 and ("theta0_small=1e-6", "models 1–4") in a10
    assert all(("A4", "future_x=zero", "") in j.values for j in JOINT_READINGS)


def test_ties_multiply_a_sole_primary_is_in_every_composite_and_analysis_must_be_default():
    sw = (
        Switch("A1", "n=1", (("plant.noise_var", 1e-4),), "r"),
        Switch("A4", "z", (("controller.future_x", "zero"),), "r", controllers=("nlgpc",)),
        Switch("A9", "f", (("estimator.forgetting", 0.98),), "r"),
        Switch("A10", "c", (("estimator.theta0_b", 1e-3),), "r", plants=("cstr",)),
    )
    graded = {
        "A1": (r(D, STATED), r("n=1", STATED)),
        "A4": (r(D, CONVENTION), r("z", IMPLIED)),
        "A9": (r(D, STATED), r("f", STATED)),
        "A10": (r(D, STATED), r("c", STATED, True)),
        "X1": (r(D, CONVENTION),),
    }
    js = joint_readings(graded, sw)
    assert len(js) == 4 and all(("A4", "z", "") in j.values for j in js)
    assert {v for j in js for e, v, _ in j.values if e == "A1"} == {D, "n=1"}
    assert all(("A10", "c", "the CSTR") in j.values for j in js)  # models 1–4: the default
    with pytest.raises(ValueError, match="X1"):
        joint_readings({**graded, "X1": (r(D, CONVENTION), r("y", STATED))}, sw)
    with pytest.raises(ValueError, match="no switch"):
        joint_readings({"A4": (r(D, CONVENTION), r("missing", IMPLIED))}, sw)


def test_a_run_gets_only_the_values_that_reach_it():
    p1 = JOINT_READINGS[0]
    group = {FIG1: "models 1–4", FIG2: "models 1–4", FIG7: "models 1–4", FIG8: "the CSTR"}
    for key in (FIG1, FIG2, FIG7, FIG8):
        got = joint_settings(p1, key)
        want = []
        for sw in SWITCHES:
            if any(e == sw.ledger and v == sw.option and g in ("", group[key])
                   for e, v, g in p1.values) and applies(sw, key):  # fmt: skip
                want += list(sw.settings)
        assert list(got) == want, str(key)
    keys = {k for k, _ in joint_settings(p1, FIG2)}  # GPC, model 1
    assert "controller.future_x" not in keys and "estimator.theta0_b" not in keys
    assert "controller.future_x" in {k for k, _ in joint_settings(p1, FIG1)}
    assert "estimator.theta0_b" in {k for k, _ in joint_settings(p1, FIG8)}  # the CSTR's start
    assert "plant.bilinear_lag" in {k for k, _ in joint_settings(p1, FIG7)}  # model 4 only
    assert "plant.bilinear_lag" not in {k for k, _ in joint_settings(p1, FIG1)}


def test_composites_that_differ_only_off_a_run_give_it_one_key():
    """A10's two CSTR starts reach no model-1 run: the composites that differ only there
    give fig1 the same settings, so the run is made once."""
    pairs = [
        (a, b)
        for a, b in itertools.combinations(JOINT_READINGS, 2)
        if {(e, g) for (e, v, g), (_, w, _) in zip(a.values, b.values, strict=True) if v != w}
        == {("A10", "the CSTR")}
    ]
    assert pairs
    for a, b in pairs:
        assert joint_settings(a, FIG1) == joint_settings(b, FIG1)
        assert joint_settings(a, FIG8) != joint_settings(b, FIG8)
    units = {RunKey("fig1").with_(*joint_settings(j, FIG1)) for j in JOINT_READINGS}
    assert len(units) < len(JOINT_READINGS)


def test_the_memo_runs_a_shared_unit_once(monkeypatch):
    import experiments.studies.multiverse as mv

    ran: list[RunKey] = []
    monkeypatch.setattr(
        mv, "execute", lambda tasks, w: ran.extend(t.key for t in tasks) or {
            t.key: pd.DataFrame({"k": [str(t.key)]}) for t in tasks
        }
    )  # fmt: skip
    done: dict[Task, pd.DataFrame] = {}
    counts: dict[str, int] = {}
    a = Task(RunKey("fig1", (("x", 1),)), (0,))
    for _ in range(3):
        mv.memo({}, done, counts)([a], 1)
    assert ran == [a.key] and counts == {"run": 1, "reused": 2}


def test_a_switch_of_an_unknown_value_is_refused():
    assert switch_of("A1", D) is None
    with pytest.raises(ValueError, match="A1"):
        switch_of("A1", "noise_var=7")


# ------------------------------------------------------------------ the splice


def _frame(readings: list[tuple[str, str]], claims=("C1", "C2"), tag: str = "old") -> pd.DataFrame:
    return pd.DataFrame(
        [
            {"ledger": a, "option": o, "claim": c, "verdict": f"{tag}", "default": a == D}
            for a, o in readings
            for c in claims
        ]
    )


def test_a_splice_puts_new_readings_in_order_and_keeps_the_rest():
    order = [(D, D), ("A1", "x"), ("A2", "y"), (JOINT, "P1[A1 x]"), (JOINT, "P2[A1 default]")]
    old = _frame(order[:3])
    new = _frame(order[3:], tag="new")
    out = mv_splice(old, new, order)
    assert list(zip(out["ledger"], out["option"], strict=True)) == [
        r for r in order for _ in range(2)
    ]
    assert out.iloc[:6].equals(old)  # the other rows as they were
    again = mv_splice(out, _frame([("A1", "x")], tag="rerun"), order)  # replaces in place
    assert again[again["option"] == "x"]["verdict"].tolist() == ["rerun", "rerun"]
    assert len(again) == len(out)
    with pytest.raises(ValueError, match="not the study's"):
        mv_splice(old, _frame([("A7", "z")]), order)


def mv_splice(old, new, order):
    from experiments.studies.multiverse import splice

    return splice(old, new, order)


@pytest.mark.slow
def test_a_spliced_joint_reading_equals_a_full_runs_rows():
    """``--readings P1`` on top of a run without it gives the rows of a run with it."""
    from experiments.studies.multiverse import order, run_multiverse, splice

    a9 = next(s for s in SWITCHES if s.label == "A9 forgetting=0.98")
    p = [JOINT_READINGS[0], JOINT_READINGS[1]]
    kw = {"claims": ["C1"], "analysis_switches": []}
    full = run_multiverse([0], 1, switches=[a9], joints=p, **kw)
    without = run_multiverse([0], 1, switches=[a9], joints=[p[0]], **kw)
    some = run_multiverse([0], 1, switches=[], joints=[p[1]], with_default=False, **kw)
    spliced = splice(without, some, order())
    pd.testing.assert_frame_equal(spliced, full)


def test_select_names_readings_and_refuses_unknown_ones():
    from experiments.studies.multiverse import select

    assert select(["P2"]) == [JOINT_READINGS[1]]
    assert select([JOINT]) == list(JOINT_READINGS)
    assert select(["A1 noise_var=1e-4"])[0].label == "A1 noise_var=1e-4"
    with pytest.raises(ValueError, match="--readings: unknown 'P999'"):
        select(["P999"])


# ------------------------------------------------------------------ the headline


def _mv(rows: list[tuple[str, str, str, str, bool]]) -> pd.DataFrame:
    """A multiverse table from ``(ledger, option, claim, verdict, applied)``."""
    return multiverse_rows(rows, n=1, n_pass=1)


GRADED = {
    "A1": (r(D, STATED), r("noise_var=1e-4", STATED)),
    "A4": (r(D, CONVENTION), r("future_x=zero", IMPLIED, True)),
}
ONE = [
    (D, D, "C2e", "partly", False),
    ("A1", "noise_var=1e-4", "C2e", "reproduced", True),
    ("A4", "future_x=zero", "C2e", "partly", True),
]
P1 = "P1[A1 default; A4 future_x=zero]"
P2 = "P2[A1 noise_var=1e-4; A4 future_x=zero]"


def test_one_verdict_in_every_combination_is_the_headline_and_names_what_it_rests_on():
    mv = _mv([*ONE, (JOINT, P1, "C2e", "not reproduced", True),
              (JOINT, P2, "C2e", "not reproduced", True)])  # fmt: skip
    h, reason = headlines(mv, GRADED)["C2e"]
    assert h == "not reproduced"
    assert "non-default values: A4 future_x=zero" in reason
    assert "all 2 combinations of the tied values of A1 agree" in reason
    assert f"default reading's partly is taken at {AT} A4 default (convention)" in reason


def test_a_split_within_one_entry_depends_and_names_its_values():
    mv = _mv([*ONE, (JOINT, P1, "C2e", "partly", True), (JOINT, P2, "C2e", "reproduced", True)])
    h, reason = headlines(mv, GRADED)["C2e"]
    assert h == DEPENDS
    assert "A1 default → partly; noise_var=1e-4 → reproduced" in reason
    assert "joint with non-default values: A4 future_x=zero" in reason


def test_entries_that_split_one_at_a_time_but_agree_jointly_do_not_depend():
    """The case the issue names: A1 alone gives reproduced, A4 alone partly (one entry at a
    time: depends); jointly both combinations give partly."""
    mv = _mv([*ONE, (JOINT, P1, "C2e", "partly", True), (JOINT, P2, "C2e", "partly", True)])
    assert headlines(_mv(ONE), GRADED)["C2e"][0] == DEPENDS
    h, reason = headlines(mv, GRADED)["C2e"]
    assert h == "partly" and AT not in reason


def test_without_joint_rows_the_headline_falls_back_and_says_so():
    h, reason = headlines(_mv(ONE), GRADED)["C2e"]
    assert h == DEPENDS and reason.startswith(NOT_RUN)
    assert "one entry at a time" in reason


def test_joint_rows_are_no_part_of_the_robust_label():
    mv = _mv([*ONE, (JOINT, P1, "C2e", "not reproduced", True)])
    assert JOINT not in set(flips(mv)["ledger"])
    assert "P1" not in labels(mv)["C2e"][1]


def test_a_joint_reading_option_reads_back():
    j = JointReading("P7", (("A1", "noise_var=1e-4", "models 1–4"), ("A4", "future_x=zero", "")))
    assert parse_joint(j.option) == ("P7", j.values)
    with pytest.raises(ValueError, match="option"):
        parse_joint("A1 noise_var=1e-4")


def test_the_consistency_check_wants_every_joint_reading_or_none():
    from experiments.app.io import RESULTS
    from experiments.checks.consistency import multiverse_problems

    mv = pd.read_csv(RESULTS / "multiverse.csv")
    mv = mv[mv["ledger"] != JOINT]
    base = mv[mv["default"].astype(bool)]

    seeds = int(mv.loc[~mv["default"].astype(bool), "seeds"].iloc[0])

    def as_joint(option: str) -> pd.DataFrame:
        return base.assign(ledger=JOINT, option=option, default=False, applied=True, seeds=seeds)

    assert not any(JOINT in p for p in multiverse_problems(mv))  # none: an older multiverse
    one = pd.concat([mv, as_joint(JOINT_READINGS[0].option)], ignore_index=True)
    problems = multiverse_problems(one)
    assert f"reading {JOINT} {JOINT_READINGS[1].option}: missing" in problems
    # P1's own rows are complete wherever the default's are (other problems are the CSV's)
    assert not any(p.startswith(f"reading {JOINT} {JOINT_READINGS[0].option}") for p in problems)
    stale = pd.concat([mv, as_joint("P1[A1 noise_var=7]")], ignore_index=True)
    assert any("P1[A1 noise_var=7]: not a reading" in p for p in multiverse_problems(stale))


def test_the_report_states_what_the_joint_reading_concludes():
    from experiments.report.verdicts import joint_lines

    why = "joint primary reading (non-default values: A4 future_x=zero): not reproduced. "
    why += f"The default reading's partly is taken at {AT} A4 default (convention), A14 default "
    why += "(implied)."
    df = pd.DataFrame(
        {
            "claim": ["C1", "C1a", "C2"],
            "kind": ["summary", "claim", "summary"],
            "verdict": ["partly", "partly", "reproduced"],
            "headline": ["not reproduced", "not reproduced", "reproduced"],
            "headline_reason": [why, why, "joint primary reading (…): reproduced."],
        }
    )
    (line, _) = joint_lines(df)
    assert "C1 partly → not reproduced; C2 reproduced → reproduced" in line
    assert "1 of the 2 claims are positive at the defaults and not reproduced under it (C1)" in line
    assert "taken at A4 default (convention), A14 default (implied)." in line
    mv = pd.DataFrame(
        {
            "ledger": ["A4", "A14"],
            "option": ["future_x=zero", "root_rule=newton"],
            "claim": ["C1", "C1"],
            "verdict": ["not reproduced", "partly"],
        }
    )
    (line, _) = joint_lines(df, mv)
    assert (
        "A4 `future_x=zero` alone (the others at the default) gives not reproduced for C1" in line
    )
    assert "rest on A4's default, a `convention`" in line
    assert "A14 `root_rule=newton` alone" not in line  # it does not remove C1 by itself
    old = df.assign(headline_reason=f"{NOT_RUN}; one entry at a time: …")
    assert "has not been run" in joint_lines(old)[0]


def test_the_command_splices_only_the_named_readings(monkeypatch, tmp_path):
    """``--readings P2`` runs P2 alone (no default rows of its own) and writes the committed
    CSV back with P2's rows put in, the others byte for byte."""
    import experiments.studies.multiverse as mv
    from experiments.app.io import write_csv

    order = mv.order()
    old = pd.DataFrame(
        [
            {
                "ledger": a,
                "option": o,
                "claim": "C1",
                "verdict": "partly",
                "default": a == D,
                "applied": False,
                "seeds": 3,
                "n": 1,
                "n_pass": 1,
            }
            for a, o in order
            if a != JOINT
        ]
    )
    write_csv(old, tmp_path / "multiverse.csv")
    calls = []

    def fake(seeds, workers, **kw):
        calls.append((list(seeds), kw))
        return pd.DataFrame(
            [
                {
                    "ledger": j.ledger,
                    "option": j.option,
                    "claim": "C1",
                    "verdict": "reproduced",
                    "default": False,
                    "applied": True,
                    "seeds": 3,
                    "n": 1,
                    "n_pass": 1,
                }
                for j in kw["joints"]
            ]
        )

    monkeypatch.setattr(mv, "RESULTS", tmp_path)
    monkeypatch.setattr(mv, "run_multiverse", fake)
    monkeypatch.setattr(mv, "write", lambda df: write_csv(df, tmp_path / "multiverse.csv"))
    mv.main(["--readings", "P2", "--seeds", "3"])
    (seeds, kw) = calls[0]
    assert seeds == [0, 1, 2] and kw["joints"] == [JOINT_READINGS[1]]
    assert kw["switches"] == [] and kw["analysis_switches"] == [] and not kw["with_default"]
    out = pd.read_csv(tmp_path / "multiverse.csv")
    assert out[out["ledger"] == JOINT]["option"].tolist() == [JOINT_READINGS[1].option]
    assert len(out) == len(old) + 1 and out.iloc[: len(old)].equals(old)
    with pytest.raises(ConfigError, match=r"^--readings: .*seeds"):
        mv.main(["--readings", "P2", "--seeds", "4"])


def test_the_report_sections_of_the_multiverse_leave_the_joint_rows_out(tmp_path):
    from experiments.app.io import RESULTS
    from experiments.report.findings import pair_reversals
    from experiments.report.multiverse import multiverse_section

    mv = pd.read_csv(RESULTS / "multiverse.csv")
    mv = mv[mv["ledger"] != JOINT]
    base = mv[mv["default"].astype(bool)]
    flipped = base.assign(
        ledger=JOINT, option=JOINT_READINGS[0].option, default=False, applied=True,
        verdict=base["verdict"].map(lambda v: "partly" if v != "partly" else "reproduced"),
        n_pass=0,
    )  # fmt: skip
    both = pd.concat([mv, flipped], ignore_index=True)
    both.to_csv(tmp_path / "multiverse.csv", index=False)
    mv.to_csv(tmp_path / "one.csv", index=False)
    text = multiverse_section(tmp_path, tmp_path, tmp_path)
    assert "The 1 joint primary readings" in text
    assert JOINT_READINGS[0].option not in text
    assert pair_reversals(both).equals(pair_reversals(mv))


def test_a_split_names_only_the_ties_that_change_the_verdict():
    graded = {**GRADED, "A9": (r(D, STATED), r("forgetting=0.98", STATED))}
    one = [*ONE, ("A9", "forgetting=0.98", "C2e", "partly", True)]
    n4, f98 = "noise_var=1e-4", "forgetting=0.98"
    cases = [(D, D, "partly"), (D, f98, "partly"), (n4, D, "reproduced"), (n4, f98, "reproduced")]
    rows = [
        (JOINT, f"P{i}[A1 {a1}; A4 future_x=zero; A9 {a9}]", "C2e", v, True)
        for i, (a1, a9, v) in enumerate(cases, start=1)
    ]
    h, reason = headlines(_mv([*one, *rows]), graded)["C2e"]
    assert h == DEPENDS and "A1 default → partly; noise_var=1e-4 → reproduced" in reason
    assert "A9 default →" not in reason  # A9's tie moves no verdict
