"""In-process closed-loop simulator: stabilizer + tracker + plant at the control period.

No middleware. This is the reference the node graph is compared against
(lockstep runs must equal it to 1e-9), and the engine of the experiments.

One sample k (stamp k dt), exactly as the node graph runs it, with the
nodes' own per-sample classes (``SampledStabilizer``, ``SampledTracker``):

1. measure x_k, v_k (the plant state after k steps);
2. stabilizer: v_d, vdot_d = stabilizer(t_k, x_k, v_k);
3. tracker: F_k = tracker(v_k, v_d, vdot_d) (frozen adaptation if the
   previous command saturated);
4. actuators: T_k = B(x_k)^-1 F_k, clipped to the effort limit;
5. plant: (x_{k+1}, v_{k+1}) = plant.step(x_k, v_k, T_k, dt) with T_k held
   (and the disturbance of period k held).

Steps 2-4 are the nodes' per-sample code; a state the stabilizer node would
answer with ``STATUS_SINGULAR`` (brake to rest) raises here instead
(:class:`SingularStateError`): a run that reaches the singular set is a failed
run, not one to simulate on.

``tracker="kinematic_ideal"`` replaces 3-5 by v = v_d realised instantly
(the limit of what any tracker can do).

Batches (:func:`~nh_experiments.batch.simulate_batch`) run the same sample order on B starts at
once, with three differences that do not exist for one start:

* tracker gains and the ball radius eps may vary per start
  (:class:`PerStart`, :meth:`~nh_adaptive_tracker.tracker.AdaptiveTracker.per_start`);
  saturation, freeze and the non-finite guard act per start;
* the disturbance, if any, is drawn from one seeded stream per start
  (:class:`~nh_plant.disturbance.KeyedGaussianDisturbance`), so a start sees
  the same disturbance whatever batch it is in;
* ``on_singular="freeze"`` stops a start that comes within
  :data:`~nh_experiments.freeze_guard.FREEZE_MARGIN` of its chart's singular set, whose plant step
  fails, whose stabilizer or tracker output is not finite or whose state goes further
  than :data:`~nh_experiments.freeze_guard.DIVERGED_DISTANCE` from the goal (the loop diverged):
  its state is held from then on, its time is reported in
  ``SimResult.failed_at``, and the other starts go on.  (The default,
  ``"raise"``, raises like :func:`simulate`.)

Every run also accumulates, at every sample (independent of
``record_every``), the peak ``|F|``, peak ``|T|`` and RMS ``T`` per component.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from nh_adaptive_tracker.sampled import CommandSample, SampledTracker
from nh_adaptive_tracker.tracker import AdaptiveTracker, TrackerGains, make_tracker
from nh_kinematic_stabilizer.laws import default_law_name, make_law
from nh_kinematic_stabilizer.polar import PolarMoveToPose
from nh_kinematic_stabilizer.sampled import (
    STATUS_INVALID_STATE,
    STATUS_OK,
    STATUS_SINGULAR,
    DesiredSample,
    SampledStabilizer,
)
from nh_kinematic_stabilizer.stabilizer import KinematicStabilizer
from nh_kinematics.errors import NhInputError, SingularStateError, check_numbers
from nh_plant.disturbance import KeyedGaussianDisturbance, PeriodicGaussianDisturbance
from nh_plant.dynamics import make_plant

from nh_kinematics import KinematicSystem, make_system

from .freeze_guard import FreezeGuard

TRACKER_CHOICES = ("adaptive", "proportional", "computed_torque", "kinematic_ideal")
STABILIZER_CHOICES = ("chained", "polar")
ENGINE_CHOICES = ("numpy", "compiled")


@dataclass
class ClosedLoopConfig:
    """Everything that defines one closed-loop run (seeded, deterministic)."""

    system: str
    x0: np.ndarray
    t_final: float = 60.0
    dt: float = 0.002
    substeps: int = 4
    gains: TrackerGains = field(default_factory=TrackerGains)
    eps: float = 1e-3
    law: str | None = None  # stabilizer law; None -> default for the system
    law_params: dict = field(default_factory=dict)
    time_scale: float = 1.0  # stabilizer time scale a: w_s(t, z) = a w(a t, z)
    tracker: str = "adaptive"
    goal: np.ndarray | None = None
    plant_params: Any = None  # true parameters (None -> paper's; dict or params dataclass)
    # what a computed-torque tracker is told: dict or params dataclass (-> make_plant),
    # or any object with reduced_model(x, v) -> (H, c, G)
    model_params: Any = None
    effort_limit: float | None = None
    # Disturbance (two-wheel, car: world-frame force on the axle; hopping, space: on the
    # efforts): bias per component and noise std, resampled every period, seeded.
    disturbance_bias: float = 0.0
    disturbance_std: float = 0.0
    seed: int = 0
    record_every: int = 1
    # "chained": KinematicStabilizer(law); "polar": PolarMoveToPose (two_wheel only)
    stabilizer: str = "chained"
    stabilizer_params: dict = field(default_factory=dict)
    # how simulate_batch runs it: "numpy" (the reference) or "compiled" (numba, an optional
    # extra; 5-15x faster at batch 1000); the results agree to rounding
    engine: str = "numpy"

    def __post_init__(self) -> None:
        self.x0 = np.asarray(self.x0, dtype=float)
        if self.tracker not in TRACKER_CHOICES:
            raise NhInputError(
                f"unknown tracker {self.tracker!r}; expected one of {TRACKER_CHOICES}"
            )
        if self.stabilizer not in STABILIZER_CHOICES:
            raise NhInputError(
                f"unknown stabilizer {self.stabilizer!r}; expected one of {STABILIZER_CHOICES}"
            )
        if not (self.t_final > 0 and self.dt > 0 and self.substeps >= 1):
            raise NhInputError(
                f"t_final={self.t_final}, dt={self.dt}, substeps={self.substeps} must be positive"
            )
        if self.engine not in ENGINE_CHOICES:
            raise NhInputError(f"engine={self.engine!r}: expected one of {ENGINE_CHOICES}")
        if self.record_every < 1:
            raise NhInputError(f"record_every={self.record_every} must be >= 1")

    @property
    def steps(self) -> int:
        return int(round(self.t_final / self.dt))


@dataclass(frozen=True)
class PerStart:
    """Parameters that differ across the starts of one batch (each None or shape [B]).

    None means "the config's value".  ``noise_key`` names each start's
    disturbance stream (default 0..B-1): equal keys, equal disturbance.
    """

    k: np.ndarray | None = None
    sigma: np.ndarray | None = None
    beta: np.ndarray | None = None
    eps: np.ndarray | None = None
    disturbance_bias: np.ndarray | None = None
    disturbance_std: np.ndarray | None = None
    noise_key: np.ndarray | None = None

    def merged(self, other: PerStart) -> PerStart:
        """``other``'s entries where they are set, ours elsewhere."""
        return PerStart(**{
            f.name: getattr(other, f.name) if getattr(other, f.name) is not None
            else getattr(self, f.name)
            for f in fields(self)
        })

    @property
    def has_gains(self) -> bool:
        return any(a is not None for a in (self.k, self.sigma, self.beta))


@dataclass
class SimResult:
    """Time series of one run (or of a batch: arrays get a batch axis after time)."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    v_d: np.ndarray
    vdot_d: np.ndarray
    rho: np.ndarray
    z: np.ndarray
    force: np.ndarray
    effort: np.ndarray
    adaptive_norms: np.ndarray  # (|f|, |A|_F, |B|_F) per sample ([n_rec, (B,) 3])
    saturated: np.ndarray
    x_final: np.ndarray
    v_final: np.ndarray
    force_peak: np.ndarray  # [..., r] max over all samples of |F_i| (0: kinematic ideal)
    effort_peak: np.ndarray  # [..., p] max over all samples of |T_j|
    effort_rms: np.ndarray  # [..., p] sqrt(mean over samples of T_j^2)
    failed_at: np.ndarray  # [...] time a start left the chart ("freeze" mode); inf: never
    config: ClosedLoopConfig

    @property
    def tracking_error(self) -> np.ndarray:
        return self.v_d - self.v


def _make_stabilizer(
    c: ClosedLoopConfig, system: KinematicSystem
) -> KinematicStabilizer | PolarMoveToPose:
    """The config's stabilizer: the chained-form law (default) or the polar baseline."""
    if c.stabilizer == "polar":
        if c.law is not None or c.law_params or c.time_scale != 1.0:
            raise NhInputError("the polar stabilizer takes stabilizer_params, not law/time_scale")
        return PolarMoveToPose(system, eps=c.eps, **c.stabilizer_params)
    law = c.law
    if c.law_params:
        law = make_law(c.law or default_law_name(system.chained_dim), **c.law_params)
    return KinematicStabilizer(system, law=law, eps=c.eps, time_scale=c.time_scale,
                               **c.stabilizer_params)


class ClosedLoop:
    """The three blocks of the paper wired in-process, for one state or a batch."""

    def __init__(
        self,
        config: ClosedLoopConfig,
        batch_shape: tuple[int, ...] = (),
        per_start_params: PerStart | None = None,
    ) -> None:
        c = config
        ps = per_start_params or PerStart()
        if len(batch_shape) > 1:
            raise NhInputError(f"batch_shape={batch_shape}: only one batch axis is supported")
        batch = batch_shape[0] if batch_shape else 0
        if per_start_params is not None and not batch_shape:
            raise NhInputError("per-start parameters need a batch run")
        self.config = c
        self.batch_shape = tuple(batch_shape)
        self.system = make_system(c.system, goal=c.goal)
        self.plant = make_plant(c.system, params=c.plant_params, effort_limit=c.effort_limit)
        self.stabilizer = _make_stabilizer(c, self.system)
        if ps.eps is not None:
            # compute() uses eps only elementwise (ball test, smoothstep), so an
            # array [B] gives each start its own ball.
            self.stabilizer.eps = check_numbers("per-start eps", ps.eps, batch)
        model = None
        if c.tracker == "computed_torque":
            model = c.model_params  # an object with reduced_model(x, v) is used as is
            if not hasattr(model, "reduced_model"):
                model = make_plant(c.system, params=c.model_params)
        self.tracker = None
        if c.tracker == "adaptive" and batch_shape:
            g = c.gains
            self.tracker = AdaptiveTracker.per_start(
                self.system.r,
                g.k if ps.k is None else ps.k,
                g.sigma if ps.sigma is None else ps.sigma,
                g.beta if ps.beta is None else ps.beta,
                c.dt,
                batch,
            )
        elif c.tracker != "kinematic_ideal":
            if ps.has_gains:
                raise NhInputError(f"per-start gains need the adaptive tracker, not {c.tracker}")
            self.tracker = make_tracker(
                c.tracker, self.system.r, c.gains, c.dt, model=model, batch_shape=batch_shape
            )
        self.disturbance: PeriodicGaussianDisturbance | KeyedGaussianDisturbance | None = None
        bias = c.disturbance_bias if ps.disturbance_bias is None else ps.disturbance_bias
        std = c.disturbance_std if ps.disturbance_std is None else ps.disturbance_std
        if np.any(bias) or np.any(std):
            if batch_shape:
                self.disturbance = KeyedGaussianDisturbance(
                    check_numbers("per-start disturbance_bias", bias, batch, ">= 0"),
                    check_numbers("per-start disturbance_std", std, batch, ">= 0"),
                    batch, seed=c.seed, keys=ps.noise_key,
                )
            else:
                self.disturbance = PeriodicGaussianDisturbance(
                    bias, std, period=c.dt, seed=c.seed, batch_shape=batch_shape
                )
        # the nodes' per-sample code around the cores; samples stamped as the plant does
        self.dt_ns = int(round(c.dt * 1e9))
        self.sampled_stabilizer = SampledStabilizer(self.stabilizer)
        self.sampled_tracker = None if self.tracker is None else SampledTracker(
            self.system, self.tracker, c.effort_limit, with_norms=False)
        #: hook of a batch run in freeze mode: mask of starts whose v_d was not finite
        #: (None: such a start fails the run)
        self.on_invalid: Callable[[np.ndarray], None] | None = None

    def control(self, k: int, x: np.ndarray, v: np.ndarray
                ) -> tuple[DesiredSample, CommandSample | None]:
        """Steps 2-4 of sample k: the stabilizer's and the tracker's output."""
        stamp = k * self.dt_ns
        desired = self.sampled_stabilizer.step(stamp, x, v)
        status = desired.status
        if not np.ndim(status):
            if status != STATUS_OK:
                error = SingularStateError if status == STATUS_SINGULAR else NhInputError
                raise error(f"sample {k}: {desired.reason}")
        elif desired.reason:  # some start's v_d was not finite (zeroed by the stabilizer)
            if self.on_invalid is None:
                raise NhInputError(f"sample {k}: {desired.reason}")
            self.on_invalid(status == STATUS_INVALID_STATE)
        if self.sampled_tracker is None:
            return desired, None
        return desired, self.sampled_tracker.step(stamp, x, v, desired.v_d, desired.vdot_d)

    def advance(self, k: int, x: np.ndarray, v: np.ndarray, T, v_d: np.ndarray,
                index: slice | None = None):
        """Step 5: the plant (or the kinematic ideal) over control period k.

        ``index`` selects the starts of a batch that x, v, T hold (the
        disturbance of period k is taken for them).
        """
        c = self.config
        if self.tracker is None:
            return self._kinematic_step(x, v_d), v_d
        d = self.disturbance.value(k) if self.disturbance is not None else None
        if d is not None and index is not None:
            d = d[index]
        return self.plant.step(x, v, T, dt=c.dt, substeps=c.substeps, disturbance=d)

    def _kinematic_step(self, x: np.ndarray, v_d: np.ndarray) -> np.ndarray:
        """RK4 of xdot = R(x) v_d with v_d held over the period (velocity realised exactly)."""
        c = self.config
        h = c.dt / c.substeps
        R = self.plant.constraint_map

        def f(y):
            return np.einsum("...ij,...j->...i", R(y), v_d)

        for _ in range(c.substeps):
            k1 = f(x)
            k2 = f(x + 0.5 * h * k1)
            k3 = f(x + 0.5 * h * k2)
            k4 = f(x + h * k3)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x


def simulate(config: ClosedLoopConfig) -> SimResult:
    """Run one closed loop from config.x0 (at rest) and return its time series."""
    return _run(config, np.asarray(config.x0, dtype=float), batch_shape=())


def simulate_batch_numpy(config: ClosedLoopConfig, x0s: np.ndarray,
                         per_start_params: PerStart | None, freeze: bool) -> SimResult:
    """:func:`~nh_experiments.batch.simulate_batch` on the numpy engine (its arguments
    checked there): the loop of this module over the batch axis."""
    return _run(config, x0s, batch_shape=x0s.shape[:1], per_start_params=per_start_params,
                freeze=freeze)


class _Stats:
    """Running peak |F|, peak |T| and sum of T^2 over the samples of live starts."""

    def __init__(self, batch_shape: tuple[int, ...], r: int, p: int) -> None:
        self.force_peak = np.zeros((*batch_shape, r))
        self.effort_peak = np.zeros((*batch_shape, p))
        self.effort_sq = np.zeros((*batch_shape, p))
        self.count = np.zeros(batch_shape)

    def add(self, F: np.ndarray, T: np.ndarray, alive: np.ndarray | None) -> None:
        aF, aT = np.abs(F), np.abs(T)
        sq = T * T
        if alive is not None:
            m = alive[..., None]
            aF, aT, sq = np.where(m, aF, 0.0), np.where(m, aT, 0.0), np.where(m, sq, 0.0)
            self.count += alive
        else:
            self.count += 1.0
        np.maximum(self.force_peak, aF, out=self.force_peak)
        np.maximum(self.effort_peak, aT, out=self.effort_peak)
        self.effort_sq += sq

    def rms(self) -> np.ndarray:
        return effort_rms(self.effort_sq, self.count)


def effort_rms(effort_sq: np.ndarray, count: np.ndarray) -> np.ndarray:
    """RMS effort per component from the sum of T^2 [..., p] over ``count`` [...] samples."""
    return np.sqrt(effort_sq / np.maximum(count, 1.0)[..., None])


def _run(
    config: ClosedLoopConfig,
    x0: np.ndarray,
    batch_shape: tuple[int, ...],
    per_start_params: PerStart | None = None,
    freeze: bool = False,
) -> SimResult:
    loop = ClosedLoop(config, batch_shape=batch_shape, per_start_params=per_start_params)
    system = loop.system
    x = x0.copy()
    system.check_state(x)
    v = np.zeros((*batch_shape, system.r))
    n_rec = config.steps // config.record_every + 1
    shape = (n_rec, *batch_shape)
    batched = bool(batch_shape)
    rec = {
        "t": np.zeros(n_rec),
        "x": np.zeros((*shape, system.n)),
        "v": np.zeros((*shape, system.r)),
        "v_d": np.zeros((*shape, system.r)),
        "vdot_d": np.zeros((*shape, system.r)),
        "rho": np.zeros(shape),
        "z": np.zeros((*shape, system.chained_dim)),
        "force": np.zeros((*shape, system.r)),
        "effort": np.zeros((*shape, system.p)),
        "adaptive_norms": np.zeros((*shape, 3) if batched else (n_rec, 3)),
        "saturated": np.zeros(shape, dtype=bool),
    }
    stats = _Stats(batch_shape, system.r, system.p)
    guard = FreezeGuard(loop, x) if freeze else None
    # in freeze mode a diverging start may overflow before the guard sees it
    with np.errstate(all="ignore") if freeze else contextlib.nullcontext():
        return _loop(config, loop, x, v, rec, stats, guard, batch_shape)


def _loop(
    config: ClosedLoopConfig,
    loop: ClosedLoop,
    x: np.ndarray,
    v: np.ndarray,
    rec: dict[str, np.ndarray],
    stats: _Stats,
    guard: FreezeGuard | None,
    batch_shape: tuple[int, ...],
) -> SimResult:
    """The sample loop of :func:`_run`, in the order of the module docstring."""
    every = config.record_every
    batched = bool(batch_shape)
    for k in range(config.steps + 1):
        t = k * config.dt
        xs, vs = (x, v) if guard is None else guard.before(k, t, x, v)
        out, cmd = loop.control(k, xs, vs)
        F = T = None
        if cmd is not None:
            F, T = (cmd.force, cmd.effort) if guard is None else guard.after(cmd)
            stats.add(F, T, None if guard is None or guard.all_alive else guard.alive)
        if k % every == 0:
            i = k // every
            rec["t"][i] = t
            if guard is None:
                rec["x"][i], rec["v"][i] = x, v
                rec["v_d"][i], rec["vdot_d"][i] = out.v_d, out.vdot_d
                rec["rho"][i], rec["z"][i] = out.rho, out.z
            else:
                guard.record(rec, i, x, v, out)
            if cmd is not None:
                rec["force"][i], rec["effort"][i] = F, T
                rec["saturated"][i] = cmd.saturated
                norms = loop.tracker.norms()  # recorded samples only (cheaper)
                rec["adaptive_norms"][i] = np.stack(np.broadcast_arrays(*norms), axis=-1) \
                    if batched else norms
        if k == config.steps:
            break
        if guard is None:
            x, v = loop.advance(k, x, v, T, out.v_d)
        else:
            x, v = guard.advance(k, t, x, v, xs, vs, T, out.v_d)
    failed = guard.failed_at if guard is not None else np.full(batch_shape, math.inf)
    return SimResult(**rec, x_final=x, v_final=v, force_peak=stats.force_peak,
                     effort_peak=stats.effort_peak, effort_rms=stats.rms(), failed_at=failed,
                     config=config)
