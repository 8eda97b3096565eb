"""Tests of the steady-state offset window, the settling band and the run status (method §13)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from experiments.app.build import run_config
from experiments.app.compose import compose_config
from nlgpc.loop import Result
from nlgpc.metrics import (
    NO_STEADY_WINDOW,
    SETTLE_ALLOWANCE,
    OffsetWindow,
    compute_metrics,
    noise_std,
    run_status,
    settling_band,
)
from nlgpc.noise import OFFSET_FLOOR, offset_noise_threshold, offset_threshold


def _result(w: np.ndarray, y: np.ndarray, *, N2: int = 3, d: int = 0, preview: bool = True):
    n = w.size
    return Result(
        t=np.arange(n),
        w=w,
        y=y,
        u=np.zeros(n),
        x=np.zeros(n),
        yhat=np.zeros((n, N2 - 1)),
        theta=np.zeros((n, 1)),
        param_names=["a1"],
        horizon=(2, N2),
        samples=n,
        d=d,
        preview=preview,
    )


W = np.r_[np.ones(50), np.zeros(50), np.ones(50), np.zeros(50)]


@pytest.mark.parametrize(
    ("N2", "preview", "spans"),
    [
        (3, True, [(38, 48), (88, 98), (138, 148), (190, 200)]),
        (20, True, [(21, 31), (71, 81), (121, 131), (190, 200)]),
        (3, False, [(40, 50), (90, 100), (140, 150), (190, 200)]),
        (40, False, [(40, 50), (90, 100), (140, 150), (190, 200)]),
        # N2 = 40 with preview: the window would open 1 sample after the change
        (40, True, [None, None, None, (190, 200)]),
        (49, True, [None, None, None, (190, 200)]),
    ],
)
def test_window_never_opens_in_the_transient(N2, preview, spans) -> None:
    win = OffsetWindow.for_loop(N2, 0, preview)
    got = [win.span(s, e, 200) for s, e in [(0, 50), (50, 100), (100, 150), (150, 200)]]
    assert got == spans
    for (s, _), span in zip([(0, 50), (50, 100), (100, 150), (150, 200)], got, strict=True):
        if span is not None:
            assert span[0] >= s + 1 + SETTLE_ALLOWANCE


def test_transient_is_never_reported_as_an_offset() -> None:
    # a slow first-order response, e = 0.9^k after each change, exact tracking in the end
    e = np.zeros(W.size)
    for c in (0, 50, 100, 150):
        e[c : c + 50] = 0.9 ** np.arange(50)
    res = _result(W, W - e, N2=40)
    m = compute_metrics(res)
    # only the last segment is measured, and its window is late in the decay
    assert m["offset_segments"] == 1.0
    assert m["max_abs_offset"] == pytest.approx(np.mean(0.9 ** np.arange(40, 50)), rel=1e-12)
    assert NO_STEADY_WINDOW in m["offset_note"] and "3 of 4" in m["offset_note"]
    # when no segment has a steady window at all: NaN with its reason, never a number
    res = _result(W[:150], W[:150] - e[:150], N2=40)
    res.samples = 200  # a schedule longer than the part that ran to the end of segment 3
    m = compute_metrics(res)
    assert math.isnan(m["max_abs_offset"]) and m["offset_segments"] == 0.0
    assert run_status(m, offset_threshold=0.1, adaptive=False) == "unsettled"


def test_noise_std_is_the_pooled_within_window_spread() -> None:
    rng = np.random.default_rng(3)
    e = 0.2 * rng.standard_normal(W.size) + 0.05  # a constant offset does not count
    win = OffsetWindow.for_loop(3, 0, True)
    s = noise_std(e, W, W.size, win)
    windows = [e[a:b] for a, b in [(38, 48), (88, 98), (138, 148), (190, 200)]]
    pooled = math.sqrt(sum(((x - x.mean()) ** 2).sum() for x in windows) / 36)
    assert s == pytest.approx(pooled, rel=1e-12)
    assert settling_band(1.0, s) == max(0.05, 4 * s)


def test_settling_is_finite_at_noise_larger_than_the_5_percent_band() -> None:
    rng = np.random.default_rng(0)
    k = np.arange(50)
    y = W.copy()
    for c, lvl, prev in ((50, 0.0, 1.0), (100, 1.0, 0.0), (150, 0.0, 1.0)):
        y[c : c + 50] = lvl + (prev - lvl) * 0.5 ** (k + 1)  # settled to 5 % after 4 samples
    noisy = y + 0.05 * rng.standard_normal(W.size)  # σ = 5 % of the step
    m = compute_metrics(_result(W, noisy))
    assert math.isfinite(m["max_settling"])
    assert m["max_settling"] <= 8  # the band is 4σ = 0.2: reached in a few samples
    # noise-free: the 5 % band itself (0.5^(k+1) <= 0.05 from k = 4 on)
    m = compute_metrics(_result(W, y))
    assert m["max_settling"] == 4.0


def test_run_status_words() -> None:
    base = {"unstable": 0.0, "max_abs_offset": 0.01, "updates": 10.0, "rejected_updates": 0.0}
    assert run_status(base, offset_threshold=0.05, adaptive=True) == "ok"
    assert run_status({**base, "max_abs_offset": 0.06}, offset_threshold=0.05, adaptive=True) == (
        "offset"
    )
    assert run_status({**base, "updates": 0.0}, offset_threshold=0.05, adaptive=True) == "frozen"
    assert run_status({**base, "updates": 0.0}, offset_threshold=0.05, adaptive=False) == "ok"
    assert run_status({**base, "unstable": 1.0}, offset_threshold=0.05, adaptive=True) == (
        "unstable"
    )
    assert (
        run_status({**base, "rejected_updates": 2.0}, offset_threshold=0.05, adaptive=True)
        == "estimator"
    )


def test_saturated_status_and_the_locked_rule() -> None:
    from nlgpc.metrics import locked_at_bound

    base = {"unstable": 0.0, "max_abs_offset": 25.0, "updates": 4.0, "rejected_updates": 0.0}
    locked = {**base, "locked": 1.0}
    assert run_status(locked, offset_threshold=0.05, adaptive=True) == "saturated"
    assert run_status({**locked, "updates": 0.0}, offset_threshold=0.05, adaptive=True) == (
        "frozen"  # never learnt is said first
    )
    assert run_status({**base, "locked": 0.0}, offset_threshold=0.05, adaptive=True) == "offset"
    w = np.repeat([1.0, 0.0, 1.0, 0.0], 50)
    u = np.full(200, 100.0)
    assert locked_at_bound(u, (-100.0, 100.0), w)
    u[120] = 99.0  # one move inside the last two segments: not locked
    assert not locked_at_bound(u, (-100.0, 100.0), w)
    u = np.full(200, 100.0)
    u[:100] = 5.0  # on the bound for the last two segments only: still locked
    assert locked_at_bound(u, (-100.0, 100.0), w)
    u[100] = 5.0  # it moved at the start of the next-to-last segment
    assert not locked_at_bound(u, (-100.0, 100.0), w)
    assert not locked_at_bound(np.full(150, 100.0), (-100.0, 100.0), w)  # stopped early
    assert locked_at_bound(np.full(200, -100.0), (-100.0, 100.0), np.zeros(200))  # one segment
    # the CSTR's Fi resting on its bound for part of a segment is not a lock-up
    fi = np.full(200, 12000.0)
    fi[150:170] = 10000.0
    assert not locked_at_bound(fi, (10000.0, 50000.0), w)


@pytest.mark.slow
def test_the_model1_lockups_are_saturated() -> None:
    """NLGPC on model 1, seed 6: u on +100 from t = 2, y ≈ 25: status saturated, not offset."""
    _, row = run_config(compose_config(["experiment=fig1", "seed=6"]))
    assert row["locked"] == 1.0 and row["status"] == "saturated"
    _, ok = run_config(compose_config(["experiment=fig1", "seed=0"]))
    assert ok["locked"] == 0.0 and ok["status"] != "saturated"


def test_offset_threshold_floor_and_unstable_fallback() -> None:
    A = [1.0, -0.5]
    assert offset_threshold(A, 1e-3, span=1.0) == offset_noise_threshold(A, 1e-3)
    assert offset_threshold(A, 0.0, span=10.0) == OFFSET_FLOOR * 10.0
    # unstable A: the white-noise bound 3 σ / √10
    assert offset_threshold([1.0, -1.5], 1e-2, span=0.0) == pytest.approx(3 * math.sqrt(1e-3))


# --- the user's report: model 1, NLGPC, long horizons with preview ----------------------------


@pytest.mark.slow
@pytest.mark.parametrize("N2", [3, 10, 20, 40, 49])
def test_long_horizon_offset_is_steady_state_or_nan(N2: int) -> None:
    """N2 = 40, 49 with preview used to report 0.63 and 0.99 for a loop that tracks."""
    rows = {}
    for preview in (True, False):
        cfg = compose_config(
            ["plant=model1", f"controller.N2={N2}", f"controller.preview={preview}"]
        )
        _, rows[preview] = run_config(cfg)
    tau = rows[True]["offset_threshold"]
    off = rows[False]["max_abs_offset"]
    assert off < tau and rows[False]["status"] == "ok"  # preview off: always measured
    on = rows[True]["max_abs_offset"]
    if 1 + SETTLE_ALLOWANCE + 10 + (N2 - 1) > 50:  # no steady window in a 50-sample segment
        assert rows[True]["offset_segments"] == 1.0  # the last segment only
        assert NO_STEADY_WINDOW in rows[True]["offset_note"]
    else:
        assert rows[True]["offset_segments"] == 4.0
    assert on < tau  # whatever was measured is a steady state, within the noise


def test_nlgpc_exports_run_status_and_nmpc() -> None:
    import nlgpc
    from nlgpc import metrics
    from nlgpc.controllers import nmpc

    assert nlgpc.run_status is metrics.run_status and nlgpc.NMPC is nmpc.NMPC
    assert nlgpc.STATUSES is metrics.STATUSES
    assert {"run_status", "NMPC", "STATUSES"} <= set(nlgpc.__all__)


def test_compute_metrics_carries_the_status() -> None:
    y = W - 0.2 * W  # a constant 20 % offset on the upper level, none on the lower
    m = compute_metrics(_result(W, y), offset_threshold=0.1)
    assert m["status"] == "offset" and m["offset_threshold"] == 0.1
    assert m["status"] == run_status(m, offset_threshold=0.1, adaptive=False)
    assert compute_metrics(_result(W, y), offset_threshold=0.3)["status"] == "ok"
    # without a threshold: the noise-free run is judged by the 1 % floor of the span
    m = compute_metrics(_result(W, y))
    assert m["offset_threshold"] == pytest.approx(OFFSET_FLOOR * 1.0) and m["status"] == "offset"
    assert compute_metrics(_result(W, W.copy()))["status"] == "ok"
    # adaptive (a dead-zone record) but never updated: frozen, said before the offset
    res = _result(W, y)
    res.dead_zone = np.zeros(W.size, dtype=bool)
    assert compute_metrics(res, offset_threshold=0.3)["status"] == "frozen"
    assert compute_metrics(res, offset_threshold=0.3, adaptive=False)["status"] == "ok"


def test_measured_offset_threshold_uses_the_measured_noise() -> None:
    from nlgpc.metrics import measured_offset_threshold
    from nlgpc.noise import NOISE_K

    assert measured_offset_threshold(W, 0.0) == OFFSET_FLOOR
    assert measured_offset_threshold(W, 0.1) == pytest.approx(NOISE_K * 0.1 / math.sqrt(10))
    assert measured_offset_threshold(np.full(5, 40.0), 0.0) == pytest.approx(OFFSET_FLOOR * 40)


@pytest.mark.parametrize("overrides", [["experiment=fig3"], ["plant=model2", "controller=gpc"]])
def test_the_experiments_status_is_compute_metrics_status(overrides) -> None:
    from experiments.app.build import build

    cfg = compose_config([*overrides, "samples=120"])
    exp = build(cfg)
    res, row = run_config(cfg)
    m = compute_metrics(
        res, offset_threshold=exp.offset_threshold, adaptive=exp.estimator is not None
    )
    assert row["status"] == m["status"] and row["offset_threshold"] == exp.offset_threshold
    assert list(row)[-3:] == ["offset_threshold", "status", "reason"]  # the CSV's column order
