"""The regression of every other committed result (experiments/checks/results.py, products.py).

The real re-runs are slow (that is `make test`'s job); these tests use the one fast
product (the GPC order selection, about a second) and stand-in products whose
"re-run" copies the pristine committed file, so that a tampered committed copy must
be caught by the comparison alone.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from experiments.app.entry import ConfigError, parse_command
from experiments.app.io import FIGURES, RESULTS
from experiments.checks import products as pr
from experiments.checks import results as cr
from experiments.checks.consistency import multiverse_problems
from experiments.checks.diff import KEY, compare_csv, keyed
from experiments.checks.path import rejudge, yardsticks_path
from experiments.checks.products import MULTIVERSE_SUBSET, PRODUCTS, Context, Product
from experiments.checks.results import check, uncovered

ORDER = "gpc_order_selection.csv"


def _snapshot(*roots: Path) -> dict[str, tuple[int, int]]:
    return {
        str(p): (p.stat().st_mtime_ns, p.stat().st_size)
        for root in roots
        for p in root.rglob("*")
        if p.is_file()
    }


def _copy(tmp: Path, *rels: str) -> Path:
    res = tmp / "results"
    for rel in rels:
        (res / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(RESULTS / rel, res / rel)
    return res


def _stand_in(pattern: str, keys: tuple[str, ...] | None, **kw) -> Product:  # type: ignore[no-untyped-def]
    """A product whose re-run writes the pristine committed files of ``pattern``."""

    def write(out: Path, ctx: Context) -> None:
        for p in RESULTS.glob(pattern):
            rel = p.relative_to(RESULTS)
            (out / rel).parent.mkdir(parents=True, exist_ok=True)
            df = pd.read_csv(p) if keys is not None else None
            if df is not None and kw.get("select") is not None:
                kw["select"](df, ctx).to_csv(out / rel, index=False)
            else:
                shutil.copy(p, out / rel)

    return Product("stand_in", ((pattern, keys),), write, "make something", **kw)


# --- which files are checked ----------------------------------------------------------------


def test_every_committed_csv_is_checked_here_or_by_compare() -> None:
    assert uncovered(RESULTS) == []
    assert {"metrics.csv", "claims.csv", "claims_per_seed.csv"} == set(cr.COMPARED_ELSEWHERE)
    for rel in ("bands/fig3.csv", "sweeps/gpc_lambda.csv", "multiverse.csv", "yardsticks.csv"):
        assert sum(p.covers(rel) for p in PRODUCTS) == 1, rel


def test_a_new_committed_csv_that_nothing_checks_fails(tmp_path: Path, capsys) -> None:
    res = _copy(tmp_path, ORDER)
    pd.DataFrame({"a": [1]}).to_csv(res / "new_study.csv", index=False)
    assert uncovered(res) == ["new_study.csv"]
    assert check(PRODUCTS, Context(res), files=[]) == 1  # the coverage check alone
    out = capsys.readouterr().out
    assert out.count("checked by nothing") == 1
    assert "results/new_study.csv: committed, but checked by nothing" in out


# --- the real fast product ------------------------------------------------------------------


def test_an_untouched_copy_passes_and_nothing_is_written_to_results(tmp_path: Path, capsys) -> None:
    res = _copy(tmp_path, ORDER)
    before = _snapshot(RESULTS, FIGURES, res)
    assert check(files=[ORDER], ctx=Context(res), coverage=False) == 0
    out = capsys.readouterr().out
    n = pd.read_csv(RESULTS / ORDER).size
    assert f"results/{ORDER}: {n} values match" in out
    assert _snapshot(RESULTS, FIGURES, res) == before


@pytest.mark.parametrize("tamper", ["number", "row", "label"])
def test_a_tampered_committed_copy_fails_naming_the_file(
    tmp_path: Path, capsys, tamper: str
) -> None:
    res = _copy(tmp_path, ORDER)
    df = pd.read_csv(res / ORDER)
    if tamper == "number":
        df.loc[3, "fit_rms"] *= 1 + 1e-4  # far beyond rtol 1e-6
    elif tamper == "row":
        df = df.drop(index=5)
    else:
        df.loc[2, "selected"] = not df.loc[2, "selected"]
    df.to_csv(res / ORDER, index=False, float_format="%.10g")
    assert check(files=[ORDER], ctx=Context(res), coverage=False) == 1
    out = capsys.readouterr().out
    assert f"results/{ORDER}: 1 of" in out and "1 beyond tolerance" in out
    assert "FAILED" in out.splitlines()[-1]
    if tamper == "row":
        assert "(row)" in out


def test_round_off_within_tolerance_passes(tmp_path: Path, capsys) -> None:
    res = _copy(tmp_path, ORDER)
    df = pd.read_csv(res / ORDER)
    df.loc[3, "fit_rms"] *= 1 + 1e-8
    df.to_csv(res / ORDER, index=False, float_format="%.12g")
    assert check(files=[ORDER], ctx=Context(res), coverage=False) == 0
    assert "0 beyond tolerance" in capsys.readouterr().out


def test_a_missing_committed_file_fails_before_any_rerun(tmp_path: Path, capsys, monkeypatch):
    res = tmp_path / "results"
    res.mkdir()

    def boom(out: Path, ctx: Context) -> None:
        raise AssertionError("re-ran with nothing to compare with")

    product = Product("order_selection", ((ORDER, ("plant",)),), boom, "make results")
    assert check((product,), Context(res), files=[ORDER], coverage=False) == 1
    out = capsys.readouterr().out
    assert f"results/{ORDER}: committed file missing (make results writes it)" in out


# --- the comparison of real committed files (stand-in re-runs) ------------------------------


def test_a_flipped_verdict_in_a_study_fails(tmp_path: Path, capsys) -> None:
    rel = "causes.csv"
    res = _copy(tmp_path, rel)
    product = _stand_in(rel, ("cause",))
    assert check((product,), Context(res), coverage=False) == 0
    df = pd.read_csv(res / rel)
    df.loc[0, "verdict"] = "shown" if df.loc[0, "verdict"] == "not shown" else "not shown"
    df.to_csv(res / rel, index=False, float_format="%.10g")
    assert check((product,), Context(res), coverage=False) == 1
    out = capsys.readouterr().out
    assert "verdict" in out and f"results/{rel}: 1 of" in out


@pytest.mark.parametrize("product", PRODUCTS, ids=lambda p: p.name)
def test_every_products_keys_name_each_committed_row_once(product: Product) -> None:
    for pattern, keys in product.files:
        files = sorted(RESULTS.glob(pattern))
        assert files, pattern
        if keys is None:
            continue
        for f in files:
            df = pd.read_csv(f)
            k = keyed(df, keys)[KEY]
            assert k.is_unique, f
            assert not k.str.contains("#").any(), f"{f}: keys {keys} repeat"


def test_a_file_the_rerun_stops_writing_or_starts_writing_fails(tmp_path: Path, capsys) -> None:
    res = tmp_path / "results"
    (res / "sub").mkdir(parents=True)
    pd.DataFrame({"x": [1.0]}).to_csv(res / "sub" / "a.csv", index=False)
    pd.DataFrame({"x": [2.0]}).to_csv(res / "sub" / "b.csv", index=False)

    def write(out: Path, ctx: Context) -> None:
        (out / "sub").mkdir()
        pd.DataFrame({"x": [1.0]}).to_csv(out / "sub" / "a.csv", index=False)
        pd.DataFrame({"x": [3.0]}).to_csv(out / "sub" / "c.csv", index=False)

    product = Product("sub", (("sub/*.csv", ("x",)),), write, "make results")
    assert check((product,), Context(res), coverage=False) == 1
    out = capsys.readouterr().out
    assert "results/sub/a.csv: 1 values match" in out
    assert "results/sub/b.csv: committed, but the re-run does not write it any more" in out
    assert "results/sub/c.csv: committed file missing (the re-run writes it" in out


def test_a_rerun_that_fails_is_one_line_and_the_others_still_run(tmp_path: Path, capsys) -> None:
    res = _copy(tmp_path, ORDER)

    def broken(out: Path, ctx: Context) -> None:
        raise RuntimeError("the study broke")

    bad = Product("bad", ((ORDER, ("plant",)),), broken, "make results")
    good = _stand_in(ORDER, ("plant", "nA", "nB"))
    assert check((bad, good), Context(res), coverage=False) == 1
    out = capsys.readouterr().out
    assert f"results/{ORDER}: the re-run failed: RuntimeError: the study broke" in out
    assert f"results/{ORDER}: {pd.read_csv(RESULTS / ORDER).size} values match" in out


def test_a_text_file_must_be_identical(tmp_path: Path, capsys) -> None:
    rel = "configs/fig3.yaml"
    res = _copy(tmp_path, rel)
    product = _stand_in("configs/*.yaml", None)
    assert check((product,), Context(res), files=[rel], coverage=False) == 0
    text = (res / rel).read_text()
    (res / rel).write_text(text.replace("N2: 3", "N2: 4", 1))
    assert "N2: 3" in text
    assert check((product,), Context(res), files=[rel], coverage=False) == 1
    out = capsys.readouterr().out
    assert "N2: 4" in out and "N2: 3" in out  # the diff's two sides
    assert f"results/{rel}: differs from the re-run" in out


def test_keys_repeat_with_a_count_and_fall_back_to_the_row_number() -> None:
    df = pd.DataFrame({"a": [1, 1, 2], "v": [0.1, 0.2, 0.3]})
    assert keyed(df, ("a", "absent"))[KEY].tolist() == ["a=1", "a=1 #1", "a=2"]
    assert keyed(df, ("absent",))[KEY].tolist() == ["#0", "#1", "#2"]
    assert keyed(df.iloc[:0], ("a",))[KEY].tolist() == []
    with pytest.raises(ValueError, match=KEY):
        keyed(df.assign(**{KEY: 1}), ("a",))


# --- the multiverse -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def multiverse() -> pd.DataFrame:
    return pd.read_csv(RESULTS / "multiverse.csv")


# That the committed multiverse is consistent (no problem at all) is the regression's
# whole-file check (experiments.checks.results, `problems`), not repeated here.


def test_a_stale_label_or_a_second_default_verdict_is_named(multiverse) -> None:
    """Three faults of claims.csv in one check with it (the check of the claims is most of
    its cost): a stale robustness label, a stale headline, and a default count that the
    multiverse's default reading does not give; each named once, nothing else."""
    claims = pd.read_csv(RESULTS / "claims.csv")
    stale = claims.copy()
    stale.loc[stale["claim"] == "C6b", "robust"] = "robust-looking but wrong"
    stale.loc[stale["claim"] == "C1b", "headline"] = "refuted"
    i = int(stale.index[stale["claim"] == "C2e"][0])
    stale.loc[i, "n_pass"] = int(stale.loc[i, "n_pass"]) + 1
    problems = multiverse_problems(multiverse, stale)
    assert sum(p.startswith("claims.csv C6b: robust") for p in problems) == 1, problems
    assert sum(p.startswith("claims.csv C1b: headline") for p in problems) == 1, problems
    assert sum(p.startswith("default C2e: n_pass") for p in problems) == 1, problems
    assert len(problems) == 3, problems


def _first(df: pd.DataFrame, **where) -> int:  # type: ignore[no-untyped-def]
    m = np.ones(len(df), dtype=bool)
    for k, v in where.items():
        m &= (df[k] == v).to_numpy()
    return int(df.index[m][0])


def test_a_verdict_that_does_not_follow_from_n_and_n_pass_is_named(multiverse) -> None:
    df = multiverse.copy()
    i = _first(df, ledger="A9", claim="C2a")  # a fraction row
    old = df.loc[i, "verdict"]
    df.loc[i, "verdict"] = "partly" if old != "partly" else "reproduced"
    problems = multiverse_problems(df)
    assert any(p.startswith("A9 forgetting=0.98 C2a: verdict") for p in problems), problems
    df = multiverse.copy()
    j = _first(df, ledger="A9", claim="C2a")
    df.loc[j, "n_pass"] = df.loc[j, "n"] + 1
    assert any("n_pass" in p for p in multiverse_problems(df))


def test_missing_rows_readings_and_wrong_flags_are_named(multiverse) -> None:
    """Five independent faults in one table, each named: a claims-table row gone, a
    reading gone, a wrong default flag, a second seed count, a duplicated row. One
    check of the whole file (it collects every problem, it stops at none), where five
    copies of the table were once checked one fault each."""
    df = multiverse.drop(index=_first(multiverse, ledger="A7", claim="C4a"))
    df = df[df["option"] != "To0=483"].copy()
    df.loc[_first(df, ledger="A2", claim="C1"), "default"] = True
    df.loc[7, "seeds"] = 10  # the default reading's C2b
    df = pd.concat([df, multiverse.loc[[3]]], ignore_index=True)  # the default's C1c again
    problems = multiverse_problems(df)
    assert any("A7 regressors=incremental: claims-table rows missing: C4a" in p
               for p in problems)  # fmt: skip
    assert "reading A13 To0=483: missing" in problems
    assert "ledger A13: no reading of it" in problems
    assert any("A2 period=25 C1: default = True" in p for p in problems)
    assert any("one positive seed count expected" in p for p in problems)
    assert any("default default C1c: 2 rows, one expected" in p for p in problems), problems


def test_a_row_its_switch_did_not_reach_repeats_the_default(multiverse) -> None:
    df = multiverse.copy()
    i = _first(df, ledger="A12", applied=False)  # the CSTR's units: models 1-4 untouched
    df.loc[i, "median"] = float(df.loc[i, "median"]) * 1.01 if pd.notna(df.loc[i, "median"]) else 1
    assert any("not applied, yet" in p and "median" in p for p in multiverse_problems(df))


def test_the_subset_names_readings_that_reach_its_claims(multiverse) -> None:
    from experiments.claims.analysis import ANALYSIS_SWITCHES
    from experiments.studies.multiverse import SWITCHES

    labels = {s.label for s in (*SWITCHES, *ANALYSIS_SWITCHES)}
    mine = multiverse["claim"].map(pr._claim_of).isin(pr.MULTIVERSE_CLAIMS)
    for label in MULTIVERSE_SUBSET:
        assert label in labels
        led, opt = label.split(" ", 1)
        rows = multiverse[(multiverse.ledger == led) & (multiverse.option == opt) & mine]
        summaries = rows[rows["claim"].isin(pr.MULTIVERSE_CLAIMS)]
        assert len(rows) and summaries["applied"].astype(bool).all(), label


def test_the_subset_selects_the_default_and_its_readings_rows(multiverse) -> None:
    sel = pr._multiverse_select(multiverse, Context())
    per = sel.groupby(["ledger", "option"], sort=False).size()
    mine = multiverse["claim"].map(pr._claim_of).isin(pr.MULTIVERSE_CLAIMS)
    n_rows = multiverse[mine].groupby(["ledger", "option"]).size().max()
    assert per[("default", "default")] == n_rows
    # the default, the subset's one-at-a-time readings, then its joint readings (P1 …)
    got = list(per.index)
    assert got[: 1 + len(MULTIVERSE_SUBSET)] == [("default", "default")] + [
        tuple(label.split(" ", 1)) for label in MULTIVERSE_SUBSET
    ]
    joint = [opt.partition("[")[0] for led, opt in got[1 + len(MULTIVERSE_SUBSET) :]]
    assert joint == list(pr.MULTIVERSE_JOINT)
    assert all(led == "joint" for led, _ in got[1 + len(MULTIVERSE_SUBSET) :])
    assert (per == n_rows).all()
    assert pr._multiverse_select(multiverse, Context(full=True)).equals(multiverse)


def test_the_multiverse_check_compares_the_subset_and_reports_consistency(
    tmp_path: Path, capsys
) -> None:
    res = _copy(tmp_path, "multiverse.csv")
    from experiments.claims.analysis import ANALYSIS_SWITCHES
    from experiments.studies.multiverse import SWITCHES

    product = _stand_in(
        "multiverse.csv",
        ("ledger", "option", "claim"),
        select=pr._multiverse_select,
        problems=lambda df, rd: multiverse_problems(df),
    )
    assert check((product,), Context(res), coverage=False) == 0
    out = capsys.readouterr().out
    from experiments.studies.readings import joint_readings

    n = 1 + len(SWITCHES) + len(ANALYSIS_SWITCHES) + len(joint_readings())
    assert f"results/multiverse.csv: consistent ({n} readings" in out
    assert "rows re-run match" in out
    df = pd.read_csv(res / "multiverse.csv")
    i = _first(df, ledger="A14", claim="C5a")  # in the subset
    df.loc[i, "n_pass"] = int(df.loc[i, "n_pass"]) + 1
    df.to_csv(res / "multiverse.csv", index=False)
    assert check((product,), Context(res), coverage=False) == 1
    out = capsys.readouterr().out
    assert "results/multiverse.csv: 1 of" in out  # the re-run's n_pass differs


# --- the command line -----------------------------------------------------------------------


def test_the_shared_options_of_the_studies_and_checks_commands(tmp_path: Path) -> None:
    """parse_command: the shared options only when asked, their defaults, the command's own
    options, and the shared checks as one-line ConfigErrors."""
    a = parse_command("doc\nmore", [], results="", figures=True, workers=2)
    assert (a.results, a.figures, a.workers) == (RESULTS, FIGURES, 2)
    assert not hasattr(a, "cache") and not hasattr(a, "json")
    b = parse_command(
        "doc",
        ["--cache", str(tmp_path), "--json", "--full"],
        cache="help",
        json=True,
        options=lambda p: p.add_argument("--full", action="store_true"),
    )
    assert b.cache == tmp_path and b.json and b.full and not hasattr(b, "results")
    with pytest.raises(SystemExit):  # argparse: an option the command does not have
        parse_command("doc", ["--workers", "3"])
    with pytest.raises(ConfigError, match=r"^--workers: must be >= 1, got -1$"):
        parse_command("doc", ["--workers", "-1"], workers=2)
    (tmp_path / "f").write_text("x")
    with pytest.raises(ConfigError, match=r"^--cache: .*f is a file; give a directory$"):
        parse_command("doc", ["--cache", str(tmp_path / "f")], cache="help")


def test_the_command_line_lists_checks_and_refuses_bad_input(tmp_path: Path, capsys) -> None:
    assert cr.main(["--list"]) == 0
    out = capsys.readouterr().out
    assert "multiverse" in out and "sweeps/*.csv" in out
    assert cr.main(["--results", str(tmp_path / "nowhere")]) == 1
    with pytest.raises(ConfigError, match=r"^--workers: must be >= 1"):
        cr.main(["--workers", "0"])
    res = _copy(tmp_path, ORDER)
    assert cr.main(["--only", "order_selection", "--results", str(res)]) == 0


def test_multiverse_subset_is_written_like_multiverse_write(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The subset re-run goes through the float format of multiverse.write, so that an
    unchanged re-run matches the committed file exactly (it once wrote full precision and
    showed hundreds of 1e-10 'moves')."""
    from experiments.app.io import write_csv
    from experiments.studies import multiverse as mv

    rows = pd.read_csv(RESULTS / "multiverse.csv").head(5)
    rows["median"] = rows["median"] * (1 + 1e-13)  # digits beyond the written precision
    monkeypatch.setattr(mv, "run_multiverse", lambda *a, **k: rows)
    pr._write_multiverse(tmp_path, pr.Context(RESULTS, 1, False))
    write_csv(rows, tmp_path / "want.csv")
    assert (tmp_path / "multiverse.csv").read_bytes() == (tmp_path / "want.csv").read_bytes()


# --- the limit solver's path (yardsticks): what a local solver pins down, and what not ------


def _yardsticks_pair() -> tuple[pd.DataFrame, pd.DataFrame]:
    """The committed yardsticks.csv and a copy in which each cell below moved."""
    ref = pd.read_csv(RESULTS / "yardsticks.csv")
    new = ref.copy()
    row = {c: (ref["model"] == "model2") & ~ref["noise"] & (ref["controller"] == c)
           for c in ("nmpc_local", "nmpc_multistart", "optimal", "optimal_whole")}  # fmt: skip
    for controller, column, rel in [
        ("optimal", "median_iae_post", 1e-5),  # the IAE it minimises: pinned down
        ("optimal", "median_iae_post_high", 1e-3),  # its split: the path
        ("optimal_whole", "median_iae_whole", 1e-5),  # the IAE it minimises
        ("optimal_whole", "median_iae_post", 1e-3),  # the other window: the path
        ("nmpc_local", "ratio_to_optimal", 1e-5),  # a controller against the limit: pinned down
        ("nmpc_local", "ratio_to_optimal_high", 1e-3),  # against the limit's split: the path
        ("nmpc_local", "ratio_to_optimal_low", 5e-2),  # … beyond even the path's tolerance
        ("nmpc_local", "median_iae_post", 1e-5),  # the controller itself
        ("optimal", "ratio_to_nlgpc_fixed", 9e-3),  # of the IAE it minimises: pinned down
        ("optimal_whole", "ratio_to_nlgpc_fixed", 9e-3),  # of the window it leaves free
        ("nmpc_local", "solve_ms_median", 2.0),  # CPU time: the machine's, never compared
        ("nmpc_local", "solves", 1e-3),  # … but the number of solves is the code's
        # optimal's whole-run IAE is its other window: so is its whole-run ratio
        ("optimal", "ratio_whole_to_optimal_whole", 1e-3),
        ("nmpc_local", "ratio_whole_to_optimal_whole", 1e-5),  # a controller's: pinned down
    ]:
        new.loc[row[controller], column] *= 1 + rel
    new.loc[row["nmpc_local"], "solves_capped"] = 3.0  # … and so is a solve at the cap
    # … but a multistart's random starts that stop at the cap are its path (another CPU)
    new.loc[row["nmpc_multistart"], "solves_capped"] = 3.0
    return ref, new


def test_a_limit_is_held_to_what_its_solver_pins_down_and_its_path_loosely() -> None:
    ref, new = _yardsticks_pair()
    keys = next(p for p in PRODUCTS if p.name == "yardsticks").keys_of("yardsticks.csv")
    diff = compare_csv(ref, new, keys)
    judged = rejudge(diff, yardsticks_path("yardsticks.csv", diff, keyed(ref, keys)))
    got = {
        (n.split("controller=")[1], m): (bool(b), bool(p))
        for n, m, b, p in judged[["name", "metric", "beyond", "path"]].itertuples(index=False)
    }
    assert got == {
        ("optimal", "median_iae_post"): (True, False),
        ("optimal", "median_iae_post_high"): (False, True),
        ("optimal_whole", "median_iae_whole"): (True, False),
        ("optimal_whole", "median_iae_post"): (False, True),
        ("nmpc_local", "ratio_to_optimal"): (True, False),
        ("nmpc_local", "ratio_to_optimal_high"): (False, True),
        ("nmpc_local", "ratio_to_optimal_low"): (True, True),
        ("nmpc_local", "median_iae_post"): (True, False),
        ("optimal", "ratio_to_nlgpc_fixed"): (True, False),
        ("optimal_whole", "ratio_to_nlgpc_fixed"): (False, True),
        ("nmpc_local", "solve_ms_median"): (False, True),
        ("nmpc_local", "solves"): (True, False),
        ("nmpc_local", "solves_capped"): (True, False),
        ("optimal", "ratio_whole_to_optimal_whole"): (False, True),
        ("nmpc_local", "ratio_whole_to_optimal_whole"): (True, False),
        ("nmpc_multistart", "solves_capped"): (False, True),
    }


def test_the_solvers_trail_may_differ_but_not_lose_a_row_or_a_value() -> None:
    ref = pd.read_csv(RESULTS / "yardsticks_limit.csv")
    keys = next(p for p in PRODUCTS if p.name == "yardsticks").keys_of("yardsticks_limit.csv")
    new = ref.copy()
    i = ref.index[(ref["iae"] > 1) & ref["nit"].notna()][:6]  # stages of a solve
    new.loc[i[0], "nit"] += 7  # another path to the same end
    new.loc[i[0], "message"] = "ABNORMAL: "
    new.loc[i[1], "iae"] *= 1 + 1e-3  # a stage's IAE, within the path's tolerance
    new.loc[i[2], "iae"] *= 1.5  # … and far beyond it
    new.loc[i[3], "nfev"] = np.nan  # a count lost
    new.loc[i[4], "replay_error"] = 1e-6  # the replay of the limit: a check, pinned down
    new = new.drop(index=i[5])  # a stage the re-run does not have
    diff = compare_csv(ref, new, keys)
    judged = rejudge(diff, yardsticks_path("yardsticks_limit.csv", diff, keyed(ref, keys)))
    beyond = {m: sorted(judged.loc[judged["metric"] == m, "beyond"]) for m in judged["metric"]}
    assert beyond == {
        "nit": [False],
        "message": [False],
        "iae": [False, True],
        "nfev": [True],
        "replay_error": [True],
        "(row)": [True],
    }
    path = dict(zip(judged["metric"], judged["path"], strict=False))
    assert not path["replay_error"] and not path["(row)"] and path["nit"] and path["iae"]
