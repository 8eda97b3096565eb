"""Predictive controllers: NLGPC (the paper's), GPC (the baseline) and the x → u step."""

from nlgpc.controllers.base import RecedingHorizonCost, StepRecord, Tuning
from nlgpc.controllers.gpc import GPC
from nlgpc.controllers.inversion import InversionResult, Inverter
from nlgpc.controllers.nlgpc import NLGPC

__all__ = [
    "GPC",
    "NLGPC",
    "InversionResult",
    "Inverter",
    "RecedingHorizonCost",
    "StepRecord",
    "Tuning",
]
