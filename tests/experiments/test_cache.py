"""The run cache of ``make figures``: what it gives back is what the code computes."""

from __future__ import annotations

import json
import os
import pickle
import shutil
import tempfile
from pathlib import Path

import pandas as pd
import pytest

from experiments.app import cache
from experiments.app.entry import command
from experiments.claims import evaluate_claims
from experiments.claims.execute import TASK, _cache_parts, execute
from experiments.claims.keys import RunKey, Task
from experiments.paper import figures

ROOT = Path(__file__).resolve().parents[2]


def _tasks() -> list[Task]:
    return [Task(RunKey("fig3"), (0, 1)), Task(RunKey("fig4", (("controller.lam", 0.1),)), (3,))]


def test_off_unless_enabled_and_nothing_written(tmp_path: Path) -> None:
    assert cache.active() is None
    assert cache.is_missing(cache.load("k", [1]))
    cache.store("k", [1], "value")  # off: a no-op
    calls = []
    assert cache.cached("k", [1], lambda: calls.append(1) or 7) == 7
    assert cache.cached("k", [1], lambda: calls.append(1) or 7) == 7
    assert calls == [1, 1]
    with cache.enabled(tmp_path / "c"):
        assert cache.active() == tmp_path / "c"
    assert cache.active() is None


def test_a_task_given_again_equals_the_task_run(tmp_path: Path) -> None:
    fresh = execute(_tasks(), workers=1)
    with cache.enabled(tmp_path):
        first = execute(_tasks(), workers=1)
        assert cache.counts() == (0, 2)
    with cache.enabled(tmp_path):
        again = execute(_tasks(), workers=2)
        assert cache.counts() == (2, 0)
    for k in fresh:
        pd.testing.assert_frame_equal(first[k], fresh[k], check_exact=True)
        pd.testing.assert_frame_equal(again[k], fresh[k], check_exact=True)


def test_the_claims_table_from_the_cache_is_the_table(tmp_path: Path) -> None:
    fresh = evaluate_claims(seeds=range(2), workers=1, claims=("C1",))
    with cache.enabled(tmp_path):
        evaluate_claims(seeds=range(2), workers=1, claims=("C1",))
        again = evaluate_claims(seeds=range(2), workers=1, claims=("C1",))
        hit, miss = cache.counts()
    assert hit > 0 and miss == hit  # the second evaluation ran nothing
    pd.testing.assert_frame_equal(again.table, fresh.table, check_exact=True)


def test_other_seeds_or_settings_are_another_entry() -> None:
    a, b = _tasks()
    assert cache.key(TASK, _cache_parts(a)) != cache.key(TASK, _cache_parts(b))
    other_seeds = Task(a.key, (0, 2))
    assert cache.key(TASK, _cache_parts(a)) != cache.key(TASK, _cache_parts(other_seeds))
    assert cache.key(TASK, _cache_parts(a)) == cache.key(TASK, _cache_parts(Task(a.key, (0, 1))))


def test_the_fingerprint_covers_the_code_the_configs_and_the_style() -> None:
    files = {p.resolve() for _, paths in cache.sources() for p in paths}
    for rel in (
        "nlgpc/loop.py",
        "nlgpc/controllers/nlgpc.py",
        "experiments/app/cache.py",
        "experiments/claims/verdict.py",
        "configs/config.yaml",
        "configs/plant/model2.yaml",
        "experiments/paper/nlgpc.mplstyle",
    ):
        assert (ROOT / rel).resolve() in files, rel
    assert len(cache.fingerprint()) == 64


def test_a_changed_byte_or_name_changes_the_digest(tmp_path: Path) -> None:
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 2\n")
    paths = sorted(tmp_path.glob("*.py"))
    before = cache.digest(paths, tmp_path)
    (tmp_path / "a.py").write_text("x = 2\n")
    assert cache.digest(paths, tmp_path) != before
    (tmp_path / "a.py").write_text("x = 1\n")
    assert cache.digest(paths, tmp_path) == before
    (tmp_path / "a.py").rename(tmp_path / "c.py")
    assert cache.digest(sorted(tmp_path.glob("*.py")), tmp_path) != before


def test_a_damaged_entry_is_run_again_and_rewritten(tmp_path: Path) -> None:
    with cache.enabled(tmp_path):
        cache.store("k", [1], {"v": 1})
        (entry,) = tmp_path.rglob("*.pkl")
        entry.write_bytes(b"not a pickle")
        assert cache.cached("k", [1], lambda: {"v": 2}) == {"v": 2}
        assert pickle.loads(entry.read_bytes()) == {"v": 2}
        assert not list(tmp_path.rglob("*.tmp"))


def test_only_the_current_and_two_newest_other_fingerprints_are_kept(tmp_path: Path) -> None:
    for i, name in enumerate(["old1", "old2", "old3", "old4"]):
        (tmp_path / name).mkdir()
        os.utime(tmp_path / name, (1000 + i, 1000 + i))
    with cache.enabled(tmp_path):
        pass
    kept = sorted(p.name for p in tmp_path.iterdir())
    assert kept == sorted([cache.fingerprint()[:20], "old3", "old4"])


def test_figures_from_the_cache_are_the_drawn_bytes_and_a_changed_input_redraws(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    results, figs, store = ROOT / "results", tmp_path / "figures", tmp_path / "cache"
    monkeypatch.setattr(figures, "EXPERIMENTS", {"fig3": figures.EXPERIMENTS["fig3"]})
    monkeypatch.setattr(figures, "COMPARISONS", {})
    with cache.enabled(store):
        drawn = figures.draw_all(results, figs, jobs=1)
    first = {p.name: p.read_bytes() for p in drawn}
    for p in drawn:
        p.unlink()

    def no_drawing(task: object) -> list[Path]:
        raise AssertionError(f"drew {task} although its inputs are unchanged")

    monkeypatch.setattr(figures, "_draw", no_drawing)
    with cache.enabled(store):
        again = figures.draw_all(results, figs, jobs=1)
    assert {p.name: p.read_bytes() for p in again} == first
    # a copy of the results is the same input; one changed trajectory is drawn again
    copy = tmp_path / "results"
    copy.mkdir()
    shutil.copy(results / "metrics.csv", copy)
    for name in ("trajectories", "configs", "bands"):
        shutil.copytree(results / name, copy / name)
    with cache.enabled(store):
        figures.draw_all(copy, figs, jobs=1)  # the same bytes elsewhere: given again
    traj = copy / "trajectories" / "fig3.csv"
    traj.write_text(traj.read_text().replace("\n1,", "\n1.0,", 1))
    with cache.enabled(store), pytest.raises(AssertionError, match="inputs are unchanged"):
        figures.draw_all(copy, figs, jobs=1)


def test_only_reproduce_and_the_regressions_own_folder_turn_the_cache_on() -> None:
    """make results and the regression must re-run: only make figures and make multiverse
    open .cache/runs; the regression opens a folder of its own (the next tests)."""
    users = sorted(
        p.relative_to(ROOT).as_posix()
        for p in (ROOT / "experiments").rglob("*.py")
        if "cache.enabled(" in p.read_text() and p.name != "cache.py"
    )
    assert users == [
        "experiments/checks/regression.py",
        "experiments/checks/results.py",
        "experiments/paper/reproduce.py",
        "experiments/studies/multiverse.py",
    ]
    makefile = (ROOT / "Makefile").read_text()
    results_rule = makefile.split("\nresults:")[1].split("\n\n")[0]
    assert "--cache" not in results_rule and "--cache" not in makefile.split("\ntest:")[1][:300]
    assert "experiments.checks.regression" in makefile.split("\ntest:")[1][:300]


def test_the_regression_shares_runs_only_in_a_new_empty_folder_it_removes(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from experiments.checks import compare, regression, results
    from experiments.checks.products import Context

    seen: dict[str, object] = {}

    def fake_compare(argv: list[str]) -> int:
        here = cache.active()
        assert here is not None and not list(here.rglob("*.pkl"))  # new: no entry in it
        assert here.resolve() != (ROOT / ".cache" / "runs").resolve()
        cache.store("k", [1], "made by the compare step")
        seen["compare"] = here
        return 1  # a moved value: the status is kept, the other check still runs

    def fake_check(products: object, ctx: Context, timings: dict | None = None) -> int:  # type: ignore[type-arg]
        seen["results"] = ctx.runs
        with cache.enabled(ctx.runs):
            seen["shared"] = cache.load("k", [1])
        assert timings is not None
        timings["paper"] = {"wall_s": 1.0, "cpu_s": 2.0}
        return 0

    monkeypatch.setattr(compare, "main", fake_compare)
    monkeypatch.setattr(results, "check", fake_check)
    times = tmp_path / "times.json"
    with cache.enabled(tmp_path):  # a cache a caller opened is not the regression's
        assert regression.main(["--times", str(times)]) == 1
    assert seen["results"] == seen["compare"] and seen["shared"] == "made by the compare step"
    assert not Path(str(seen["compare"])).exists()  # removed at the end
    parts = json.loads(times.read_text())  # the parts' seconds, for make bench WITH_TEST=1
    assert parts["products"] == {"paper": {"wall_s": 1.0, "cpu_s": 2.0}}
    assert parts["start_up"]["cpu_s"] > 0  # this process's CPU before main: the imports
    assert all(parts[k]["cpu_s"] >= 0 and parts[k]["wall_s"] >= 0 for k in ("compare", "results"))


def test_results_runs_its_products_with_the_cache_off_unless_given_one(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from experiments.checks import results
    from experiments.checks.products import PRODUCTS, Context

    seen = []
    monkeypatch.setattr(results, "check_product", lambda p, c, m: seen.append(cache.active()) or 0)
    paper = [p for p in PRODUCTS if p.name == "paper"]
    with cache.enabled(tmp_path / "theirs"):  # e.g. a caller's .cache/runs: never read
        assert results.check(paper, Context(workers=1), coverage=False) == 0
        assert results.check(paper, Context(workers=1, runs=tmp_path), coverage=False) == 0
    assert seen == [None, tmp_path]


def test_a_change_of_code_during_the_block_drops_what_it_stored(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    with cache.enabled(tmp_path):
        cache.store("k", [1], "before the edit")
        assert list(tmp_path.rglob("*.pkl"))
        monkeypatch.setattr(cache, "_fingerprint", lambda: "another version of the code")
    assert not list(tmp_path.rglob("*.pkl"))
    monkeypatch.undo()
    with cache.enabled(tmp_path):  # unchanged code: the entry stays
        cache.store("k", [1], "kept")
    assert len(list(tmp_path.rglob("*.pkl"))) == 1


def test_an_entry_that_cannot_be_stored_is_skipped_not_fatal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def gone(*args: object, **kwargs: object) -> None:
        raise FileNotFoundError("pruned by another run")

    with cache.enabled(tmp_path):
        monkeypatch.setattr(tempfile, "mkstemp", gone)  # what atomic_write makes its file with
        assert cache.cached("k", [1], lambda: 42) == 42


def test_the_fingerprint_names_the_cpu_and_the_libraries_behind_the_bytes(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import platform
    import zlib

    cpu = cache._cpu()
    assert cpu[0] == platform.machine() and len(cpu) > 1
    for switch in cache.KERNEL_SWITCHES:  # another kernel, other last bits: another key
        monkeypatch.setenv(switch, "a-kernel-of-this-test")
        assert cache._cpu() != cpu
        monkeypatch.undo()
    assert {"pillow", "matplotlib", "numpy", "hydra-core"} <= set(cache.LIBRARIES)
    assert zlib.ZLIB_RUNTIME_VERSION  # hashed with them


def test_a_users_matplotlibrc_changes_no_figure(tmp_path: Path) -> None:
    """The figures (and so the cached ones) are drawn on matplotlib's defaults under the
    style file, whatever the user's matplotlibrc sets."""
    import matplotlib

    from experiments.studies.multiverse_figures import plot_grid

    results = ROOT / "results"
    mv = pd.read_csv(results / "multiverse.csv")
    mv = mv[mv["claim"].isin(mv["claim"].drop_duplicates().iloc[:3])]

    def draw(out: Path) -> dict[str, bytes]:
        paths = figures._draw_run("fig3", results, out)
        plot_grid(mv, out / "grid.png")
        paths += [out / "grid.png", out / "grid.pdf"]
        return {p.name: p.read_bytes() for p in paths}

    plain = draw(tmp_path / "plain")
    rc = {"axes.edgecolor": "red", "lines.linewidth": 5.0, "font.size": 20.0, "figure.dpi": 50}
    with matplotlib.rc_context(rc):
        odd = draw(tmp_path / "odd")
    assert odd.keys() == plain.keys()
    for name in plain:
        assert odd[name] == plain[name], name


def test_the_tasks_done_before_an_interrupt_are_kept(tmp_path: Path) -> None:
    """Each task's records are stored as they arrive, so a Ctrl-C (here: a task that
    fails) keeps the tasks before it and the next run resumes from them."""
    good, bad = _tasks()[0], Task(RunKey("fig3", (("controller.N2", 0),)), (0,))
    with cache.enabled(tmp_path), pytest.raises(Exception, match="N2"):
        execute([good, bad], workers=1)
    with cache.enabled(tmp_path):
        execute([good], workers=1)
        assert cache.counts() == (1, 0)


@pytest.mark.parametrize(
    "module", ["experiments.paper.reproduce", "experiments.studies.multiverse"]
)
def test_a_file_as_the_cache_is_refused_before_any_run(
    module: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import importlib

    not_a_dir = tmp_path / "cache.txt"
    not_a_dir.write_text("")
    main = importlib.import_module(module).main
    with pytest.raises(SystemExit) as exit_:
        command(lambda: main(["--cache", str(not_a_dir)]))  # as python -m ends
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --cache: {not_a_dir} is a file") and err.count("\n") == 1


def test_a_removed_cache_folder_is_never_made_again(tmp_path: Path) -> None:
    """The regression's shared folder is removed at its end; a worker still storing
    then (an interrupt) must not leave it behind."""
    folder = tmp_path / "runs"
    with cache.enabled(folder):
        assert folder.is_dir()  # made when the block opens
        shutil.rmtree(folder)
        cache.store("k", [1], "stored after the end")
    assert not folder.exists()


def test_the_products_workers_store_into_the_regressions_folder(tmp_path: Path) -> None:
    """With ``runs`` given, the products re-run side by side (worker processes) share it:
    the paper product's runs land there."""
    from experiments.checks import results
    from experiments.checks.products import PRODUCTS, Context

    two = [p for p in PRODUCTS if p.name in ("paper", "order_selection")]
    runs = tmp_path / "runs"
    runs.mkdir()
    assert results.check(two, Context(workers=2, runs=runs), coverage=False) == 0
    assert list(runs.rglob("paper-run/*.pkl"))
