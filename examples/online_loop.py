"""A user's own loop: NLGPC on a plant the project does not ship, one call per sample.

    python examples/online_loop.py

The plant is a gravity-drained tank, ``A dh/dt = q − k √h`` (level h in m, inflow q
in m³/min), simulated here as the user's process would be measured. The script

1. runs a short open-loop identification (a random staircase of inflows) and fits
   the controller's model y + a1 y(t−1) = b1 u(t−1) + b2 u²(t−1) to it, in deviation
   variables around the rest (the estimator's start, sign of b̂ included);
2. drives the tank with :class:`nlgpc.OnlineController` for 150 samples, saves the
   controller's state to JSON, restores it and runs 150 samples more;
3. prints the offset at the end of each setpoint level and the estimator's health.

Docs: docs/online.md.
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

from nlgpc import NLGPC, Inverter, OnlineController, RLSEstimator, Scaling, Tuning
from nlgpc.identification import fit_structure, identification_input
from nlgpc.structure import ModelStructure


class Tank:
    """``area dh/dt = q − k √h``, Euler sub-steps; h measured with a little noise."""

    envelope = (0.0, 5.0)

    def __init__(self, k: float = 0.5, area: float = 2.0, Ts: float = 0.5, noise: float = 1e-3):
        self.k, self.area, self.Ts, self.noise = k, area, Ts, noise
        self.u_rest = 0.8
        self.y_rest = (self.u_rest / k) ** 2
        self.h = self.y_rest
        self.rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> float:
        self.h, self.rng = self.y_rest, rng
        return self.measure()

    def step(self, q: float) -> float:
        for _ in range(20):
            self.h = max(self.h + self.Ts / 20 * (q - self.k * math.sqrt(self.h)) / self.area, 0.0)
        return self.measure()

    def measure(self) -> float:
        return self.h + self.noise * float(self.rng.standard_normal())


def main() -> dict[str, float]:
    tank = Tank()
    bounds = (0.0, 2.0)  # inflow, m³/min
    scaling = Scaling(y_offset=tank.y_rest, y_scale=1.0, u_offset=tank.u_rest, u_scale=1.0)
    s = ModelStructure(nA=1, nB=(0, 0))  # y + a1 y(t−1) = b1 u(t−1) + b2 u²(t−1)

    # 1. identification: 300 samples of a random staircase, in deviation variables
    rng = np.random.default_rng(1)
    u_id = identification_input(rng, 300, *bounds)
    y_id = np.empty(u_id.size)
    y_id[0] = tank.reset(rng)
    for t in range(1, u_id.size):
        y_id[t] = tank.step(float(u_id[t - 1]))
    theta0 = fit_structure(s, scaling.y_to(y_id), scaling.u_to(u_id))
    gain = float(theta0[1] / (1 + theta0[0]))  # steady-state dy/du at rest (u = 0 here)
    print(f"identified θ0 = {np.round(theta0, 4).tolist()}, gain at rest {gain:+.3f}")

    # 2. the controller: NLGPC, Table 1's tuning, the gain's sign for the x → u rule
    c_bounds = tuple(sorted(float(v) for v in scaling.u_to(bounds)))
    nlgpc = NLGPC(s, Tuning(lam=1e-3), Inverter(c_bounds, gain_sign=math.copysign(1.0, gain)))
    args = {
        "bounds": bounds,
        "estimator": RLSEstimator(theta0, P0=10.0),
        "scaling": scaling,
        "u_init": tank.u_rest,
        "y_init": tank.y_rest,
        "envelope": tank.envelope,
    }
    ctl = OnlineController(nlgpc, **args)
    levels = [3.0, 2.0, 3.5, 2.5, 3.0, 2.0]
    w = np.repeat(levels, 50)
    y = tank.reset(np.random.default_rng(2))
    ys = []
    with tempfile.TemporaryDirectory() as tmp:
        for t in range(w.size):
            if t == 150:  # save, restore, go on: the same controller
                path = Path(tmp) / "controller.json"
                ctl.save(path)
                ctl = OnlineController.load(path, nlgpc, **args)
                saved = len(json.loads(path.read_text())["log"])
                print(f"saved and restored at t = {t}: {saved} samples")
            if t:
                y = tank.step(ctl.u)
            ctl.step(y, w[t])
            ys.append(y)
    ys = np.array(ys)
    offsets = [abs(float(np.mean(ys[i * 50 + 40 : i * 50 + 50])) - v) for i, v in enumerate(levels)]
    out = {
        "max_offset": max(offsets),
        "trace_P": float(np.trace(ctl.covariance)),
        "cond_P": float(np.linalg.cond(ctl.covariance)),
        "updates": ctl.counters["updates"],
    }
    print(
        f"offsets at the end of each level: {np.round(offsets, 4).tolist()} m; "
        f"estimator: {ctl.counters}, trace P {out['trace_P']:.3g}, cond P {out['cond_P']:.3g}"
    )
    return out


if __name__ == "__main__":
    sys.exit(0 if main()["max_offset"] < 0.02 else 1)
