"""REPORT.md: built from a results folder, its figures exist, its tables equal the CSVs.

The ledger test composes the config and checks every key named in
``experiments.paper.ledger`` exists and has the ledger's default, so the ledger cannot
drift from ``configs/``.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pandas as pd
import pytest
from jinja2 import UndefinedError
from omegaconf import DictConfig, ListConfig, OmegaConf

from experiments.app.compose import compose_config
from experiments.app.io import write_csv, write_text
from experiments.paper.ledger import LEDGER
from experiments.paper.registry import COMPARISONS, EXPERIMENTS
from experiments.report import build as report
from experiments.report.figures import METRIC_COLUMNS, band_paragraph
from experiments.report.format import TEMPLATES, fmt, render
from experiments.report.ledger import ledger_table
from experiments.report.sections import CLAIM_COLUMNS, HEADER


def table_rows(table: str) -> list[list[str]]:
    """The body cells of a table written by ``markdown_table``, read back."""
    rows = []
    for line in table.splitlines()[2:]:
        cells = [c.strip() for c in line.strip()[1:-1].split(" | ")]
        rows.append([c.replace("\\|", "|") for c in cells])
    return rows


IDS = [f"A{i}" for i in range(1, 20)]
_MISSING = object()


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """A results folder of every paper run and the order selection, and the figures.

    Copied from the committed ones (``make test``'s regression re-runs them and fails
    unless the code gives them again; the figures are drawn from them by
    tests/experiments/test_figures.py), not run a second time here.
    """
    from experiments.app.io import FIGURES, RESULTS

    root = tmp_path_factory.mktemp("repo")
    res = root / "results"
    res.mkdir()
    for name in ("metrics.csv", "gpc_order_selection.csv"):
        shutil.copy(RESULTS / name, res / name)
    for name in ("trajectories", "configs"):
        shutil.copytree(RESULTS / name, res / name)
    shutil.copytree(FIGURES, root / "figures")
    return res


def _copy(results: Path, tmp_path: Path) -> tuple[Path, Path]:
    """A private copy of the results folder (and the figures beside it)."""
    root = tmp_path / "repo"
    shutil.copytree(results, root / "results")
    shutil.copytree(results.parent / "figures", root / "figures")
    return root / "results", root / "figures"


def _build(res: Path, figs: Path) -> str:
    return report.build_report(res, figs, res.parent / "REPORT.md")


@pytest.mark.slow
def test_report_builds_and_every_figure_it_links_exists(results, tmp_path):
    res, figs = _copy(results, tmp_path)
    path = report.write_report(res, figs, res.parent / "REPORT.md")
    text = path.read_text(encoding="utf-8")
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    links = re.findall(r"\[PDF\]\(([^)]+)\)", text)
    n_figures = len(EXPERIMENTS) + len(COMPARISONS)  # one per run, one per compared model
    assert len(images) == n_figures and len(links) == n_figures
    for rel in images + links:
        assert not Path(rel).is_absolute()
        assert (path.parent / rel).is_file(), rel
    assert "figures/fig3_nlgpc_model2.png" in images
    assert "figures/compare_model2.png" in images
    assert "Claims not evaluated (run `make figures`)" in text  # no claims.csv here
    metrics = pd.read_csv(res / "metrics.csv")
    for _, row in metrics[metrics["unstable"] == 1].iterrows():
        assert f"The run stopped at t = {row['unstable_at']} of 200: {row['reason']}" in text


@pytest.mark.slow
def test_report_is_deterministic_and_has_no_timestamp(results, tmp_path):
    res, figs = _copy(results, tmp_path)
    a, b = _build(res, figs), _build(res, figs)
    assert a == b
    assert not re.search(r"\b20\d\d-\d\d-\d\d\b|\d\d:\d\d:\d\d", a)


@pytest.mark.slow
def test_one_metrics_row_per_figure_equals_metrics_csv(results, tmp_path):
    res, figs = _copy(results, tmp_path)
    text = _build(res, figs)
    metrics = pd.read_csv(res / "metrics.csv")
    header = "| " + " | ".join(METRIC_COLUMNS) + " |"
    tables = [block for block in text.split("\n\n") if block.startswith(header)]
    assert len(tables) == len(metrics)
    for table, (_, row) in zip(tables, metrics.iterrows(), strict=True):
        assert table_rows(table) == [[fmt(row[c]) for c in METRIC_COLUMNS]]


@pytest.mark.slow
def test_claims_table_rows_equal_claims_csv(results, tmp_path):
    res, figs = _copy(results, tmp_path)
    claims = pd.DataFrame(
        {
            "claim": ["C1", "C2"],
            "statement": ["NLGPC and GPC similar on model 1", "GPC fails | offset on model 2"],
            "metric": ["iae_ratio", "max_abs_offset"],
            "median": [1.1, 0.25],
            "q10": [0.9, 0.1],
            "q90": [1.3, float("inf")],
            "n": [20, 20],
            "n_pass": [20, 19],
            "ci_low": [0.8389, 0.7639],
            "ci_high": [1.0, 0.9911],
            "deterministic": [False, False],
            "borderline": [False, True],
            "threshold": [1.5, 0.05],
            "threshold_value": [1.5, 0.05],
            "detectable": [1.7, 0.06],
            "rule": ["fraction", "fraction"],
            "counted": [True, True],
            "kind": ["claim", "claim"],
            "verdict": ["reproduced", "partly"],
            "robust": ["robust", "A1 noise_var=1e-4 → partly"],
            "reason": ["", "3 of 20 runs unstable"],
        }
    )
    write_csv(claims, res / "claims.csv")
    text = _build(res, figs)
    assert "Claims not evaluated" not in text
    stored = pd.read_csv(res / "claims.csv")
    block = next(b for b in text.split("\n\n") if b.startswith("| claim | kind | statement |"))
    expected = [[fmt(r[c]) for c in CLAIM_COLUMNS] for _, r in stored.iterrows()]
    assert table_rows(block) == expected


@pytest.mark.slow
def test_sweeps_listed_and_gpc_lambda_summarised(results, tmp_path):
    res, figs = _copy(results, tmp_path)
    sweep = pd.DataFrame(
        {
            "plant": ["model2"] * 4,
            "lam": [1e-4, 1e-4, 1.0, 1.0],
            "seed": [0, 1, 0, 1],
            "iae": [float("inf"), 50.0, 30.0, 32.0],
            "unstable": [1, 0, 0, 0],
        }
    )
    write_csv(sweep, res / "sweeps" / "gpc_lambda.csv")
    write_csv(sweep.head(3), res / "sweeps" / "other.csv")
    write_csv(pd.DataFrame({"what": ["paper runs"], "seconds": [2.5]}), res / "timing.csv")
    text = _build(res, figs)
    assert "| `sweeps/gpc_lambda.csv` | 4 |" in text
    assert "| `sweeps/other.csv` | 3 |" in text
    assert "| plant | lam | runs | iae (median) | unstable (fraction) |" in text
    assert "| model2 | 0.0001 | 2 | inf | 0.5 |" in text
    assert "## Measured times" in text and "| paper runs | 2.5 |" in text


@pytest.mark.slow
def test_order_selection_lists_one_selected_row_per_plant(results, tmp_path):
    res, figs = _copy(results, tmp_path)
    text = _build(res, figs)
    table = pd.read_csv(res / "gpc_order_selection.csv")
    section = text.split("## GPC order selection")[1].split("\n## ")[0]
    selected = next(b for b in section.split("\n\n") if b.startswith("| plant | nA | nB |"))
    rows = table_rows(selected)
    assert [r[0] for r in rows] == sorted(table["plant"].unique())
    for r in rows:
        sel = table[(table["plant"] == r[0]) & table["selected"]]
        assert len(sel) == 1 and [r[1], r[2]] == [str(sel["nA"].iloc[0]), str(sel["nB"].iloc[0])]


# ------------------------------------------------------------------ the ambiguity ledger


def test_ledger_has_a1_to_a19_exactly_once():
    assert [a.id for a in LEDGER] == IDS
    table = ledger_table()
    for i in IDS:
        assert sum(line.startswith(f"| {i} |") for line in table.splitlines()) == 1
    for a in LEDGER:
        assert a.paper and a.default and a.options and a.why and a.settings


def _plain(v):
    return OmegaConf.to_container(v, resolve=True) if isinstance(v, DictConfig | ListConfig) else v


@pytest.mark.parametrize(
    "setting",
    [s for a in LEDGER for s in a.settings],
    ids=[f"{a.id}:{s.key}" for a in LEDGER for s in a.settings],
)
def test_ledger_key_exists_with_its_default(setting):
    cfg = compose_config(list(setting.overrides))
    value = OmegaConf.select(cfg, setting.key, default=_MISSING)
    assert value is not _MISSING, f"{setting.key} is not a key of the composed config"
    assert _plain(value) == setting.default, (
        f"{setting.key}: config has {_plain(value)!r}, ledger says {setting.default!r}"
    )


def test_ledger_keys_are_set_by_the_paper_experiments_too():
    """The paper's runs do not override a ledger default (they run the ledger's reading)."""
    for name in ("fig3", "fig7", "fig8"):
        cfg = compose_config([f"experiment={name}"])
        kind = cfg.plant.kind
        for a in LEDGER:
            for s in a.settings:
                needs_cstr = "plant=cstr" in s.overrides
                if s.key.startswith("plant.") and needs_cstr != (kind == "cstr"):
                    continue
                if s.key.startswith("plant.") and s.overrides and not needs_cstr:
                    continue  # a plant file's own value (model1's A, model4's lag)
                if "controller=gpc" in s.overrides and cfg.controller.kind != "gpc":
                    continue  # a key of GPC's schema only
                assert _plain(OmegaConf.select(cfg, s.key)) == s.default, (name, s.key)


# ------------------------------------------------------------------ facts, not typed text


@pytest.fixture(scope="module")
def small_claims() -> pd.DataFrame:
    """A claims table of C2 and C4 over two seeds (the real evaluation, small)."""
    from experiments.claims import evaluate_claims

    return evaluate_claims(seeds=range(2), workers=2, claims=("C2", "C4")).table


def _set(claims: pd.DataFrame, claim: str, **values) -> None:
    i = claims.index[claims["claim"] == claim][0]
    for k, v in values.items():
        claims.loc[i, k] = v


def _glance(text: str) -> list[list[str]]:
    block = next(b for b in text.split("\n\n") if b.startswith("| claim | paper says |"))
    return table_rows(block)


@pytest.mark.slow
def test_verdict_table_opens_the_report_and_follows_claims_csv(results, small_claims, tmp_path):
    res, figs = _copy(results, tmp_path)
    claims = small_claims.copy()
    claims["borderline"] = False  # two seeds make every row borderline: not what is tested here
    for c in ("C2a", "C2b", "C2c", "C2d"):
        _set(claims, c, n_pass=2, verdict="reproduced")
    _set(claims, "C2e", n_pass=0, verdict="not reproduced")
    _set(claims, "C2", verdict="partly")
    write_csv(claims, res / "claims.csv")
    text = _build(res, figs)
    assert text.index("## Verdicts at a glance") < text.index("## The runs at a glance")
    rows = _glance(text)
    top = claims[claims["kind"] == "summary"]
    assert [r[0] for r in rows] == top["claim"].tolist()
    # the headline falls back to the verdict for a claims.csv without the headline columns
    assert [r[3] for r in rows] == top["verdict"].tolist()
    assert [r[4] for r in rows] == top["verdict"].tolist()
    assert len(rows) <= 10 and all(len(c) <= 120 for r in rows for c in r)  # one screen
    before = next(r for r in rows if r[0] == "C2")
    assert before[2:] == [
        "4 of 5 testable reproduced; C2e not reproduced (0/2)",
        "partly",
        "partly",
        before[5],  # the robustness label: claims.csv's, here the evaluation's "unlabelled"
        "C2e: 0/2 pass",
    ]
    # change a fact in the copy: C2e now passes in both seeds
    _set(claims, "C2e", n_pass=2, verdict="reproduced")
    _set(claims, "C2", verdict="reproduced")
    write_csv(claims, res / "claims.csv")
    after = next(r for r in _glance(_build(res, figs)) if r[0] == "C2")
    assert after[2:] == [
        "all 5 testable counted sub-claims reproduced",
        "reproduced",
        "reproduced",
        after[5],
        "C2a: 2/2 pass",
    ]
    # a headline that depends on the text's split is shown beside the default's verdict
    claims["headline"] = claims["verdict"]
    claims["headline_reason"] = ""
    _set(claims, "C2", headline="depends", headline_reason="the primary readings disagree: x.")
    write_csv(claims, res / "claims.csv")
    text = _build(res, figs)
    split = next(r for r in _glance(text) if r[0] == "C2")
    assert split[3:5] == ["depends", "reproduced"]
    assert "- C2 depends: the primary readings disagree: x." in text
    # a borderline summary says what it rests on, beside its verdict
    _set(claims, "C2", borderline=True, reason="…; n = runs. The verdict rests on borderline C2e.")
    write_csv(claims, res / "claims.csv")
    again = next(r for r in _glance(_build(res, figs)) if r[0] == "C2")
    assert again[4] == "reproduced (borderline: rests on C2e)"


@pytest.mark.slow
def test_a_figure_note_follows_the_metrics(results, tmp_path):
    res, figs = _copy(results, tmp_path)
    metrics = pd.read_csv(res / "metrics.csv")
    i = metrics.index[metrics["name"] == "fig3"][0]
    old = int(metrics.loc[i, "x_clips"])
    assert f"x clipped into the admissible range {old} times" in _build(res, figs)
    metrics.loc[i, "x_clips"] = old + 17
    write_csv(metrics, res / "metrics.csv")
    text = _build(res, figs)
    assert f"x clipped into the admissible range {old + 17} times" in text


@pytest.mark.slow
def test_the_tuning_table_reads_the_stored_config(results, tmp_path):
    res, figs = _copy(results, tmp_path)
    path = res / "configs" / "fig3.yaml"
    cfg = OmegaConf.load(path)
    cfg.controller.lam = 0.125
    write_text(OmegaConf.to_yaml(cfg), path)
    text = _build(res, figs)
    assert "| fig3 | model2 | nlgpc | 2 | 3 | 1 | 0.125 |" in text


def test_the_fixed_text_types_no_number():
    """Digits in the report's fixed prose are only ids (C2, A17, method §13) or the year."""
    fixed = HEADER
    stripped = re.sub(r"\b[ACF]\d+|§\d+|1996", "", fixed)
    assert not re.search(r"\d", stripped), stripped


def test_band_paragraph_links_the_companion_and_states_the_seeds(tmp_path):
    import numpy as np

    res, figs = tmp_path / "results", tmp_path / "figures"
    assert band_paragraph("fig3", "fig3_nlgpc_model2", res, figs, tmp_path) == []
    t = np.arange(100)
    running = np.where(t < 30, 200, 196)
    q = pd.DataFrame(
        {"t": t, "w": 1.0, "n_running": running, "y_q10": 0.9, "y_q50": 1.0, "y_q90": 1.2}
    )
    write_csv(q, res / "bands" / "fig3.csv")
    assert band_paragraph("fig3", "fig3_nlgpc_model2", res, figs, tmp_path) == []  # no png
    figs.mkdir()
    (figs / "fig3_nlgpc_model2_bands.png").write_bytes(b"")
    (text, blank) = band_paragraph("fig3", "fig3_nlgpc_model2", res, figs, tmp_path)
    assert blank == ""
    assert text.startswith("**Over 200 seeds** ([figure](figures/fig3_nlgpc_model2_bands.png)")
    assert "4 of 200 seeds left the plant's envelope (the first by t = 30)" in text
    assert "median width in the output is 0.3." in text
    write_csv(q.assign(n_running=np.where(t < 10, 200, 1)), res / "bands" / "fig3.csv")
    (text, _) = band_paragraph("fig3", "fig3_nlgpc_model2", res, figs, tmp_path)
    assert text.endswith("After sample 20 fewer than two seeds are still running.")
    write_csv(q.assign(y_q10=1.0, y_q90=1.0), res / "bands" / "fig3.csv")
    (text, _) = band_paragraph("fig3", "fig3_nlgpc_model2", res, figs, tmp_path)
    assert text.endswith("Every seed gives the same run (the run has no noise).")


def test_every_template_is_rendered_by_a_section_and_a_missing_name_is_an_error() -> None:
    """The templates (``experiments/report/templates``) are the report's text: each is
    named by the module that fills it, none lies unused, and a name the module forgot to
    pass raises instead of printing nothing (``StrictUndefined``)."""
    code = "".join(p.read_text(encoding="utf-8") for p in TEMPLATES.parent.glob("*.py"))
    templates = sorted(p.name for p in TEMPLATES.glob("*.j2"))
    assert len(templates) >= 15
    assert [t for t in templates if f'"{t}"' not in code] == []
    with pytest.raises(UndefinedError):
        render("timing.md.j2")
    assert render("comparison.md.j2", figures=[]) == ""
