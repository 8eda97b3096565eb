"""The ambiguity ledger A1–A19 (method §12) as data: what the paper says, the switch, the default.

Each entry names the exact Hydra key(s) that settle it and the default value
those keys take in the composed configuration. ``tests/experiments/test_report.py``
composes the config and checks that every key exists and that its value equals
the default written here, so the ledger cannot drift from ``configs/``.
REPORT.md prints this table.

Each entry's values — the default and every option the multiverse runs
(:data:`experiments.studies.readings.SWITCHES`), and the analysis's choices X1–X4
(:data:`experiments.claims.analysis.ANALYSIS_SWITCHES`) — are graded by the paper's
text in :mod:`experiments.paper.grades` (method §12.1); ``results/ledger.csv`` is that
table (:mod:`experiments.report.ledger`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

CSTR = ("plant=cstr",)  # overrides that compose a config holding the CSTR's keys
MODEL1 = ("plant=model1",)
MODEL4 = ("plant=model4",)


def config_value(v: Any) -> str:
    """A config value as it would be written on the command line."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(config_value(x) for x in v) + "]"
    return repr(v) if isinstance(v, str) else f"{v:g}" if isinstance(v, float) else str(v)


@dataclass(frozen=True)
class Setting:
    """One config key that settles (part of) an ambiguity."""

    key: str  # dotted Hydra key, e.g. ``estimator.dead_zone``
    default: Any  # its value in the composed config (plain Python: lists, None, ...)
    overrides: tuple[str, ...] = ()  # the config groups under which the key exists / is checked


@dataclass(frozen=True)
class Ambiguity:
    """One place where the paper is silent or contradicts itself (method §12)."""

    id: str  # A1 … A19
    topic: str  # a few words
    paper: str  # what the paper says (quoted where it says anything)
    settings: tuple[Setting, ...]  # the switch(es) and their defaults
    default: str  # the default, in words
    options: str  # what else the switch can be set to
    why: str  # the reason for the default


LEDGER: tuple[Ambiguity, ...] = (
    Ambiguity(
        id="A1",
        topic="noise variance",
        paper='§3.1: "For all simulation runs the noise variance was set to 0.001" and, '
        'a few lines later, "The noise variance was set at 10-4".',
        settings=(Setting("plant.noise_var", 1e-3),),
        default="σ² = 1e-3",
        options="any variance ≥ 0; 1e-4 is the other printed value",
        why="Both values are stated and neither sentence is narrower (§12.1: a tie, both "
        "primary; a claim whose verdict differs between them is `depends`). The default "
        "is the first; the variance only scales the equation noise ξ.",
    ),
    Ambiguity(
        id="A2",
        topic="setpoint schedule, models 1–4",
        paper='"The setpoint was switched between two levels (one and zero) for all '
        'simulation runs"; no period is given for models 1–4 (the CSTR\'s is "every 50 '
        'sampling instants").',
        settings=(
            Setting("period", 50),
            Setting("plant.setpoints", [1.0, 0.0], MODEL1),
            Setting("setpoints", None),
        ),
        default="1 ↔ 0 every 50 samples, starting at 1",
        options="`period` (samples per level); `setpoints` (a list of levels overriding "
        "the plant's `plant.setpoints`)",
        why="The CSTR's stated period, which gives four setpoint segments in the 200 "
        "samples the paper shows.",
    ),
    Ambiguity(
        id="A3",
        topic="model 1's A polynomial",
        paper='Table 1, model 1 prints "A = 1 + 0.0220q-1 - 0.7991 q-1"; eq. 58 and '
        "Table 1's models 2 and 3 have −0.7991 q^-2.",
        settings=(Setting("plant.A", [1.0, 0.022, -0.7991], MODEL1),),
        default="A = 1 + 0.0220 q^-1 − 0.7991 q^-2 (eq. 58), in `configs/plant/model1.yaml`",
        options="any monic A, e.g. the printed first-order reading `plant.A=[1,-0.7771]`",
        why="Eq. 58 and the other rows agree; two q^-1 terms would have been printed "
        "as one, so the table entry is a typo.",
    ),
    Ambiguity(
        id="A4",
        topic="x beyond the control horizon",
        paper="Not stated (Nu = 1 < N2 = 3, so the predictions need x after t + Nu − 1).",
        settings=(Setting("controller.future_x", "held"),),
        default="held at x(t+Nu−1) (the last column of G sums the remaining g_k)",
        options="`held`, `zero`",
        why="Clarke's GPC convention (Δu = 0 beyond Nu) carried over to x, a convention: "
        "the matrix form (eq. 39, 41, 50: G with Nu columns on the positional x) implies "
        "`zero`, the primary reading (§12.1). NLGPC's positive verdicts rest on `held`; "
        "REPORT.md gives the verdicts under `zero`.",
    ),
    Ambiguity(
        id="A5",
        topic="bilinear lag",
        paper="Eq. 1 pairs u(t−d−1) with y(t−1); eq. 61 as printed pairs u(t−1) with "
        "y(t−2) (model 4).",
        settings=(
            Setting("plant.bilinear_lag", 0, MODEL4),
            Setting("controller.model.lag", None, MODEL4),
        ),
        default="ℓ = 0: u(t−1)·y(t−1), as eq. 1; the controller's model follows the plant (null)",
        options="`plant.bilinear_lag` 0 or 1 (any ℓ ≥ 0); `controller.model.lag` to "
        "give the controller a different lag",
        why="Eq. 1 is the general model the algorithm is derived for; the OCR of eq. 61 "
        "is not reliable in its subscripts.",
    ),
    Ambiguity(
        id="A6",
        topic="predictor under adaptation",
        paper="Eq. 23 (a parallel model x̄ = x/A plus a correction through F_i) is derived "
        "for known parameters; the adaptive loop is not spelled out.",
        settings=(Setting("controller.predictor", "finite_memory"),),
        default="finite-memory form T ŷ(t+i) = E_i Δx(t+i−d−1) + F_i y(t)",
        options="`finite_memory`, `parallel` (eq. 23)",
        why="The two are equal for a fixed model (a test shows it). Under adaptation the "
        "parallel model carries a state filtered through every past estimate of A, the "
        "finite-memory form (Clarke's CARIMA predictor with x for u) uses only measured y "
        "and a finite window of x.",
    ),
    Ambiguity(
        id="A7",
        topic="RLS regressors",
        paper='"The parameters of the A, B1, and B2 polynomials were estimated using a '
        'standard UDU version of RLS"; the regression vector is not given.',
        settings=(Setting("estimator.regressors", "positional"),),
        default="positional: φ = [−y(t−1)…, u(t−1)…, u²(t−1)…, (u·y)…], as eq. 7",
        options="`positional`, `incremental` (Δ-differenced y, u^j and u·y)",
        why="Eq. 7 is written in positional signals and the initial estimates "
        "(b01 = b02 = 1) refer to it.",
    ),
    Ambiguity(
        id="A8",
        topic="dead-zone threshold",
        paper='"Persistent excitation was guaranteed by turning off the adaptation whenever '
        'the increment in the input signal became minimal."',
        settings=(Setting("estimator.dead_zone", 1e-3),),
        default="skip the update when |u(t−d−1) − u(t−d−2)| < 1e-3 (controller units)",
        options="any threshold ≥ 0; 0 switches the dead zone off",
        why="Small against the input moves of a setpoint step (order 1 in u for models 1–4; "
        "1e-3 is 10 kg/h of Fi for the CSTR). While an input sits on a bound Δu = 0, so the "
        "dead zone freezes the estimator there.",
    ),
    Ambiguity(
        id="A9",
        topic="forgetting factor",
        paper='"An exponential forgetting factor was adopted with values ranging from 0.98 '
        'to unity (no forgetting)."',
        settings=(Setting("estimator.forgetting", 1.0),),
        default="λ_f = 1 (no forgetting)",
        options="0.98 ≤ λ_f ≤ 1",
        why="Every plant is time-invariant; the paper's range includes unity.",
    ),
    Ambiguity(
        id="A10",
        topic="initial estimates; CSTR gain sign",
        paper='"initialized … with b01 and b02 equal to unity and the rest equal to very '
        'small numbers"; for the CSTR "a1, b1, and b2 were initialized to small numbers".',
        settings=(
            Setting("estimator.theta0_b", 1.0),
            Setting("estimator.theta0_small", 1e-3),
            Setting("estimator.b_sign", "gain"),
            Setting("plant.gain_sign", -1.0, CSTR),
        ),
        default="b_0j = 1 × the process gain sign, every other estimate 1e-3; for the CSTR "
        "the initial b are −1",
        options="`estimator.theta0_b`, `estimator.theta0_small` (any values); "
        "`estimator.b_sign` `gain` or `positive` (paper literal); the multiverse runs the "
        "CSTR's small starts `estimator.theta0_b` = ±0.001 (§3.2, the primary readings there)",
        why="For models 1–4 the gain is positive, so this is the paper's setting. The "
        "CSTR's dTo/dFi < 0: an initial model with the wrong gain sign and no excitation "
        "never recovers, so the CSTR's b carry the known sign (a documented departure).",
    ),
    Ambiguity(
        id="A11",
        topic="CSTR sampling interval",
        paper="Not given.",
        settings=(Setting("plant.Ts_min", 1.0, CSTR),),
        default="Ts = 1 min",
        options="any Ts > 0 in min (e.g. 0.25–4)",
        why="Of the order of the reactor's time constants (≈ 1–4.6 min over the operating range).",
    ),
    Ambiguity(
        id="A12",
        topic="CSTR variable scaling",
        paper="Not given.",
        settings=(
            Setting("plant.scaling", "deviation", CSTR),
            Setting("plant.y_offset", 473.0, CSTR),
            Setting("plant.u_offset", 10000.0, CSTR),
            Setting("plant.u_scale", 10000.0, CSTR),
        ),
        default="y = To − 473 K, u = (Fi − 1e4 kg/h)/1e4",
        options="`deviation` (offsets and scales settable), `raw` (K and kg/h)",
        why="In raw units u² ≈ 1e8 and the initial estimates, λ = 1e-4 and the dead-zone "
        "threshold lose their meaning; deviation variables keep y and u of order one.",
    ),
    Ambiguity(
        id="A13",
        topic="CSTR initial state",
        paper="Not given.",
        settings=(Setting("plant.To0", None, CSTR),),
        default="null: the steady state at the first setpoint (473 K, Fi ≈ 1.007e4 kg/h)",
        options="any initial temperature To0 in K",
        why="The run starts at rest at its first setpoint; any other start adds a start-up "
        "transient the paper does not describe.",
    ),
    Ambiguity(
        id="A14",
        topic="root selection x → u",
        paper="Newton's method (eq. 55–57); \"multiple solutions, some of which are clearly "
        'inadmissible, such as complex or wrong sign solutions"; for the CSTR a "logic check '
        'routine" rejects values "which do not give outlet temperature values close enough '
        'to the setpoint as well as negative or imaginary values".',
        settings=(
            Setting("controller.root_rule", "gain_sign"),
            Setting("plant.gain_sign", 1.0, MODEL1),
        ),
        default="§7 rule: the real root on the bounded branch where dφ/du has the process "
        "gain's sign, x clipped into that branch's range",
        options="`gain_sign`, `nearest` (any real root in bounds, closest to u(t−1)), "
        "`newton` (paper-literal, falls back to the §7 rule)",
        why='"Wrong sign" read as the wrong branch of the quadratic (for model 2, y = 1 is '
        "reached at u ≈ 2.1 and at u ≈ −4.4); the rule always has an admissible root.",
    ),
    Ambiguity(
        id="A15",
        topic="GPC's model orders",
        paper='"Starting with first-order polynomials, A(q-1) and B(q-1) polynomial orders '
        'were gradually increased until the best approximate CARMA model was selected."',
        settings=(
            Setting("controller.orders", "selected", ("controller=gpc",)),
            Setting("controller.order_seed", 0, ("controller=gpc",)),
        ),
        default="`selected`: GPC's linear ARX orders come from the §8 procedure (nA 1–4, "
        "nB 0–3, free-run error on validation data, fewest parameters within 2 % of the "
        "best), run once per plant on its own seeded data (`controller.order_seed`)",
        options="`selected`, `plant` (the plant's linear part: nA and the degree of B_1)",
        why="It is what the paper says it did. The selection is close to arbitrary for "
        "models 2–4 (the candidates with nA >= 2 score within a few per cent of each "
        "other, see the order-selection table: no linear order fixes a curved gain), so "
        "the table is reported and `plant` is kept as the other reading.",
    ),
    Ambiguity(
        id="A16",
        topic="minimum cost horizon",
        paper='Table 1: N1 = 2; the text: "If there is a time delay, d, the minimum cost '
        'horizon, N1, is set to d + 1" (= 1 for d = 0).',
        settings=(Setting("controller.N1", 2),),
        default="N1 = 2 (Table 1)",
        options="any 1 ≤ N1 ≤ N2",
        why="Table 1 is the tuning the figures were run with.",
    ),
    Ambiguity(
        id="A17",
        topic="setpoint preview",
        paper="w(t+N1) … w(t+N2) appear in the cost (eq. 33) and in w*; whether the "
        "future setpoint changes were known is not said.",
        settings=(Setting("controller.preview", True),),
        default="known over the horizon (preview)",
        options="`true`, `false` (w held at its current value over the horizon)",
        why="The cost is written with the future setpoint and the schedule is fixed in advance.",
    ),
    Ambiguity(
        id="A18",
        topic="CSTR measurement noise",
        paper="Not mentioned for the CSTR.",
        settings=(Setting("plant.noise_std", 0.0, CSTR),),
        default="none",
        options="Gaussian measurement noise with standard deviation `plant.noise_std` in K",
        why="Nothing in §3.2 describes noise; adding it would be an assumption.",
    ),
    Ambiguity(
        id="A19",
        topic="the estimators' start (GPC and NLGPC)",
        paper="§3.1: GPC's linear models: \"Starting with first-order polynomials, A(q-1) and "
        "B(q-1) polynomial orders were gradually increased until the best approximate CARMA "
        "model was selected [...] These best-fitting CARMA models were used in the GPC design "
        'routine."; the estimation: "The parameters of the A, B1, and B2 polynomials were '
        "estimated using a standard UDU version of RLS [...] The parameter estimates were "
        "initialized in simulation with b01 and b02 equal to unity and the rest equal to very "
        'small numbers."',
        settings=(Setting("estimator.start", "paper"),),
        default="`paper`: both controllers' estimators start from b_0j = 1 (× the gain sign) "
        "and 1e-3 (A10)",
        options="`paper`, `identified` (difference-equation plants: θ̂(0) = a least-squares fit "
        "of the controller's own model, with the estimator's regressor, on the §8 "
        "identification data: 1000 samples of a random-level input over the inputs whose "
        "steady states span −0.2 … 1.2, with the plant's noise, from the stream of "
        "`controller.order_seed` (0); for GPC at the selected orders it is the selected "
        "candidate's estimate; `P0` is unchanged; `identified` on NLGPC is contrary to "
        "the text); the asymmetric start (GPC identified, NLGPC as printed) is the "
        "multiverse's `start=identified_gpc`",
        why="The text does not say that GPC's estimates started from the fitted CARMA "
        'models: "used in the GPC design routine" names the model GPC was designed with, '
        'which A15 already takes (its orders), and the baseline is "the standard adaptive '
        'GPC", estimated on line. The one sentence on starting values gives b_0j = 1 and '
        "very small numbers; it names the estimates of A, B1 and B2 (NLGPC's model) and "
        "states no other start for GPC, so GPC starts the same way and both controllers "
        "begin alike. Starting from the fit is the other reading; it is given to NLGPC "
        "too (its own structure on the same data), so the comparison stays symmetric.",
    ),
)
