"""Each claim's evidence drawn: the ECDF, one figure per claims row, the report's links, and
the committed per-run statistics against claims.csv's own quantiles."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from experiments.app.io import RESULTS
from experiments.claims.rows import quantile
from experiments.report.sections import claim_figures_section, figure_path
from experiments.studies.claim_figures import ecdf, plot_claim


def test_ecdf_is_rank_over_n_with_infinite_runs_counted_in_n():
    x, f, n_inf = ecdf([3.0, 1.0, math.inf, 2.0, math.nan])
    assert x.tolist() == [1.0, 2.0, 3.0]
    assert f.tolist() == [0.25, 0.5, 0.75]  # 4 values (the NaN left out), one infinite
    assert n_inf == 1
    x, f, n_inf = ecdf([])
    assert x.size == 0 and f.size == 0 and n_inf == 0


def _row(**kw):
    base = {
        "claim": "C2e",
        "kind": "claim",
        "verdict": "not reproduced",
        "headline": "depends",
        "n": 4,
        "n_pass": 1,
        "median": 0.05,
        "threshold": "stable and > 0.0887",
        "threshold_value": 0.0887,
        "metric": "post-start-up max |offset|",
    }
    base.update(kw)
    return pd.Series(base)


def _mv():
    return pd.DataFrame(
        [
            ("default", "default", "C2e", "not reproduced", True, False),
            ("A1", "noise_var=1e-4", "C2e", "reproduced", False, True),
            ("X3", "cuts=0.8/0.2", "C2e", "partly", False, True),
        ],
        columns=["ledger", "option", "claim", "verdict", "default", "applied"],
    )


def test_plot_claim_writes_a_small_png_with_and_without_per_run_values(tmp_path):
    values = pd.DataFrame({"claim": "C2e", "value": [0.02, 0.05, 0.09, math.inf]})
    path = tmp_path / "claims" / "C2e.png"
    plot_claim(_row(detectable=0.1), values, _mv(), path, primary={("A1", "noise_var=1e-4")})
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size < 150_000
    summary = tmp_path / "claims" / "C2.png"
    plot_claim(_row(claim="C2", kind="summary"), values.iloc[:0], None, summary, primary=set())
    assert summary.exists()


def test_the_section_links_every_drawn_figure_relative_to_the_report(tmp_path):
    results, figures = tmp_path / "results", tmp_path / "figures"
    results.mkdir()
    pd.DataFrame({"claim": ["C2", "C2e", "C3"]}).to_csv(results / "claims.csv", index=False)
    for c in ("C2", "C2e"):
        p = figure_path(figures, c)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(b"x")
    text = claim_figures_section(results, figures, tmp_path)
    assert "- C2: [C2](figures/claims/C2.png) · [C2e](figures/claims/C2e.png)" in text
    assert "C3" not in text.split("\n- ", 1)[1]  # no figure, no link
    assert claim_figures_section(tmp_path / "none", figures, tmp_path) == ""


def test_committed_per_run_statistics_give_claims_csvs_quantiles():
    """An independent check of the stored evidence: for every row whose per-run values are
    as many as its n, their median and q10/q90 are claims.csv's (the same runs)."""
    per = pd.read_csv(RESULTS / "claims_per_seed.csv")
    claims = pd.read_csv(RESULTS / "claims.csv").set_index("claim")
    checked = 0
    for claim, grp in per.groupby("claim"):
        r = claims.loc[claim]
        if len(grp) != int(r["n"]) or not np.isfinite(float(r["median"])):
            continue
        vals = grp["value"].astype(float).tolist()
        for q, col in ((0.5, "median"), (0.1, "q10"), (0.9, "q90")):
            assert quantile(vals, q) == pytest.approx(float(r[col]), rel=1e-9), (claim, col)
        checked += 1
    assert checked >= 30
