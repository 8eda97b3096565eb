"""The report's sections beyond the paper are computed from results/ (a changed fact shows)."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pandas as pd
import pytest

from experiments.app.io import RESULTS
from experiments.report.build import studies_section
from experiments.report.disturbances import disturbances_section
from experiments.report.sections import constraints_section
from experiments.report.tuning_map import tuning_map_section
from experiments.report.yardsticks import yardsticks_section

FILES = (
    "gpc_best_vs_nlgpc.csv",
    "yardsticks.csv",
    "disturbances.csv",
    "gpc_tuning_map.csv",
    "gpc_tuning_frontier.csv",
)
HEADINGS = {
    "gpc_tuning_map": '## GPC tuning map: "after much tuning"',
    "yardsticks": "## Yardsticks: how close to the best achievable",
    "disturbances": "## Disturbances (C5 beyond model error)",
}


def _copy(tmp: Path, names: tuple[str, ...]) -> Path:
    res = tmp / "results"
    res.mkdir()
    for n in names:
        shutil.copy(RESULTS / n, res / n)
    return res


def test_studies_section_follows_the_csvs(tmp_path: Path) -> None:
    res = _copy(tmp_path, FILES)
    before = studies_section(res, tmp_path, tmp_path)
    for h in HEADINGS.values():
        assert before.count(h) == 1
    assert "## Studies beyond the paper" not in before  # one section per study now
    tmap = pd.read_csv(res / "gpc_tuning_map.csv")
    n_stable = int((tmap[tmap["model"] == "model2"]["unstable_frac"] == 0).sum())
    assert f"model2: {n_stable} of" in before
    tmap.loc[tmap["model"] == "model2", "unstable_frac"] = 0.0  # every tuning stable now
    tmap.to_csv(res / "gpc_tuning_map.csv", index=False)
    dist = pd.read_csv(res / "disturbances.csv")
    dist.loc[0, "scenario"] = "flipped"
    dist.to_csv(res / "disturbances.csv", index=False)
    after = studies_section(res, tmp_path, tmp_path)
    n_all = int((tmap["model"] == "model2").sum())
    assert f"model2: {n_all} of {n_all}" in after and "flipped" in after


@pytest.mark.parametrize("stem", list(HEADINGS))
def test_each_section_links_its_figure_only_when_drawn(tmp_path: Path, stem: str) -> None:
    res = _copy(tmp_path, FILES)
    figs = tmp_path / "figures"
    figs.mkdir()
    link = f"![{stem}](figures/{stem}.png)"
    assert link not in studies_section(res, figs, tmp_path)
    (figs / f"{stem}.png").write_bytes(b"")
    text = studies_section(res, figs, tmp_path)
    assert link in text and f"[PDF](figures/{stem}.pdf)" in text
    section = text.split(HEADINGS[stem], 1)[1].split("\n## ", 1)[0]
    assert link in section  # under its own heading


def test_each_section_vanishes_without_its_csv(tmp_path: Path) -> None:
    res = _copy(tmp_path, FILES)
    (res / "yardsticks.csv").unlink()
    text = studies_section(res, tmp_path, tmp_path)
    assert HEADINGS["yardsticks"] not in text
    assert HEADINGS["gpc_tuning_map"] in text and HEADINGS["disturbances"] in text
    (res / "gpc_best_vs_nlgpc.csv").unlink()
    assert tuning_map_section(res, tmp_path, tmp_path) == ""
    assert yardsticks_section(res, tmp_path, tmp_path) == ""
    (res / "disturbances.csv").unlink()
    assert disturbances_section(res, tmp_path, tmp_path) == ""


def test_studies_and_constraints_sections_vanish_without_their_files(tmp_path: Path) -> None:
    assert studies_section(tmp_path, tmp_path, tmp_path) == ""
    assert constraints_section(tmp_path, tmp_path, tmp_path) == ""


def _yard(tmp_path: Path) -> tuple[Path, pd.DataFrame]:
    res = _copy(tmp_path, ("yardsticks.csv",))
    return res, pd.read_csv(res / "yardsticks.csv")


def test_yardstick_sentences_follow_the_csv(tmp_path: Path) -> None:
    res, yard = _yard(tmp_path)
    nl = (yard["controller"] == "nlgpc_adaptive") & yard["noise"].astype(bool)
    lo, hi = yard.loc[nl, "ratio_to_nmpc_local"].min(), yard.loc[nl, "ratio_to_nmpc_local"].max()
    text = yardsticks_section(res, tmp_path, tmp_path)
    assert f"adaptive NLGPC: {lo:.3g}–{hi:.3g} × the IAE of NMPC" in text
    first = yard.index[nl][0]
    model = yard.loc[first, "model"]
    yard.loc[first, ["ratio_to_nmpc_local", "ratio_to_nlgpc_fixed"]] = math.inf
    yard.to_csv(res / "yardsticks.csv", index=False)
    text = yardsticks_section(res, tmp_path, tmp_path)
    line = next(s for s in text.splitlines() if "With noise" in s and "adaptive NLGPC" in s)
    assert f"more than half the seeds unstable on {model} (ratio inf)" in line


def test_yardstick_table_shows_the_spread(tmp_path: Path) -> None:
    res, yard = _yard(tmp_path)
    cols = ["seeds", "ratio_to_nmpc_local", "ratio_to_nmpc_local_q10", "ratio_to_nmpc_local_q90"]
    yard.loc[0, cols] = [20, 1.5, 1.25, 1.75]
    yard.to_csv(res / "yardsticks.csv", index=False)
    assert "| 1.5 (1.25–1.75) |" in yardsticks_section(res, tmp_path, tmp_path)


def test_noise_floor_and_solve_lines_follow_the_csv(tmp_path: Path) -> None:
    """The noise-floor paragraph quotes each noisy model's floor and ratios, the IPOPT
    line the solve and cap counts, from the CSV."""
    from experiments.report.format import fmt

    res, yard = _yard(tmp_path)
    noisy = yard[yard["noise"].astype(bool) & (yard["model"] == "model2")].set_index("controller")
    text = yardsticks_section(res, tmp_path, tmp_path)
    floor = fmt(float(noisy["noise_floor_post"].iloc[0]))
    nl = fmt(float(noisy.loc["nlgpc_adaptive", "ratio_to_noise_floor"]))
    assert f"- model2 with noise: floor {floor};" in text and f"nlgpc_adaptive {nl} ×" in text
    key = yard.set_index(["model", "noise", "controller"])["median_iae_post"]
    ms = [k for k in key.index if k[2].startswith("nmpc_multistart")]
    diff = [key[k] - key[(k[0], k[1], k[2].replace("multistart", "local"))] for k in ms]
    lower, higher = sum(d < 0 for d in diff), sum(d > 0 for d in diff)
    assert f"lower on {lower} of {len(ms)} rows and higher on {higher}" in text
    n = int(yard["solves"].sum())
    assert f"{n} solves over the {int(yard['solves'].notna().sum())} NMPC rows" in text
    yard.loc[yard["solves"].notna(), "solves_capped"] = 0.0
    yard.loc[yard["solves"].notna().idxmax(), "solves_capped"] = 7.0
    yard.to_csv(res / "yardsticks.csv", index=False)
    assert "7 of them stopped at the iteration cap" in yardsticks_section(res, tmp_path, tmp_path)


def test_disturbance_verdicts_are_the_claims_rows_with_their_counterfactual(
    tmp_path: Path,
) -> None:
    """The section's verdicts come from claims.csv only (one verdict per row), beside the
    multiverse's A14 reading of the same row; the study's CSV brings medians, no verdict."""
    from experiments.report.format import fmt

    res = _copy(tmp_path, ("disturbances.csv",))
    text = disturbances_section(res, tmp_path, tmp_path)
    assert "| row |" not in text  # no claims.csv: no verdict table
    assert "| verdict |" not in text  # the study's table has no verdict column
    dist = pd.read_csv(res / "disturbances.csv")
    floor = dist.loc[
        (dist["scenario"] == "load_step") & (dist["model"] == "model2")
        & (dist["controller"] == "nlgpc"), "floor_after"
    ].iloc[0]  # fmt: skip
    pd.DataFrame(
        {
            "claim": ["C5-load-model2", "C1"],
            "statement": ["Beyond the paper: model 2: NLGPC removes it", "x"],
            "verdict": ["partly", "reproduced"],
            "borderline": [True, False],
            "robust": ["A14 root_rule=nearest → reproduced", "robust"],
            "rule": ["fraction", "counted sub-claims"],
            "n": [198, 5],
            "n_pass": [174, 5],
            "median": [0.05, 1.0],
            "reason": ["…", ""],
        }
    ).to_csv(res / "claims.csv", index=False)
    pd.DataFrame(
        {"ledger": ["A14"], "option": ["root_rule=nearest"], "claim": ["C5-load-model2"],
         "verdict": ["reproduced"], "n": [197], "n_pass": [190]}
    ).to_csv(res / "multiverse.csv", index=False)  # fmt: skip
    text = disturbances_section(res, tmp_path, tmp_path)
    line = next(x for x in text.splitlines() if x.startswith("| C5-load-model2 |"))
    assert "partly (borderline)" in line and "reproduced (190/197)" in line
    assert "A14 root_rule=nearest → reproduced" in line and f"| {fmt(floor)} |" in line
    assert floor == pytest.approx(0.054, abs=1e-3)
    assert "| C1 |" not in text


def test_tuning_map_frontier_follows_the_frontier_csv(tmp_path: Path) -> None:
    """The frontier sentence names the lost seeds it takes GPC to reach NLGPC's IAE; when
    no GPC tuning reaches it, the sentence says so instead."""
    res = _copy(tmp_path, FILES)
    text = tuning_map_section(res, tmp_path, tmp_path)
    assert "the smallest unstable fraction at which GPC's median IAE reaches NLGPC's" in text
    fr = pd.read_csv(res / "gpc_tuning_frontier.csv")
    fr["median_iae_post"] = fr["median_iae_post"] + 1000.0  # GPC never reaches NLGPC
    fr.to_csv(res / "gpc_tuning_frontier.csv", index=False)
    text = tuning_map_section(res, tmp_path, tmp_path)
    assert "at no allowed unstable fraction does the best GPC reach NLGPC's median IAE" in text
