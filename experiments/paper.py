"""The paper's experiments: which presets regenerate which figure."""

from __future__ import annotations

# experiment preset → (figure number or None, the paper's caption)
EXPERIMENTS: dict[str, tuple[int | None, str]] = {
    "fig1": (1, "Adaptive NLGPC on linear process model 1"),
    "fig2": (2, "Adaptive GPC on linear process model 1"),
    "fig3": (3, "Adaptive NLGPC on nonlinear process model 2"),
    "fig4": (4, "Adaptive GPC on nonlinear process model 2"),
    "fig5": (5, "Adaptive NLGPC on nonlinear process model 3"),
    "fig6": (6, "Adaptive GPC on nonlinear process model 3"),
    "fig7": (7, "Adaptive NLGPC on bilinear process model 4"),
    "model4_gpc": (None, "Adaptive GPC on bilinear process model 4 (no figure in the paper)"),
    "fig8": (8, "Temperature control of CSTR using NLGPC"),
    # GPC heavily penalised: λ = 1 is the best post-start-up IAE of the λ sweep behind
    # claims C2/C3 (results/sweeps/gpc_lambda.csv); shown because Table 1's λ = 1e-4
    # leaves the envelope within a few samples. Not figures of the paper.
    "model2_gpc_lam1": (None, "Adaptive GPC on model 2 with λ = 1 (best of the λ sweep)"),
    "model3_gpc_lam1": (None, "Adaptive GPC on model 3 with λ = 1 (best of the λ sweep)"),
}
