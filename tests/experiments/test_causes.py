"""Causes as counterfactuals (experiments/studies/causes*.py, results/causes.csv): the mechanism
counters against hand-made runs, one cause end to end, and the citations of the docs."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

from experiments.app.io import RESULTS, ROOT
from experiments.paper.registry import EXPERIMENTS
from experiments.studies.causes import (
    CAUSES,
    COLUMNS,
    NOT_SHOWN,
    SHOWN,
    STATUSES,
    status,
)
from experiments.studies.causes_events import decaying_windows, reversals
from experiments.studies.causes_runs import Outcome, Runner, chance_p, fisher_p, wilcoxon_p
from nlgpc.loop import Result

CITE = re.compile(r"`causes\.csv` `(\w+)`: ")
# The causes docs/discussion.md states as shown: each must stay shown (its counterfactual
# must keep removing the effect), or the sentence must become a conjecture.
STATED_SHOWN = {
    "lambda_bias",
    "lockup_dead_zone",
    "lockup_bound",
    "vertex_lower_setpoint_model2",
    "vertex_lower_setpoint_model4",
    "gpc_sign_slow_transient",
    "gpc_heavy_slow_transient",
    "b1_zero_activity",
    "b1_zero_iae",
    "cstr_fi_bound",
    "cstr_ti_root_rule",
}


def _result(u: np.ndarray, y: np.ndarray, w: np.ndarray) -> Result:
    n = u.size
    return Result(
        t=np.arange(n, dtype=float), w=w, y=y, u=u, x=u.copy(), yhat=np.zeros((n, 2)),
        theta=np.zeros((n, 1)), param_names=["a1"], horizon=(2, 3), samples=n,
        bounds=(-100.0, 100.0),
    )  # fmt: skip


def test_reversals_count_moves_that_change_direction() -> None:
    w = np.zeros(60)
    u = np.concatenate([np.zeros(50), [1.0, 0.0, 1.0, 0.0, 1.0, 2.0, 3.0, 3.0, 4.0, 5.0]])
    # moves within t >= 50: −1, +1, −1, +1, +1, +1, (0 dropped), +1, +1: 3 reversals in 7 pairs
    assert reversals(_result(u, w, w), 50) == pytest.approx(3 / 7)


def test_decaying_windows_tell_a_transient_from_a_constant_offset() -> None:
    w = np.repeat([1.0, 0.0, 1.0, 0.0], 50)
    t = np.arange(200)
    decaying = w - 0.3 * np.exp(-(t % 50) / 30.0) * np.where(w > 0, 1, -1)
    n_dec, n = decaying_windows(_result(np.zeros(200), decaying, w), 50)
    assert (n_dec, n) == (3, 3)
    rng = np.random.default_rng(0)
    rising = w - 0.01 * (t % 50) / 50 * np.where(w > 0, 1, -1) + 1e-6 * rng.standard_normal(200)
    assert decaying_windows(_result(np.zeros(200), rising, w), 50) == (0, 3)


@pytest.mark.slow
def test_the_lockup_cause_on_two_seeds() -> None:
    """Seed 6 locks on model 1, seed 0 does not; without the dead zone neither does."""
    c = next(x for x in CAUSES if x.id == "lockup_dead_zone")
    o = c.compute(Runner([0, 6]))
    assert (o.with_cause, o.without_cause, o.removed) == (1.0, 0.0, True)
    assert o.events_with > 100 and o.events_without == 0  # skips with u on the bound


def test_committed_causes_and_the_discussions_citations() -> None:
    df = pd.read_csv(RESULTS / "causes.csv")
    assert list(df.columns) == COLUMNS
    assert list(df["cause"]) == [c.id for c in CAUSES]
    assert set(df["verdict"]) <= {SHOWN, NOT_SHOWN}
    assert set(df["status"]) <= set(STATUSES)
    # every seeded row has a test's p-value; a noise-free one says it needs none
    seeded = df["seeds"] > 1
    assert df.loc[seeded, "p_value"].between(0, 1).all()
    assert df.loc[~seeded, "test"].str.contains("noise-free, one run each").all()
    np.testing.assert_allclose(df["effect"], df["without_cause"] - df["with_cause"])
    rows = df.set_index("cause")
    # the four causes issue 24 restates, from what the counterfactuals measured
    assert rows.loc["cstr_ti_root_rule", "status"] == "partly"  # other settings remove it too
    assert "plant.To0=483" in rows.loc["cstr_ti_root_rule", "others"]
    assert "800" in rows.loc["gpc_heavy_slow_transient", "counterfactual"]
    assert rows.loc["gpc_loose_startup", "verdict"] == NOT_SHOWN  # every seed still leaves
    assert (
        rows.loc["gpc_loose_startup", "events_without"]
        > rows.loc["gpc_loose_startup", "events_with"]
    )  # later: the identified start delays the exit
    for cid in STATED_SHOWN:
        assert rows.loc[cid, "verdict"] == SHOWN, cid
    text = (ROOT / "docs" / "discussion.md").read_text()
    cited = CITE.findall(text)
    assert set(cited) >= STATED_SHOWN
    for m in CITE.finditer(text):
        cid = m.group(1)
        assert text[m.end() :].replace("\n  ", " ").startswith(rows.loc[cid, "citation"]), cid
    # a cause cited as not shown is called a conjecture in the same bullet
    for bullet in text.split("\n- "):
        for cid in CITE.findall(bullet):
            if rows.loc[cid, "verdict"] == NOT_SHOWN:
                assert "conjecture" in bullet, cid


def _outcome(removed: bool, p: float, others: tuple = ()) -> Outcome:
    return Outcome(200, 1.0, 0.0, 1.0, 0.0, 0.5, removed, p, "", others)


def test_status_from_removal_significance_and_the_other_settings() -> None:
    assert status(_outcome(True, 0.01)) == "supported"
    assert status(_outcome(True, float("nan"))) == "supported"  # noise-free: exact
    assert status(_outcome(True, 0.2)) == "partly"  # removed, but not significantly
    assert status(_outcome(True, 0.01, (("period=25", 0.0, True),))) == "partly"  # not alone
    assert status(_outcome(True, 0.01, (("period=25", 1.0, False),))) == "supported"
    assert status(_outcome(False, 0.01)) == "partly"  # moved, not removed
    assert status(_outcome(False, 0.2)) == "refuted"
    assert status(_outcome(False, float("nan"))) == "refuted"
    nothing = Outcome(200, float("nan"), float("nan"), 0.0, 0.0, 0.5, False)
    assert status(nothing) == "open"


def test_the_tests_against_their_closed_forms() -> None:
    from math import comb

    # Fisher, 5 of 200 against 0 of 200: all five in one group, either one (two-sided)
    assert fisher_p(5, 200, 0, 200) == pytest.approx(2 * comb(200, 5) / comb(400, 5))
    # Wilcoxon signed-rank, exact: n pairs all one way give 2 / 2^n
    assert wilcoxon_p([2, 3, 4, 5, 6, 7], [1, 1, 1, 1, 1, 1]) == pytest.approx(2 / 2**6)
    assert wilcoxon_p([1, 2], [1, 2]) == 1.0 and np.isnan(wilcoxon_p([np.inf], [1.0]))
    # the sign test against chance: k of n against 1/2
    assert chance_p(10, 10) == pytest.approx(2 * 0.5**10)
    assert chance_p(5, 10) == pytest.approx(1.0)


def test_the_report_cites_every_cause() -> None:
    report = (ROOT / "REPORT.md").read_text()
    for c in pd.read_csv(RESULTS / "causes.csv").itertuples():
        assert f"**{c.cause}**" in report and c.citation in report, c.cause


class _Asked(Exception):
    """Raised by :func:`_first_run`'s runner: the cause asked for its first run."""


def _first_run(cause_id: str) -> tuple[str, ...]:
    """The overrides of the first run the cause ``cause_id`` asks for (none is run)."""

    def runner(*overrides: str) -> None:
        raise _Asked(overrides)

    c = next(x for x in CAUSES if x.id == cause_id)
    with pytest.raises(_Asked) as asked:
        c.compute(runner)  # type: ignore[arg-type]
    return asked.value.args[0]


@pytest.mark.parametrize(
    ("model", "claim"), [("model2", "C2f"), ("model3", "C3f"), ("model4", "C4b")]
)
def test_each_vertex_cause_runs_its_models_nlgpc_figure(model: str, claim: str) -> None:
    """The vertex cause of a model runs the paper's NLGPC figure of that model."""
    cause = next(x for x in CAUSES if x.id == f"vertex_lower_setpoint_{model}")
    assert cause.explains.startswith(f"{claim} ")
    (override,) = _first_run(cause.id)
    name = override.removeprefix("experiment=")
    assert (EXPERIMENTS[name].plant, EXPERIMENTS[name].controller) == (model, "nlgpc")
    assert EXPERIMENTS[name].figure is not None
