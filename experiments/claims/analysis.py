"""The analysis's own choices (method §11.1, X1–X4): how the stored per-seed metrics are judged.

The runs of the claims do not depend on these choices; the verdicts do. An
:class:`Analysis` names one option of each:

- ``threshold`` (X1): the offset threshold τ, ``open_loop`` (3 standard errors of a
  window mean of the plant's open-loop noise ξ/A,
  :func:`experiments.app.build.run_offset_threshold`)
  or ``closed_loop`` (measured on a loop where no offset is expected:
  :func:`closed_loop_scale`);
- ``window`` (X2): the length of the offset window (10 samples, or 5, 20): each
  run's record keeps its segment offsets for every length of :data:`WINDOWS`
  (:func:`experiments.claims.records.segment_table`);
- ``cuts`` (X3): the fraction rule's cut-offs (:class:`~experiments.claims.verdict.Cuts`);
- ``floor`` (X4): after a disturbance, a segment's offset judged by how far it
  exceeds the smallest offset any input in the bounds can reach (``floor``) or
  against ``zero``.

:data:`DEFAULT` is the analysis of ``claims.csv``; the multiverse re-judges the
default reading's runs with each alternative of :data:`ANALYSIS_OPTIONS`, one at
a time. Both controllers are judged with the same τ and the same window.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from nlgpc.metrics import OFFSET_WINDOW
from nlgpc.noise import NOISE_K, OFFSET_FLOOR

from .verdict import DEFAULT_CUTS, Cuts

OPEN_LOOP, CLOSED_LOOP = "open_loop", "closed_loop"
THRESHOLDS = (OPEN_LOOP, CLOSED_LOOP)
WINDOWS = (OFFSET_WINDOW, 5, 20)  # X2: the default length first
FLOOR, ZERO = "floor", "zero"
REFERENCES = (FLOOR, ZERO)
CLOSED_LOOP_QUANTILE = 0.99  # X1 closed_loop: a 1 % false-positive rate per seed


@dataclass(frozen=True)
class Analysis:
    """One option of each analysis choice (method §11.1); the default is ``Analysis()``."""

    threshold: str = OPEN_LOOP
    window: int = OFFSET_WINDOW
    cuts: Cuts = field(default_factory=lambda: DEFAULT_CUTS)
    floor: str = FLOOR

    def __post_init__(self) -> None:
        if self.threshold not in THRESHOLDS:
            raise ValueError(
                f"threshold: must be one of {list(THRESHOLDS)}, got {self.threshold!r}"
            )
        if self.window not in WINDOWS:
            raise ValueError(f"window: must be one of {list(WINDOWS)}, got {self.window!r}")
        if self.floor not in REFERENCES:
            raise ValueError(f"floor: must be one of {list(REFERENCES)}, got {self.floor!r}")

    def with_(self, **changes: object) -> Analysis:
        """This analysis with some choices changed."""
        return replace(self, **changes)  # type: ignore[arg-type]


DEFAULT = Analysis()


@dataclass(frozen=True)
class AnalysisSwitch:
    """One alternative option of one analysis choice, as the multiverse runs it.

    Attributes
    ----------
    ledger, option
        The choice's id (X1 … X4) and the option's short name.
    analysis
        The analysis with that option (every other choice at its default).
    reason
        What the option is and why it is the alternative.
    """

    ledger: str
    option: str
    analysis: Analysis
    reason: str

    @property
    def label(self) -> str:
        """``X1 threshold=closed_loop``."""
        return f"{self.ledger} {self.option}"


ANALYSIS_SWITCHES: tuple[AnalysisSwitch, ...] = (
    AnalysisSwitch(
        "X1",
        "threshold=closed_loop",
        DEFAULT.with_(threshold=CLOSED_LOOP),
        "The closed-loop noise in a window mean, measured where no offset is expected "
        "(adaptive GPC at Table 1 on the linear model 1, its 99th percentile over the seeds), "
        "instead of the open-loop ξ/A.",
    ),
    AnalysisSwitch(
        "X2",
        "window=5",
        DEFAULT.with_(window=5),
        "A 5-sample offset window (the last 5 samples of the default's 10): later, noisier.",
    ),
    AnalysisSwitch(
        "X2",
        "window=20",
        DEFAULT.with_(window=20),
        "A 20-sample offset window (the default's 10 and the 10 before): less noise, closer "
        "to the change; A2's short segments are then unmeasured.",
    ),
    AnalysisSwitch(
        "X3",
        "cuts=0.8/0.2",
        DEFAULT.with_(cuts=Cuts(0.8, 0.2)),
        "Looser cut-offs of the fraction rule.",
    ),
    AnalysisSwitch(
        "X3",
        "cuts=0.95/0.05",
        DEFAULT.with_(cuts=Cuts(0.95, 0.05)),
        "Stricter cut-offs of the fraction rule.",
    ),
    AnalysisSwitch(
        "X4",
        "floor=zero",
        DEFAULT.with_(floor=ZERO),
        "An offset after a disturbance judged against zero, not against the smallest offset "
        "any input in the bounds can reach.",
    ),
)
ANALYSIS_IDS = ("X1", "X2", "X3", "X4")


def closed_loop_reference(offsets: np.ndarray) -> float:
    """X1 ``closed_loop``: the :data:`CLOSED_LOOP_QUANTILE` of the largest post-start-up
    |offset| over the seeds of the reference loop (finite values only; NaN if none)."""
    v = np.asarray(offsets, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan
    return float(np.quantile(v, CLOSED_LOOP_QUANTILE))


def closed_loop_tau(
    reference: float, tau_open: float, tau_open_reference: float, span: float
) -> float:
    """X1 ``closed_loop`` for one plant: the reference loop's closed-loop figure scaled by
    the ratio of this plant's open-loop threshold to the reference plant's, at least
    ``OFFSET_FLOOR`` of the span."""
    if not math.isfinite(reference):
        raise ValueError("closed_loop: the reference loop (GPC on model 1) has no finite offset")
    return max(reference * tau_open / tau_open_reference, OFFSET_FLOOR * abs(span))


# --- Judging stored per-seed metrics ---------------------------------------------------------


def segment_offsets_of(
    df: pd.DataFrame, analysis: Analysis
) -> list[list[tuple[int, float, float]]]:
    """Per run of a per-seed frame: ``(start, level, signed offset)`` of every segment, for
    the analysis's window (NaN where the segment has no steady window of that length)."""
    k = WINDOWS.index(analysis.window)
    return [[(s, lev, offs[k]) for s, lev, offs in segs] for segs in df["segs"]]


def max_offsets(
    df: pd.DataFrame,
    analysis: Analysis,
    first: Sequence[int] | int | None = None,
    floor: Callable[[float], float] | None = None,
) -> np.ndarray:
    """Per run: the largest |offset| (less ``floor(level)``) of the measured segments that start
    at or after ``first`` (the run's ``t_post`` by default); inf for an unstable run, inf if
    no such segment has a steady window (as :func:`nlgpc.metrics.window_metrics` does)."""
    if first is None and floor is None and analysis.window == OFFSET_WINDOW:
        return df["offset_post"].to_numpy(dtype=float)  # the stored metric itself
    starts = df["t_post"].to_numpy() if first is None else np.broadcast_to(first, len(df))
    out = np.full(len(df), np.inf)
    unstable = df["unstable"].astype(bool).to_numpy()
    for i, segs in enumerate(segment_offsets_of(df, analysis)):
        if unstable[i]:
            continue
        offs = [
            abs(o) - (floor(lev) if floor is not None else 0.0)
            for s, lev, o in segs
            if s >= starts[i] and not math.isnan(o)
        ]
        if offs:
            out[i] = max(offs)
    return out


def level_offsets(df: pd.DataFrame, analysis: Analysis) -> dict[float, np.ndarray]:
    """Per setpoint level: per run, the largest |offset| of the post-start-up segments at
    that level (the analysis's window); inf for an unstable run, NaN where no segment at
    the level is measured (``results/claims_by_level.csv``)."""
    if "segs" not in df.columns:
        return {}
    unstable = df["unstable"].astype(bool).to_numpy()
    starts = df["t_post"].to_numpy()
    per_run = segment_offsets_of(df, analysis)
    levels = sorted({lev for segs in per_run for _, lev, _ in segs})
    out = {}
    for lev in levels:
        v = np.full(len(df), np.nan)
        for i, segs in enumerate(per_run):
            offs = [
                abs(o) for s, lv, o in segs if lv == lev and s >= starts[i] and not math.isnan(o)
            ]
            v[i] = np.inf if unstable[i] else (max(offs) if offs else np.nan)
        out[float(lev)] = v
    return out


def level_iae(df: pd.DataFrame) -> dict[float, np.ndarray]:
    """Per setpoint level: per run, the post-start-up IAE at that level (``iae_levels`` of
    the records, :func:`experiments.claims.records.level_iae`)."""
    if "iae_levels" not in df.columns:
        return {}
    levels = sorted({lev for pairs in df["iae_levels"] for lev, _ in pairs})
    return {
        float(lev): np.array([dict(pairs).get(lev, np.nan) for pairs in df["iae_levels"]])
        for lev in levels
    }


def measured_windows(
    df: pd.DataFrame, analysis: Analysis, first: Sequence[int] | int | None = None
) -> int:
    """The offset windows a run of ``df`` measures from ``first`` on (its ``t_post`` by
    default): the median count over the stable runs, at least 1 (the ``K`` of
    :class:`experiments.claims.power.Noise`); 1 for a frame without segment records."""
    if "segs" not in df.columns or ("t_post" not in df.columns and first is None):
        return 1
    starts = df["t_post"].to_numpy() if first is None else np.broadcast_to(first, len(df))
    unstable = df["unstable"].astype(bool).to_numpy()
    counts = [
        sum(1 for s, _, o in segs if s >= starts[i] and not math.isnan(o))
        for i, segs in enumerate(segment_offsets_of(df, analysis))
        if not unstable[i]
    ]
    return max(1, int(np.median(counts))) if counts else 1


def window_noise(df: pd.DataFrame, analysis: Analysis) -> float:
    """The standard deviation of one window's offset in the noise model of the threshold
    (X1 ``open_loop``: τ = NOISE_K standard errors): ``τ_w / NOISE_K`` of the runs' own
    open-loop threshold; 0 for deterministic runs (no noise). Where the 1 % floor of τ
    binds it overstates the noise (an upper bound)."""
    if bool(df["deterministic"].astype(bool).all()):
        return 0.0
    return float(df[f"tau_w{analysis.window}"].iloc[0]) / NOISE_K


def mean_offsets(df: pd.DataFrame, analysis: Analysis) -> np.ndarray:
    """Per run: the mean signed post-start-up offset for the analysis's window (NaN when
    unstable or unmeasured, as ``mean_offset_post``)."""
    if analysis.window == OFFSET_WINDOW:
        return df["mean_offset_post"].to_numpy(dtype=float)
    out = np.full(len(df), np.nan)
    unstable = df["unstable"].astype(bool).to_numpy()
    starts = df["t_post"].to_numpy()
    for i, segs in enumerate(segment_offsets_of(df, analysis)):
        offs = [o for s, _, o in segs if s >= starts[i] and not math.isnan(o)]
        if not unstable[i] and offs:
            out[i] = float(np.mean(offs))
    return out


@dataclass(frozen=True)
class Taus:
    """The offset thresholds of one analysis (X1, X2) for the per-seed frames of one reading.

    ``reference`` and ``reference_tau`` are X1 ``closed_loop``'s measured figure and the
    reference plant's open-loop threshold (NaN for ``open_loop``).
    """

    analysis: Analysis
    reference: float = math.nan
    reference_tau: float = math.nan

    @classmethod
    def of(cls, analysis: Analysis, reference_runs: pd.DataFrame | None) -> Taus:
        """The thresholds of ``analysis``; ``reference_runs``: the per-seed frame of the
        closed-loop reference loop (GPC at Table 1 on model 1), needed for ``closed_loop``."""
        if analysis.threshold == OPEN_LOOP:
            return cls(analysis)
        if reference_runs is None:
            raise ValueError("threshold=closed_loop: needs the runs of claim C1 (GPC on model 1)")
        stable = ~reference_runs["unstable"].astype(bool).to_numpy()
        ref = closed_loop_reference(max_offsets(reference_runs, analysis)[stable])
        tau_ref = float(reference_runs[f"tau_w{analysis.window}"].iloc[0])
        return cls(analysis, ref, tau_ref)

    def __call__(self, df: pd.DataFrame, paper_noise: bool = False) -> float:
        """τ of the runs in ``df`` (one configuration); ``paper_noise``: at the paper's noise
        variance instead of the run's (C5λ's noise-free runs)."""
        w = self.analysis.window
        tau = float(df[f"tau_paper_w{w}" if paper_noise else f"tau_w{w}"].iloc[0])
        if self.analysis.threshold == OPEN_LOOP or bool(df["tau_band"].iloc[0]):
            return tau  # the CSTR's τ is a settling band: the same under both definitions
        return closed_loop_tau(
            self.reference, tau, self.reference_tau, float(df["setpoint_span"].iloc[0])
        )
