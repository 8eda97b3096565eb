"""Every value of the ambiguity ledger graded by the paper's text (method §12.1).

:data:`READINGS` holds, for each entry A1–A19 (:data:`experiments.paper.ledger.LEDGER`)
and each analysis choice X1–X4 (:data:`experiments.claims.analysis.ANALYSIS_SWITCHES`),
every value — the default and each option the multiverse runs
(:data:`experiments.studies.readings.SWITCHES`) — with the sentence(s) it rests on
(section and exact words; ``tests/experiments/test_ledger_grades.py`` checks them against the
paper's text) and a support grade (:data:`GRADES`). :func:`primary` is the rule that
picks an entry's primary reading(s).
"""

from __future__ import annotations

from dataclasses import dataclass

GRADES = STATED, IMPLIED, FIGURE, CONVENTION, CONTRARY = (
    "stated", "implied", "figure", "convention", "contrary")  # fmt: skip
"""The support grades, strongest first: the text says the value (``stated``); an equation
or table implies it (``implied``); it is read off a figure (``figure``); the field's usual
choice where the text is silent (``convention``); the text says otherwise (``contrary``)."""
_RANK = {STATED: 4, IMPLIED: 3, FIGURE: 2, CONVENTION: 1}
DEFAULT_VALUE = "default"  # the value name of an entry's default (the multiverse's option name)
SILENT = "— (the text says nothing on it)"  # the quote of a value the text is silent on


@dataclass(frozen=True)
class Reading:
    """One value of a ledger entry or analysis choice and what in the text it rests on.

    Attributes
    ----------
    value
        :data:`DEFAULT_VALUE` or the multiverse's option name (``noise_var=1e-4``).
    quote
        The section and the exact words it rests on (:data:`SILENT` when none).
    support
        Its grade, one of :data:`GRADES`.
    specific
        The quoted words are about the thing reproduced (this plant, this figure, this
        algorithm's equation), not a general statement: it breaks a tie of grades.
    """

    value: str
    quote: str
    support: str
    specific: bool = False

    def __post_init__(self) -> None:
        if self.support not in GRADES:
            raise ValueError(
                f"support: must be one of {list(GRADES)}, got {self.support!r} ({self.value})"
            )
        if not self.quote.strip():
            raise ValueError(f"quote: empty for {self.value!r}; give the words or {SILENT!r}")


def primary(readings: tuple[Reading, ...] | list[Reading]) -> tuple[str, ...]:
    """The primary value(s) of one entry (method §12.1), in the order given.

    1. A ``contrary`` value is never primary.
    2. The highest grade wins: stated > implied > figure > convention.
    3. Among values of that grade, a statement about the thing reproduced
       (``specific``) beats a general one.
    4. Values that still tie are all primary (the text is split: the claims show
       ``depends`` where their verdicts differ).
    5. Where the best grade is ``convention`` (the text silent on every value), the
       project's default is primary alone if it is a convention; no convention of
       another value then outranks it.

    Raises ``ValueError`` when every value is ``contrary`` or the values repeat.
    """
    values = [r.value for r in readings]
    if len(set(values)) != len(values):
        raise ValueError(f"readings: a value repeats in {values}")
    ok = [r for r in readings if r.support != CONTRARY]
    if not ok:
        raise ValueError(f"readings: every value of {values} is contrary; none can be primary")
    best = max(_RANK[r.support] for r in ok)
    top = [r for r in ok if _RANK[r.support] == best]
    if best == _RANK[CONVENTION]:
        default = [r for r in top if r.value == DEFAULT_VALUE]
        if default:
            return (DEFAULT_VALUE,)
    if any(r.specific for r in top):
        top = [r for r in top if r.specific]
    return tuple(r.value for r in top)


_A1_GENERAL = (
    '§3.1: "The process model parameters are summarized in Table 1. For all simulation '
    'runs the noise variance was set to 0.001."'
)
_A1_FIGURES = (
    '§3.1: "The figures shown below indicate the behavior of the closed-loop system with '
    "200 samples. The setpoint was switched between two levels (one and zero) for all "
    'simulation runs. The noise variance was set at 10-4."'
)
_SETPOINT = (
    '§3.1: "The setpoint was switched between two levels (one and zero) for all simulation '
    'runs" (no period for models 1–4); §3.2, the CSTR only: "the setpoint was changed '
    'between 473 and 463 K every 50 sampling instants".'
)
_ESTIMATES = (
    '§3.1: "The parameter estimates were initialized in simulation with b01 and b02 equal '
    'to unity and the rest equal to very small numbers."'
)
_CSTR_START = (
    '§3.2 (the CSTR): "The parameters a1, b1, and b2 were initialized to small numbers and '
    'estimated using a recursive least-squares method as described earlier."'
)
_NEWTON = '§2.2.4: "In order to obtain uopt, Newton’s method can be used."'
_WRONG_SIGN = (
    '§2.2.3: "The subsequent numerical search for u can lead to multiple solutions, some of '
    'which are clearly inadmissible, such as complex or wrong sign solutions."; §3.2: "At '
    "each optimal control calculation two values of u are obtained. A selection of the "
    'correct one to implement was based on a simple logic check."'
)
_CARMA = '§3.1: "These best-fitting CARMA models were used in the GPC design routine."'
_CSTR_SILENT = "— (§3.2 gives no {what} for the CSTR)"


def _alike(quote: str, *values: str, support: str = CONVENTION) -> tuple[Reading, ...]:
    """The default and ``values``, each resting on the same ``quote`` with one grade."""
    return tuple(Reading(v, quote, support) for v in (DEFAULT_VALUE, *values))


READINGS: dict[str, tuple[Reading, ...]] = {
    "A1": (
        Reading(DEFAULT_VALUE, _A1_GENERAL, STATED),
        Reading(
            "noise_var=1e-4",
            _A1_FIGURES + " The paragraph sets the setpoint and the input limits for all "
            "runs too, so it is not narrower than the first sentence: a tie.",
            STATED,
        ),
    ),
    "A2": (
        Reading(DEFAULT_VALUE, _SETPOINT + " 50 is the CSTR's period carried over.", CONVENTION),
        Reading("period=25", _SETPOINT, CONVENTION),
        Reading("period=100", _SETPOINT, CONVENTION),
    ),
    "A3": (
        Reading(
            DEFAULT_VALUE,
            '§3.1, eq. 58: "Model 1: (1 + 0.022q-1 - 0.7991q-2)y(t) ) q-1(0.0290 + '
            '0.0269q-1)u(t) + ξ(t)"',
            STATED,
            True,
        ),
        Reading(
            "A=[1,-0.7771]",
            'Table 1, model 1: "A ) 1 + 0.0220q-1 - 0.7991 q-1" (−0.7771 q^-1 is the sum of '
            "the two printed q-1 terms; the table does not print it)",
            IMPLIED,
            True,
        ),
    ),
    "A4": (
        Reading(
            DEFAULT_VALUE,
            "— (held at x(t+Nu−1): Clarke's Δu = 0 beyond Nu carried over to x; the text "
            "never says it)",
            CONVENTION,
        ),
        Reading(
            "future_x=zero",
            '§2.2.3: "x ) [x(t), ..., x(t+Nu-1)]T" (eq. 39) in "yˆ * ) Gx + Hx j + Fc" '
            '(eq. 41) and "GTG + λI", "Nu × Nu" (eq. 45, 50): G has Nu columns of the g_k of '
            "the positional x, so x beyond Nu enters as zero",
            IMPLIED,
            True,
        ),
    ),
    "A5": (
        Reading(
            DEFAULT_VALUE,
            "§2.1, eq. 1: the bilinear term pairs u(t−d−1) with y(t−1) (the general model)",
            IMPLIED,
        ),
        Reading(
            "bilinear_lag=1",
            '§3.1, eq. 61 (model 4): "q-1(0.021 + 0.003q-1)u(t) y(t-1)", i.e. u(t−1)·y(t−2)',
            IMPLIED,
            True,
        ),
    ),
    "A6": (
        Reading(
            DEFAULT_VALUE,
            "— (Clarke's CARIMA predictor with x for u; equal to eq. 23 for a fixed model, "
            "the adaptive loop is not spelled out)",
            CONVENTION,
        ),
        Reading(
            "predictor=parallel",
            '§2.2.1: "Using eq 21, the i-step-ahead predictor becomes yˆ (t+i) ) '
            'Gix(t+i-d-1) + Fi Hi x(t-1) + [y(t)-yˆ (t)] A T (23)" (the predictor the '
            "matrix form eq. 30 is built on)",
            IMPLIED,
            True,
        ),
    ),
    "A7": (
        Reading(
            DEFAULT_VALUE,
            '§2.2.1: "polynomials A and Bj can be estimated on-line from eq 7 using a '
            'recursive least-squares method" (eq. 7 is positional)',
            IMPLIED,
        ),
        Reading("regressors=incremental", SILENT, CONVENTION),
    ),
    "A8": (
        Reading(
            DEFAULT_VALUE,
            '§3.1: "Persistent excitation was guaranteed by turning off the adaptation '
            'whenever the increment in the input signal became minimal." (no threshold)',
            CONVENTION,
        ),
        Reading(
            "dead_zone=0",
            '§3.1: "turning off the adaptation whenever the increment in the input signal '
            'became minimal" (a threshold of 0 never turns it off)',
            CONTRARY,
        ),
        Reading(
            "dead_zone=0.01",
            '§3.1: "whenever the increment in the input signal became minimal" (no threshold)',
            CONVENTION,
        ),
    ),
    "A9": _alike(
        '§3.1: "An exponential forgetting factor was adopted with values ranging from '
        '0.98 to unity (no forgetting)."',
        "forgetting=0.98",
        support=STATED,
    ),
    "A10": (
        Reading(
            DEFAULT_VALUE,
            _ESTIMATES + " (models 1–4; for the CSTR the default's b = −1 departs from "
            "§3.2's small numbers)",
            STATED,
        ),
        Reading(
            "b_sign=positive",
            _CSTR_START + " (b = +1 on the CSTR, the only plant it changes, is not small)",
            CONTRARY,
        ),
        Reading(
            "theta0_small=1e-6",
            _ESTIMATES + " (1e-6 is as much a very small number as 1e-3)",
            STATED,
        ),
        Reading(
            "theta0_b=0.001",
            _CSTR_START + " (b = −0.001, the gain's sign)",
            STATED,
            True,
        ),
        Reading(
            "theta0_b=-0.001",
            _CSTR_START + " (b = +0.001: the text gives no sign)",
            STATED,
            True,
        ),
    ),
    "A11": _alike(_CSTR_SILENT.format(what="sampling interval"), "Ts=0.5", "Ts=2"),
    "A12": _alike(_CSTR_SILENT.format(what="scaling"), "scaling=raw"),
    "A13": _alike(_CSTR_SILENT.format(what="initial state"), "To0=483"),
    "A14": (
        Reading(DEFAULT_VALUE, _WRONG_SIGN, IMPLIED),
        Reading("root_rule=nearest", _WRONG_SIGN + " (no rule names the nearest root)", CONVENTION),
        Reading("root_rule=newton", _NEWTON, STATED),
    ),
    "A15": (
        Reading(
            DEFAULT_VALUE,
            '§3.1: "Starting with first-order polynomials, A(q-1) and B(q-1) polynomial '
            "orders were gradually increased until the best approximate CARMA model was "
            'selected which suitably matched the dynamics of the Hammerstein model"',
            STATED,
            True,
        ),
        Reading("orders=plant", SILENT, CONVENTION),
    ),
    "A16": (
        Reading(
            DEFAULT_VALUE,
            'Table 1 (every model): "parameter settings: N1 ) 2, N2 ) 3, Nu ) 1"',
            STATED,
            True,
        ),
        Reading(
            "N1=1",
            '§2.2.3: "If there is a time delay, d, the minimum cost horizon, N1, is set to d + 1."',
            STATED,
        ),
    ),
    "A17": (
        Reading(
            DEFAULT_VALUE,
            '§2.2.3, eq. 33 and 37: "[Pyˆ (t+i) - P(1) w(t+i)]2", "w* ) [P(1) w(t+N1), ..., '
            'P(1) w(t+N2)]T"',
            IMPLIED,
        ),
        Reading("preview=false", SILENT, CONVENTION),
    ),
    "A18": _alike(_CSTR_SILENT.format(what="measurement noise"), "noise_std=0.1"),
    "A19": (
        Reading(
            DEFAULT_VALUE,
            _ESTIMATES + " (the one start the text gives; GPC's start is not named)",
            IMPLIED,
        ),
        Reading(
            "start=identified",
            _ESTIMATES + " (NLGPC's estimates of A, B1 and B2 start from b01 = b02 = 1, "
            "not from a fit)",
            CONTRARY,
        ),
        Reading(
            "start=identified_gpc",
            _CARMA + " (GPC starts from its fitted CARMA model); NLGPC as " + _ESTIMATES,
            IMPLIED,
        ),
    ),
    "X1": _alike("— (the paper has no offset test)", "threshold=closed_loop"),
    "X2": _alike("— (the paper has no offset window)", "window=5", "window=20"),
    "X3": _alike("— (the paper shows one run per figure)", "cuts=0.8/0.2", "cuts=0.95/0.05"),
    "X4": _alike("— (the paper has no disturbance run)", "floor=zero"),
}
"""Every value of every entry A1–A19 and analysis choice X1–X4, graded (method §12.1)."""
