"""The batched closed loop (method §9 for S members at once) and its :class:`BatchResult`.

Sample t for every active member: the plant produces y(t); the estimator updates θ̂;
the controller computes u(t); u(t) is clipped and held. A member whose output leaves
the envelope, or whose numbers stop being finite, is frozen at that sample with the
single loop's reason; the others go on. Configurations the vectorised engine does not
cover (:func:`supports`: a plant or controller class of the user's own) run member by
member through :func:`~nlgpc.loop.run_closed_loop`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nlgpc.batch.control import FALLBACK_KINDS, TROUBLE, BatchGPC, BatchNLGPC, setpoints
from nlgpc.batch.estimation import DEAD_ZONE, BatchRLS
from nlgpc.batch.plants import BatchCSTR, batch_plant, regressor_batch
from nlgpc.controllers.gpc import GPC
from nlgpc.controllers.nlgpc import NLGPC
from nlgpc.estimation import RLSEstimator
from nlgpc.loop import Controller, Result, Scaling, check_loop_inputs, run_closed_loop
from nlgpc.plants.base import Plant
from nlgpc.plants.cstr import CSTRPlant
from nlgpc.plants.hammerstein import HammersteinPlant

Array = NDArray[np.float64]
_UNIT = Scaling()  # no scaling: controller units are plant units


@dataclass
class BatchResult:
    """S closed-loop runs of one structure; member i is ``member(i)``.

    Arrays have time on axis 0 and the members on the last axis; a member's
    samples from ``stop[i]`` on are NaN (it was frozen there).
    """

    w: Array  # (samples,) setpoint schedule, plant units
    y: Array  # (samples, S) plant units
    u: Array  # (samples, S) plant units
    x: Array  # (samples, S) controller units
    yhat: Array  # (samples, N2 − N1 + 1, S)
    theta: Array  # (samples, n_params, S)
    stop: NDArray[np.int64]  # (S,) samples each member ran
    reason: list[str]
    counters: dict[str, NDArray[np.int64]]  # name → (S,)
    param_names: list[str]
    horizon: tuple[int, int]
    bounds: tuple[float, float]
    d: int = 0
    preview: bool = True
    dead_zone: NDArray[np.bool_] | None = None  # (samples, S)
    true_theta: Array | None = None
    vectorised: bool = True  # False: run member by member (a configuration not covered)
    extra: dict[str, object] = field(default_factory=dict)

    @property
    def size(self) -> int:
        """Number of members S."""
        return int(self.stop.size)

    @property
    def samples(self) -> int:
        """Length of the setpoint schedule."""
        return int(self.w.size)

    @property
    def unstable(self) -> NDArray[np.bool_]:
        """Per member: the run was stopped before the end."""
        return self.stop < self.samples

    def member(self, i: int) -> Result:
        """Member i as the :class:`~nlgpc.loop.Result` of its single run."""
        n = int(self.stop[i])
        counters = {}
        for name, vals in self.counters.items():
            if name.startswith("fallback_") and vals[i] == 0:
                continue  # the single run lists only the kinds that occurred
            counters[name] = int(vals[i])
        return Result(
            t=np.arange(n),
            w=self.w[:n].copy(),
            y=self.y[:n, i].copy(),
            u=self.u[:n, i].copy(),
            x=self.x[:n, i].copy(),
            yhat=self.yhat[:n, :, i].copy(),
            theta=self.theta[:n, :, i].copy(),
            param_names=list(self.param_names),
            horizon=self.horizon,
            samples=self.samples,
            unstable=n < self.samples,
            unstable_at=n if n < self.samples else -1,
            reason=self.reason[i],
            counters=counters,
            true_theta=None if self.true_theta is None else self.true_theta.copy(),
            bounds=self.bounds,
            schedule=self.w.copy(),
            d=self.d,
            preview=self.preview,
            dead_zone=None if self.dead_zone is None else self.dead_zone[:n, i].copy(),
        )

    def members(self) -> list[Result]:
        """Every member's :class:`~nlgpc.loop.Result`, in order."""
        return [self.member(i) for i in range(self.size)]


def supports(controller: Controller, plant: Plant) -> str:
    """Why the vectorised engine does not cover this configuration, or ``""`` when it does."""
    if not isinstance(plant, HammersteinPlant | CSTRPlant):
        return f"plant {type(plant).__name__} has no batched form"
    if isinstance(controller, GPC | NLGPC):
        if controller.du_max is not None:
            return "a rate limit (du_max) runs the single controller's QP"
        if controller.tuning.Nu > 1:
            return "Nu > 1 runs the single controller's bounded least squares"
        return ""
    return f"controller {type(controller).__name__} has no batched form"


def run_batch(
    plant: Plant,
    controller: Controller,
    w: ArrayLike,
    *,
    rngs: Sequence[np.random.Generator],
    bounds: tuple[float, float],
    estimator: RLSEstimator | None = None,
    theta: ArrayLike | None = None,
    scaling: Scaling = _UNIT,
    u_init: float | None = None,
    y_init: float | None = None,
    true_theta: ArrayLike | None = None,
    lam: ArrayLike | None = None,
    forgetting: ArrayLike | None = None,
) -> BatchResult:
    """Run ``len(rngs)`` closed loops of one configuration at once.

    The arguments are those of :func:`~nlgpc.loop.run_closed_loop` (the single
    objects serve as templates and are not modified), with one Generator per member,
    plus optional per-member numeric tunings: ``lam`` (the controller's λ) and
    ``forgetting`` (the estimator's λ_f), each ``(S,)``.
    """
    S = len(rngs)
    if S < 1:
        raise ValueError("rngs: needs at least one Generator, got []")
    lam_a = _per_member("lam", lam, S, low=0.0)
    ff_a = _per_member("forgetting", forgetting, S, low=0.0, high=1.0)
    if ff_a is not None and np.any(ff_a <= 0):
        raise ValueError("forgetting: must be in (0, 1]")
    if (estimator is None) == (theta is None):
        raise ValueError("estimator: give exactly one of estimator (adaptive) or theta (fixed)")
    why = supports(controller, plant)
    if why:
        if lam_a is not None or ff_a is not None:
            raise ValueError(f"lam: per-member tunings need the vectorised engine ({why})")
        return _run_singly(
            plant, controller, w, rngs, bounds, estimator, theta, scaling, u_init, y_init,
            true_theta,
        )  # fmt: skip
    return _run_vectorised(
        plant, controller, w, rngs, bounds, estimator, theta, scaling, u_init, y_init,
        true_theta, lam_a, ff_a,
    )  # fmt: skip


def _per_member(
    name: str, v: ArrayLike | None, S: int, *, low: float, high: float | None = None
) -> Array | None:
    if v is None:
        return None
    a = np.asarray(v, dtype=float)
    if a.shape != (S,) or not np.all(np.isfinite(a)) or np.any(a < low):
        raise ValueError(f"{name}: must be {S} finite numbers >= {low:g}, one per member")
    if high is not None and np.any(a > high):
        raise ValueError(f"{name}: must be <= {high:g}")
    return a


def _run_singly(
    plant, controller, w, rngs, bounds, estimator, theta, scaling, u_init, y_init, true_theta
) -> BatchResult:  # type: ignore[no-untyped-def]
    """Member by member through the single loop, stacked (NaN after each member's stop)."""
    results = [
        run_closed_loop(
            plant,
            controller,
            w,
            rng=rng,
            bounds=bounds,
            estimator=estimator,
            theta=theta,
            scaling=scaling,
            u_init=u_init,
            y_init=y_init,
            true_theta=true_theta,
        )
        for rng in rngs
    ]
    r0 = results[0]
    n, S = r0.samples, len(results)

    def stack(get, shape):  # type: ignore[no-untyped-def]
        out = np.full((n, *shape, S), np.nan)
        for i, r in enumerate(results):
            out[: r.y.size, ..., i] = get(r)
        return out

    names = sorted({k for r in results for k in r.counters})
    counters = {k: np.array([r.counters.get(k, 0) for r in results]) for k in names}
    dz = None
    if r0.dead_zone is not None:
        dz = np.zeros((n, S), dtype=bool)
        for i, r in enumerate(results):
            dz[: r.y.size, i] = r.dead_zone  # type: ignore[assignment]
    return BatchResult(
        w=np.asarray(r0.schedule, dtype=float),
        y=stack(lambda r: r.y, ()),
        u=stack(lambda r: r.u, ()),
        x=stack(lambda r: r.x, ()),
        yhat=stack(lambda r: r.yhat, (r0.yhat.shape[1],)),
        theta=stack(lambda r: r.theta, (r0.theta.shape[1],)),
        stop=np.array([r.y.size for r in results]),
        reason=[r.reason for r in results],
        counters=counters,
        param_names=r0.param_names,
        horizon=r0.horizon,
        bounds=r0.bounds,
        d=r0.d,
        preview=r0.preview,
        dead_zone=dz,
        true_theta=r0.true_theta,
        vectorised=False,
    )


def _run_vectorised(
    plant,
    controller,
    w,
    rngs,
    bounds,
    estimator,
    theta,
    scaling,
    u_init,
    y_init,
    true_theta,
    lam,
    forgetting,
) -> BatchResult:  # type: ignore[no-untyped-def]
    S = len(rngs)
    w, (lo, hi), (b_lo, b_hi) = check_loop_inputs(controller, w, bounds, scaling)
    s = controller.structure
    npar = s.n_params
    if estimator is not None and estimator.n_params != npar:
        raise ValueError(
            f"estimator: must estimate the controller's {npar} parameters, got {estimator.n_params}"
        )
    th_fixed = None if theta is None else np.asarray(theta, dtype=float)
    if th_fixed is not None and (th_fixed.shape != (npar,) or not np.all(np.isfinite(th_fixed))):
        raise ValueError(
            f"theta: must be {npar} finite numbers for the structure, got {th_fixed.tolist()}"
        )
    n = w.size
    w_c = scaling.y_to(w)
    bp = batch_plant(plant, n)
    y0 = bp.reset(rngs)
    if u_init is None:
        u_init = float(getattr(plant, "u_rest", 0.0))
    if y_init is None:
        y_init = float(plant.y_rest)  # type: ignore[attr-defined]  # both batched plants have it
    pad = controller.pad_needed
    L = pad + n + 1
    Hy = np.full((L, S), float(scaling.y_to(y_init)))
    Hu = np.full((L, S), float(scaling.u_to(u_init)))
    HX = np.zeros((L, S))
    tn = controller.tuning
    if isinstance(controller, NLGPC):
        ctl: BatchNLGPC | BatchGPC = BatchNLGPC(controller, S, float(Hy[0, 0]), lam)
    else:
        ctl = BatchGPC(controller, S, lam)
    est = None if estimator is None else BatchRLS(estimator, S, forgetting)
    th_b = None if th_fixed is None else np.repeat(th_fixed[:, None], S, axis=1)
    nh = tn.N2 - tn.N1 + 1
    Y = np.full((n, S), np.nan)
    U = np.full((n, S), np.nan)
    X = np.full((n, S), np.nan)
    YH = np.full((n, nh, S), np.nan)
    TH = np.full((n, npar, S), np.nan)
    DZ = np.zeros((n, S), dtype=bool)
    phi = np.empty((npar, S))
    stop = np.full(S, n, dtype=np.int64)
    reason = [""] * S
    active = np.ones(S, dtype=bool)
    n_sat = np.zeros(S, dtype=np.int64)
    n_clip = np.zeros(S, dtype=np.int64)
    n_fb = np.zeros((len(FALLBACK_KINDS), S), dtype=np.int64)
    env_lo, env_hi = plant.envelope
    d = s.d
    u_phys = np.full(S, float(u_init))
    cstr = isinstance(bp, BatchCSTR)

    def freeze(mask: NDArray[np.bool_], t: int, why: Sequence[str]) -> None:
        for i, msg in zip(np.flatnonzero(mask), why, strict=True):
            stop[i] = t
            reason[i] = msg
        active[mask] = False

    with np.errstate(all="ignore"):
        for t in range(n):
            if t == 0:
                y = y0
            else:
                if cstr:
                    rej = active & ~(np.isfinite(u_phys) & (u_phys >= 0.0))
                    if rej.any():
                        bad_u = u_phys[rej]
                        freeze(
                            rej,
                            t,
                            [
                                f"the plant rejected the input {v:.6g}: "
                                f"u: must be in [0, inf], got {v:g}"
                                for v in bad_u
                            ],
                        )
                y = bp.step(u_phys)
            out = active & ~(np.isfinite(y) & (y >= env_lo) & (y <= env_hi))
            if out.any():
                freeze(
                    out,
                    t,
                    [f"output {v:.6g} left the envelope [{env_lo:g}, {env_hi:g}]" for v in y[out]],
                )
            if not active.any():
                break
            k = pad + t
            Hy[k] = (y - scaling.y_offset) / scaling.y_scale
            if est is not None:
                regressor_batch(s, Hy, Hu, k, phi)
                status = est.update(phi, Hy[k], Hu[k - d - 1] - Hu[k - d - 2], active)
                DZ[t] = status == DEAD_ZONE
                th = est.theta
                bad_phi = active & ~np.isfinite(phi).all(axis=0)
                if bad_phi.any():
                    freeze(bad_phi, t, [TROUBLE[2]] * int(bad_phi.sum()))
            else:
                th = th_b
            st = ctl.step(t, k, th, setpoints(w_c, t, tn), Hy, Hu, HX, active)
            bad = active & (st.trouble > 0)
            if bad.any():
                freeze(bad, t, [TROUBLE[c - 1] for c in st.trouble[bad]])
            u_c = np.minimum(np.maximum(st.u, b_lo), b_hi)
            Hu[k] = u_c
            u_phys = u_c * scaling.u_scale + scaling.u_offset
            a = active
            n_sat += a & ((u_c <= b_lo) | (u_c >= b_hi))
            n_clip += a & st.clipped
            for j in range(len(FALLBACK_KINDS)):
                n_fb[j] += a & (st.fallback == j + 1)
            Y[t] = np.where(a, y, np.nan)
            U[t] = np.where(a, u_phys, np.nan)
            X[t] = np.where(a, HX[k], np.nan)
            YH[t] = np.where(a, st.yhat, np.nan)
            TH[t] = np.where(a, th, np.nan)
            DZ[t] &= a
    counters: dict[str, NDArray[np.int64]] = {
        "x_clips": n_clip,
        "fallbacks": n_fb.sum(axis=0),
        "saturated": n_sat,
    }
    if isinstance(controller, NLGPC):
        for j, kind in enumerate(FALLBACK_KINDS):
            counters[f"fallback_{kind}"] = n_fb[j]
    if est is not None:
        counters.update(
            updates=est.n_updates,
            dead_zone_skips=est.n_dead_zone,
            rejected_updates=est.n_rejected,
        )
        for i in range(S):
            if est.trouble[i] and not reason[i]:
                reason[i] = f"estimator: {est.trouble[i]}"
    return BatchResult(
        w=w.copy(),
        y=Y,
        u=U,
        x=X,
        yhat=YH,
        theta=TH,
        stop=stop,
        reason=reason,
        counters=counters,
        param_names=s.param_names,
        horizon=(tn.N1, tn.N2),
        bounds=(lo, hi),
        d=s.d,
        preview=tn.preview,
        dead_zone=None if est is None else DZ,
        true_theta=None if true_theta is None else np.asarray(true_theta, dtype=float),
    )
