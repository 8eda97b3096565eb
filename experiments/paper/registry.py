"""The one registry of the paper's experiments: preset, figure, caption, the paper's words.

Every run that ``make figures`` makes and draws is an entry here, and nowhere
else: the Hydra preset ``configs/experiment/<name>.yaml`` it composes (a test
checks each preset has an entry and each entry a preset, with the same plant
and controller), the paper's figure number (None for a run the paper does not
show), the caption, and the paper's words about it. The comparison figures
(:data:`COMPARISONS`) are read off the same entries.
"""

from __future__ import annotations

from dataclasses import dataclass

NLGPC, GPC, GPC_BEST = "nlgpc", "gpc", "gpc at the best λ"


@dataclass(frozen=True)
class Experiment:
    """One run of the paper (or beside it).

    Attributes
    ----------
    name
        The preset, ``configs/experiment/<name>.yaml``; also the run's name in ``results/``.
    figure
        The paper's figure number, None for a run the paper does not show.
    caption
        The paper's caption (or ours, for a run beside the paper).
    quote
        What the paper says about it, quoted (or why the run is there).
    plant, controller
        The plant preset and the controller kind the preset composes.
    role
        ``nlgpc``, ``gpc`` (Table 1's tuning) or ``gpc at the best λ`` (heavily
        penalised, the best λ of the claims' sweep: tests/experiments/test_paper.py ties it).
    """

    name: str
    figure: int | None
    caption: str
    quote: str
    plant: str
    controller: str
    role: str

    @property
    def heading(self) -> str:
        """``Figure 3. <caption>`` or ``Extra run. <caption>``."""
        if self.figure is None:
            return f"Extra run. {self.caption}"
        return f"Figure {self.figure}. {self.caption}"


_BEST = (
    "No figure in the paper, which says “Better, though still unsatisfactory, results were "
    "obtained when the GPC was heavily penalized.” λ is the best post-start-up IAE of the GPC "
    "λ sweep behind claim {claim} (`sweeps/gpc_tuning_summary.csv`); shown because Table 1's "
    "λ leaves the envelope within a few samples."
)

REGISTRY: tuple[Experiment, ...] = (
    Experiment(
        "fig1",
        1,
        "Adaptive NLGPC on linear process model 1",
        "“Figure 1 shows the performance of the NLGPC on process model 1. Model 1 has no "
        "nonlinear term as B2 = 0.” … “for a linear process model, the general form of NLGPC "
        "produces a response similar to that of the GPC. However, the NLGPC seems to be more "
        "active at the instant of setpoint change. This may be due to the fact that the "
        "control weighting on x includes the effect of the b-parameters, whereas if we weight "
        "u directly its ‘effective parameter’ is unity.”",
        "model1",
        "nlgpc",
        NLGPC,
    ),
    Experiment(
        "fig2",
        2,
        "Adaptive GPC on linear process model 1",
        "“As expected, the performance of the standard GPC on process model 1 shown in Figure "
        "2 is similar to that of NLGPC shown in Figure 1.”",
        "model1",
        "gpc",
        GPC,
    ),
    Experiment(
        "fig3",
        3,
        "Adaptive NLGPC on nonlinear process model 2",
        "“By contrast, Figures 3 and 4 show a large difference in performance between NLGPC "
        "and GPC when applied to the nonlinear process. The NLGPC algorithm controls the "
        "nonlinear process model 2 very well as shown in Figure 3.”",
        "model2",
        "nlgpc",
        NLGPC,
    ),
    Experiment(
        "fig4",
        4,
        "Adaptive GPC on nonlinear process model 2",
        "“On the other hand, the GPC could not control the nonlinear process model well enough "
        "as shown in Figure 4. Unacceptably, large process output occurs or sometimes the "
        "closed-loop system went unstable when the GPC was loosely tuned. Better, though still "
        "unsatisfactory, results were obtained when the GPC was heavily penalized. Even after "
        "much tuning of the GPC a persistent offset (due to the second-order input "
        "nonlinearity) was experienced which could not be properly eliminated by the integral "
        "action.”",
        "model2",
        "gpc",
        GPC,
    ),
    Experiment(
        "fig5",
        5,
        "Adaptive NLGPC on nonlinear process model 3",
        "“Figure 5 demonstrates the performance of NLGPC on the nonlinear process model 3” … "
        "“the NLGPC showed good performance with both linear and nonlinear models.”",
        "model3",
        "nlgpc",
        NLGPC,
    ),
    Experiment(
        "fig6",
        6,
        "Adaptive GPC on nonlinear process model 3",
        "“Figure 6 shows the corresponding performance of the GPC on the same model. It is "
        "clear that GPC was unable to control the nonlinear processes well (models 2 and 3).”",
        "model3",
        "gpc",
        GPC,
    ),
    Experiment(
        "fig7",
        7,
        "Adaptive NLGPC on bilinear process model 4",
        "“The bilinear model (model 4) was simulated under the NLGPC control (Figure 7). It can "
        "be observed that good control was obtained, thus showing the extended ability of the "
        "NLGPC algorithm to control bilinear systems as well.”",
        "model4",
        "nlgpc",
        NLGPC,
    ),
    Experiment(
        "model4_gpc",
        None,
        "Adaptive GPC on bilinear process model 4 (no figure in the paper)",
        "No figure in the paper. The run completes the comparison on model 4; the paper says "
        "only “In these examples the NLGPC outperformed the GPC for the nonlinear processes.”",
        "model4",
        "gpc",
        GPC,
    ),
    Experiment(
        "fig8",
        8,
        "Temperature control of CSTR using NLGPC",
        "“Fi was constrained between 10 000 and 50 000 kg/h, and the setpoint was changed "
        "between 473 and 463 K every 50 sampling instants.” … “Figure 8 shows the results of a "
        "closed loop run under the NLGPC when the load, Ti, is set to 456 K.” … “From Figure 8 "
        "it can be seen that the NLGPC controls the CSTR temperature very well, while using a "
        "simple Hammerstein model for parameter estimation.”",
        "cstr",
        "nlgpc",
        NLGPC,
    ),
    *(
        Experiment(
            f"model{k}_gpc_lam1",
            None,
            f"Adaptive GPC on model {k}, heavily penalised (the best λ of the sweep)",
            _BEST.format(claim=f"C{k}"),
            f"model{k}",
            "gpc",
            GPC_BEST,
        )
        for k in (2, 3, 4)
    ),
)
EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in REGISTRY}


def comparison(plant: str) -> tuple[Experiment, ...]:
    """The runs on ``plant`` drawn together: NLGPC, GPC at Table 1's tuning, GPC at the best λ."""
    order = (NLGPC, GPC, GPC_BEST)
    runs = [e for e in REGISTRY if e.plant == plant]
    return tuple(sorted(runs, key=lambda e: order.index(e.role)))


COMPARISONS: dict[str, tuple[Experiment, ...]] = {
    p: comparison(p) for p in ("model1", "model2", "model3", "model4")
}
