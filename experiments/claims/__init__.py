"""The paper's claims C1–C7 (method §11), each tested by code over noise seeds.

The package is split by job:

- one module per claim, named after what it claims, with the whole claim: its
  :class:`~experiments.claims.spec.Claim` (statement, the paper's words, rows, the runs
  it needs, their evidence and the runs behind its summary)
  (:mod:`~experiments.claims.similar_on_linear` C1,
  :mod:`~experiments.claims.gpc_fails_on_hammerstein` C2/C3,
  :mod:`~experiments.claims.good_on_bilinear` C4,
  :mod:`~experiments.claims.no_steady_state_error` C5,
  :mod:`~experiments.claims.good_on_cstr` C6, :mod:`~experiments.claims.not_restricted`
  C7);
- :mod:`~experiments.claims.table` — the claims in order (the one list of the claim
  modules) and the claims table as data, gathered from them: statements, the paper's
  words, metric, comparison, threshold and its source, rule, counted, reason templates;
- :mod:`~experiments.claims.criteria` — the per-run pass/fail comparisons;
- :mod:`~experiments.claims.verdict` — the one verdict rule, and
  :func:`~experiments.claims.verdict.recompute` of every verdict from
  ``claims.csv``'s own columns;
- :mod:`~experiments.claims.plan` — the GPC runs C2–C4 share as typed :class:`RunKey` s
  and C2/C3's later stages; :mod:`~experiments.claims.execute` runs them over seeds;
- :mod:`~experiments.claims.thresholds` — the constants of the thresholds and
  the noise-threshold theory's use per run;
- :mod:`~experiments.claims.records` — one run's windowed metrics;
- :mod:`~experiments.claims.evaluate` — every claim's runs (stage 1 from each claim's
  ``keys``) → evidence → rows.
"""

from .evaluate import ClaimsOutput, evaluate_claims
from .keys import RunKey
from .plan import GPC_LAMBDAS
from .rows import COLUMNS, quantile
from .table import CLAIM_IDS, ROWS
from .verdict import FINDINGS, VERDICTS

CLAIMS = CLAIM_IDS

__all__ = [
    "CLAIMS",
    "CLAIM_IDS",
    "COLUMNS",
    "FINDINGS",
    "GPC_LAMBDAS",
    "ROWS",
    "VERDICTS",
    "ClaimsOutput",
    "RunKey",
    "evaluate_claims",
    "quantile",
]
