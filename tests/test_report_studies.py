"""The report's sections beyond the paper are computed from results/ (a changed fact shows)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd

from experiments.io import RESULTS
from experiments.report import constraints_section, studies_section

FILES = ("gpc_best_vs_nlgpc.csv", "yardsticks.csv", "disturbances.csv", "gpc_tuning_map.csv")


def _copy(tmp: Path, names: tuple[str, ...]) -> Path:
    res = tmp / "results"
    res.mkdir()
    for n in names:
        shutil.copy(RESULTS / n, res / n)
    return res


def test_studies_section_follows_the_csvs(tmp_path: Path) -> None:
    res = _copy(tmp_path, FILES)
    before = studies_section(res, tmp_path, tmp_path)
    assert "## Studies beyond the paper" in before
    tmap = pd.read_csv(res / "gpc_tuning_map.csv")
    n_stable = int((tmap[tmap["model"] == "model2"]["unstable_frac"] == 0).sum())
    assert f"model2: {n_stable} of" in before
    tmap.loc[tmap["model"] == "model2", "unstable_frac"] = 0.0  # every tuning stable now
    tmap.to_csv(res / "gpc_tuning_map.csv", index=False)
    dist = pd.read_csv(res / "disturbances.csv")
    dist.loc[0, "verdict"] = "flipped"
    dist.to_csv(res / "disturbances.csv", index=False)
    after = studies_section(res, tmp_path, tmp_path)
    n_all = int((tmap["model"] == "model2").sum())
    assert f"model2: {n_all} of {n_all}" in after and "flipped" in after


def test_studies_and_constraints_sections_vanish_without_their_files(tmp_path: Path) -> None:
    assert studies_section(tmp_path, tmp_path, tmp_path) == ""
    assert constraints_section(tmp_path, tmp_path, tmp_path) == ""


def test_constraints_section_follows_its_csv(tmp_path: Path) -> None:
    res = _copy(tmp_path, ("constraints.csv",))
    df = pd.read_csv(res / "constraints.csv")
    assert f"{len(df)} runs" in constraints_section(res, tmp_path, tmp_path)
    df.iloc[:2].to_csv(res / "constraints.csv", index=False)
    assert "2 runs" in constraints_section(res, tmp_path, tmp_path)
