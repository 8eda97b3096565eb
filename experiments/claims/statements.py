"""The paper's claims C1–C7: each statement, the paper's words behind it and a short form
for tables; the quotes the rows of each claim family cite."""

from __future__ import annotations

from .spec import Claim

Q_C1 = (
    "for a linear process model, the general form of NLGPC produces a response similar to "
    "that of the GPC. However, the NLGPC seems to be more active at the instant of setpoint "
    "change."
)
Q_GOOD = {
    "C2": "The NLGPC algorithm controls the nonlinear process model 2 very well as shown in "
    "Figure 3.",
    "C3": "the NLGPC showed good performance with both linear and nonlinear models.",
}
Q_LOOSE = (
    "Unacceptably, large process output occurs or sometimes the closed-loop system went "
    "unstable when the GPC was loosely tuned."
)
Q_HEAVY = (
    "Better, though still unsatisfactory, results were obtained when the GPC was heavily penalized."
)
Q_OFFSET = (
    "Even after much tuning of the GPC a persistent offset (due to the second-order input "
    "nonlinearity) was experienced which could not be properly eliminated by the integral "
    "action."
)
Q_C4 = (
    "It can be observed that good control was obtained, thus showing the extended ability of "
    "the NLGPC algorithm to control bilinear systems as well."
)
Q_C5 = (
    "hence confirming that the NLGPC has no steady-state errors irrespective of any presence "
    "of modeling errors."
)
Q_C6 = (
    "From Figure 8 it can be seen that the NLGPC controls the CSTR temperature very well, "
    "while using a simple Hammerstein model for parameter estimation."
)
Q_C7 = (
    "In developing this algorithm, the process dynamics are not restricted to a particular "
    "order, as is the case with the current nonlinear adaptive algorithms."
)

CLAIMS_TABLE: tuple[Claim, ...] = (
    Claim(
        "C1",
        "Model 1 (linear): NLGPC and GPC give similar responses; NLGPC more active at "
        "setpoint changes",
        Q_C1,
        "NLGPC ≈ GPC on a linear plant; NLGPC more active at changes",
    ),
    Claim(
        "C2",
        "Model 2: NLGPC controls well; GPC does not (large outputs or instability loosely "
        "tuned, better but unsatisfactory heavily penalised, a persistent offset after much "
        "tuning)",
        f"{Q_GOOD['C2']} … {Q_LOOSE} {Q_HEAVY} {Q_OFFSET}",
        "model 2: NLGPC good; GPC large/unstable, then an offset",
    ),
    Claim(
        "C3",
        "Model 3: as C2",
        "It is clear that GPC was unable to control the nonlinear processes well (models 2 "
        "and 3), whereas the NLGPC showed good performance with both linear and nonlinear "
        "models.",
        "model 3: as C2",
    ),
    Claim(
        "C4", "Model 4 (bilinear): NLGPC gives good control", Q_C4, "model 4 (bilinear): NLGPC good"
    ),
    Claim(
        "C5",
        "NLGPC has no steady-state error whatever the modelling error (§3.1.2)",
        Q_C5,
        "no steady-state error whatever the model error",
    ),
    Claim(
        "C6",
        "CSTR: NLGPC controls To well with a simple Hammerstein model, Fi within its bounds",
        Q_C6,
        "CSTR: To well controlled, Fi in bounds",
    ),
    Claim(
        "C7",
        "The algorithm is not restricted to a particular order of dynamics or nonlinearity",
        Q_C7,
        "any order of dynamics or nonlinearity",
    ),
)
CLAIM_IDS = tuple(c.id for c in CLAIMS_TABLE)
