"""Why a closed-loop run stops, or its estimator is flagged: every reason, defined once.

A member of the loop (method §9) is stopped at the first sample where one of these
happens (method §13); :attr:`nlgpc.loop.Result.reason` holds the sentence, and the
metrics' run status reads its first word (``estimator`` for an estimator's trouble).
"""

from __future__ import annotations

ESTIMATOR = "estimator"  # the first word of an estimator's trouble
NON_FINITE_INPUT = "the controller returned a non-finite input"


def plant_rejected(u: float, why: str) -> str:
    """The plant refused the input ``u`` (plant units), for the reason ``why``."""
    return f"the plant rejected the input {u:.6g}: {why}"


def left_envelope(y: float, envelope: tuple[float, float]) -> str:
    """The output ``y`` (plant units) is outside the plant's envelope, or not finite."""
    return f"output {y:.6g} left the envelope [{envelope[0]:g}, {envelope[1]:g}]"


def controller_trouble(what: str) -> str:
    """The controller's numbers went wrong (an exception's message, or what is non-finite)."""
    return f"numerical trouble in the controller: {what}"


def estimator_trouble(what: str) -> str:
    """The estimator rejected an update (the run goes on; the status says ``estimator``)."""
    return f"{ESTIMATOR}: {what}"


NON_FINITE_COST = controller_trouble("non-finite predictions in the cost")
NON_FINITE_PREDICTIONS = controller_trouble("non-finite predictions")
