"""The start and tuning how-to of docs/online.md, on the van de Vusse example: run it.

    python -m examples.vandevusse_tuning        # from the checkout's root

1. A short open-loop identification of the reactor (a random staircase of dilution
   rates over plant.u_bounds, 400 samples, what ``estimator.start=identified`` runs),
   and a second one for validation.
2. Candidate models y + a1 y(t−1) + … = Σ_j B_j u^j(t−1), fitted by least squares
   (the estimator's regressor) and scored by their free-run error on the validation
   run; the sign of the fitted steady-state gain and of the first-sample response.
3. The closed loop with the chosen model from that start, through the config.
"""

from __future__ import annotations

import itertools

import numpy as np

from experiments.app.build import build, run_config
from experiments.app.compose import compose_config
from experiments.app.models import user_identification
from nlgpc import HammersteinPlant
from nlgpc.identification import fit_structure, simulate_open_loop
from nlgpc.structure import ModelStructure

SEARCH = "hydra.searchpath=[file://experiments/examples/configs]"
TOL = 0.10  # a candidate within 10 % of the best free-run error is as good


def free_run_rms(s: ModelStructure, theta: np.ndarray, y: np.ndarray, u: np.ndarray) -> float:
    """RMS error of the fitted model simulated from rest on the input ``u`` alone."""
    A, Bs, _ = s.split(theta)
    model = HammersteinPlant(A, [list(b) for b in Bs], noise_var=0.0, samples=u.size + 1)
    with np.errstate(all="ignore"):
        y_sim = simulate_open_loop(model, u, np.random.default_rng(0))
    e = y_sim - y
    return float(np.sqrt(np.mean(e * e))) if np.all(np.isfinite(e)) else float("inf")


def main(overrides: tuple[str, ...] = ()) -> dict[str, object]:
    cfg = compose_config([SEARCH, "plant=vandevusse", *overrides])
    exp = build(cfg)
    y_id, u_id = user_identification(cfg, exp.plant)
    y_val, u_val = user_identification(cfg, build(cfg).plant, seed=1)  # another staircase
    rows = []
    for nA, deg, powers in itertools.product((1, 2), (0, 1), (1, 2, 3)):
        s = ModelStructure(nA=nA, nB=(deg,) * powers)
        theta = fit_structure(s, y_id, u_id)
        A, Bs, _ = s.split(theta)
        gain = float(np.sum(Bs[0]) / np.sum(A))  # dy/du at rest (u = 0 in deviation units)
        rms = free_run_rms(s, theta, y_val, u_val)
        rows.append((nA, deg, powers, s.n_params, rms, gain, float(Bs[0][0])))
    print("nA deg(B) powers params  free-run RMS  gain at rest  first-sample b1_0")
    for r in rows:
        print(
            f"{r[0]:>2} {r[1]:>6} {r[2]:>6} {r[3]:>6}  {r[4]:12.4g}  {r[5]:+12.4f}  {r[6]:+12.4f}"
        )
    best = min(r[4] for r in rows)  # the fewest parameters within TOL of the best score
    pick = min((r for r in rows if r[4] <= (1 + TOL) * best), key=lambda r: (r[3], r[4]))
    print(f"pick (fewest parameters within {TOL:.0%} of the best): nA={pick[0]}, "
          f"deg B={pick[1]}, {pick[2]} powers; gain sign {np.sign(pick[5]):+.0f}")  # fmt: skip
    start = [SEARCH, "plant=vandevusse", "estimator.start=identified", *overrides]
    _, row = run_config(compose_config(start))
    print(
        f"closed loop (the config's model, identified start): status {row['status']}, "
        f"IAE {row['iae']:.4g}, max |offset| {row['max_abs_offset']:.3g} "
        f"(limit {row['offset_threshold']:.3g}) mol/L"
    )
    return {"rows": rows, "pick": pick, "row": row}


if __name__ == "__main__":
    main()
