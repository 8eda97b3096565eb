"""Predictive controllers: NLGPC (the paper's), GPC (the baseline), the x → u step, and
NMPC (a true-model yardstick)."""

from nlgpc.controllers.base import Decision, RecedingHorizonCost, StepRecord, Tuning
from nlgpc.controllers.gpc import GPC
from nlgpc.controllers.inversion import InversionResult, Inverter
from nlgpc.controllers.nlgpc import NLGPC
from nlgpc.controllers.nmpc import NMPC

__all__ = [
    "GPC",
    "NLGPC",
    "NMPC",
    "Decision",
    "InversionResult",
    "Inverter",
    "RecedingHorizonCost",
    "StepRecord",
    "Tuning",
]
