"""Simulated processes: difference-equation plants (models 1–4) and the CSTR."""

from nlgpc.plants.base import Plant
from nlgpc.plants.cstr import CSTRParams, CSTRPlant
from nlgpc.plants.hammerstein import PAPER_MODELS, HammersteinPlant

__all__ = ["PAPER_MODELS", "CSTRParams", "CSTRPlant", "HammersteinPlant", "Plant"]
