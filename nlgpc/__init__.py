"""nlgpc: adaptive nonlinear GPC of Katende & Jutan (1996), with Clarke's GPC as baseline.

Array conventions, used everywhere in the package:

- time is on axis 0 (one row per sample, as in the CSV files);
- a polynomial in the backward shift ``q^-1`` is the coefficient array
  ``[p0, p1, ..., pn]`` in ascending powers; "monic" means ``p0 == 1``;
- signals inside the loop live in :class:`~nlgpc.structure.History` buffers,
  where time t sits at index ``pad + t``.

The pieces compose as in method §9::

    plant = HammersteinPlant.paper("model2")
    s = plant.structure
    ctl = NLGPC(s, Tuning(), Inverter((-100, 100)))
    est = RLSEstimator(s.initial_theta())
    res = run_closed_loop(plant, ctl, w, rng=np.random.default_rng(0),
                          bounds=(-100, 100), estimator=est, true_theta=plant.theta)
    compute_metrics(res)   # method §13 metrics and the run's status (run_status)

Many seeds at once: :func:`run_batch` takes the same objects and one Generator
per member, and returns a :class:`BatchResult` whose ``member(i)`` is the Result
of the single run with that Generator. There is one closed loop: a single run is
the batch of one (:func:`run_closed_loop`).
"""

from nlgpc.controllers import GPC, NLGPC, NMPC, Decision, Inverter, StepRecord, Tuning
from nlgpc.estimation import RLSEstimator, Update, ud_update
from nlgpc.loop import BatchResult, Result, Scaling, run_batch, run_closed_loop
from nlgpc.metrics import STATUSES, compute_metrics, run_status
from nlgpc.online import ControllerStopped, OnlineController
from nlgpc.plants import CSTRParams, CSTRPlant, HammersteinPlant, Plant
from nlgpc.structure import History, ModelStructure

__all__ = [
    "GPC",
    "NLGPC",
    "NMPC",
    "STATUSES",
    "BatchResult",
    "CSTRParams",
    "CSTRPlant",
    "ControllerStopped",
    "Decision",
    "HammersteinPlant",
    "History",
    "Inverter",
    "ModelStructure",
    "OnlineController",
    "Plant",
    "RLSEstimator",
    "Result",
    "Scaling",
    "StepRecord",
    "Tuning",
    "Update",
    "compute_metrics",
    "run_batch",
    "run_closed_loop",
    "run_status",
    "ud_update",
]
__version__ = "0.1.0"
