"""Each claim's runs turned into :class:`~experiments.claims.rows.Evidence`, one module per
claim family (the same families as :mod:`experiments.claims.table`).

A family's function takes the per-seed frames of every run (by
:class:`~experiments.claims.keys.RunKey`) and a :class:`~.common.Judge` and returns the
evidence of each of its rows (the per-run metric values, which runs stayed stable,
the threshold, and the computed fields the row's templates use) and the per-seed
sweeps written beside ``claims.csv``. Nothing about a verdict is decided here: the
rows' criteria and rule do that (:func:`experiments.claims.rows.build_row`).
"""
