"""Tests of the results writer: a file within the regression tolerance is not rewritten."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from experiments.app.io import ATOL, RESULTS, RTOL, write_csv
from experiments.checks import compare

OLD_NS = 1_000_000_000_000_000_000  # an mtime in 2001: a rewrite cannot keep it


def _table() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "name": ["a", "b", "c", "d"],
            "x": [0.1234567891, -2.718281828, 1e5 / 3, 0.0],
            "y": [np.nan, np.inf, -np.inf, 1.0],
            "n": [1, 2, 3, 4],
        }
    )


def _written(tmp_path: Path) -> tuple[Path, bytes]:
    path = tmp_path / "t.csv"
    write_csv(_table(), path)
    os.utime(path, ns=(OLD_NS, OLD_NS))
    return path, path.read_bytes()


def _untouched(path: Path, before: bytes) -> bool:
    return path.read_bytes() == before and path.stat().st_mtime_ns == OLD_NS


def test_the_tolerance_is_the_regression_checks() -> None:
    assert (RTOL, ATOL) == (compare.RTOL, compare.ATOL)


@pytest.mark.parametrize("rel", [1e-10, 3e-9, 9e-7])
def test_numbers_within_the_tolerance_leave_the_file_untouched(tmp_path: Path, rel: float) -> None:
    path, before = _written(tmp_path)
    df = _table()
    df["x"] = df["x"] * (1 + rel) + 0.5 * ATOL  # every x written differently, still close
    assert df.to_csv(index=False, float_format="%.10g").encode() != before
    assert write_csv(df, path) is False
    assert _untouched(path, before)


@pytest.mark.parametrize(
    "change",
    [
        lambda df: df.assign(x=df["x"] * (1 + 2 * RTOL)),  # beyond the relative part
        lambda df: df.assign(x=df["x"] + 2 * ATOL),  # 0 → 2e-9: beyond the absolute part
        lambda df: df.assign(y=df["y"].fillna(0.0)),  # NaN → a number
        lambda df: df.assign(y=df["y"].replace(np.inf, 1e300)),  # inf → finite
        lambda df: df.assign(name=["a", "b", "c", "e"]),  # a label
        lambda df: df.rename(columns={"n": "m"}),  # a header
        lambda df: df.iloc[:3],  # a row fewer
        lambda df: df.assign(n=[1, 2, 3, 4.5]),
    ],
)
def test_any_change_beyond_the_tolerance_rewrites(tmp_path: Path, change) -> None:
    path, _ = _written(tmp_path)
    df = change(_table())
    assert write_csv(df, path) is True
    assert path.read_bytes() == df.to_csv(index=False, float_format="%.10g").encode()
    assert path.stat().st_mtime_ns != OLD_NS


def test_an_unreadable_file_is_rewritten(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    path.write_bytes(b"\xff\xfe garbage\n")
    assert write_csv(_table(), path) is True
    assert pd.read_csv(path).shape == (4, 4)


@pytest.mark.parametrize(
    "rel",
    ["constraints.csv", "sweeps/c6_cstr.csv", "sweeps/c7_plants.csv", "trajectories/fig3.csv"],
)
def test_committed_files_survive_tenth_digit_noise(tmp_path: Path, rel: str) -> None:
    """The four files another CPU rewrote (issue 18): noise of 1e-10 leaves them as they are."""
    path = tmp_path / Path(rel).name
    shutil.copyfile(RESULTS / rel, path)
    os.utime(path, ns=(OLD_NS, OLD_NS))
    before = path.read_bytes()
    df = pd.read_csv(path)
    rng = np.random.default_rng(0)
    for c in df.select_dtypes("float").columns:
        df[c] = df[c] * (1 + 1e-10 * rng.standard_normal(len(df)))
    assert df.to_csv(index=False, float_format="%.10g").encode() != before
    assert write_csv(df, path) is False
    assert _untouched(path, before)
