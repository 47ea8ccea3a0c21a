"""In-process closed-loop simulator: stabilizer + tracker + plant at the control period.

No middleware. This is the reference the node graph is compared against
(lockstep runs must equal it to 1e-9), and the engine of the experiments.

One sample k (t_k = k dt), exactly as the node graph runs it:

1. measure x_k, v_k (the plant state after k steps);
2. stabilizer: v_d, vdot_d = stabilizer(t_k, x_k, v_k);
3. tracker: F_k = tracker(v_k, v_d, vdot_d) (frozen adaptation if the
   previous command saturated);
4. actuators: T_k = B(x_k)^-1 F_k, clipped to the effort limit;
5. plant: (x_{k+1}, v_{k+1}) = plant.step(x_k, v_k, T_k, dt) with T_k held.

``tracker="kinematic_ideal"`` replaces 3-5 by v = v_d realised instantly
(the limit of what any tracker can do).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nh_adaptive_tracker.tracker import TrackerGains, make_tracker
from nh_kinematic_stabilizer.laws import default_law_name, make_law
from nh_kinematic_stabilizer.stabilizer import KinematicStabilizer
from nh_kinematics import make_system
from nh_kinematics.errors import NhInputError
from nh_plant.disturbance import PeriodicGaussianDisturbance
from nh_plant.dynamics import make_plant

TRACKER_CHOICES = ("adaptive", "proportional", "computed_torque", "kinematic_ideal")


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
    plant_params: dict | None = None  # true parameters (None -> paper's)
    model_params: dict | None = None  # what a computed-torque tracker is told
    effort_limit: float | None = None
    # Two-wheel disturbance (world-frame forces): bias per axis and noise std, seeded.
    disturbance_bias: float = 0.0
    disturbance_std: float = 0.0
    seed: int = 0
    record_every: int = 1

    def __post_init__(self) -> None:
        self.x0 = np.asarray(self.x0, dtype=float)
        if self.tracker not in TRACKER_CHOICES:
            raise NhInputError(f"unknown tracker {self.tracker!r}; expected one of {TRACKER_CHOICES}")
        if not (self.t_final > 0 and self.dt > 0 and self.substeps >= 1):
            raise NhInputError(
                f"t_final={self.t_final}, dt={self.dt}, substeps={self.substeps} must be positive"
            )
        if self.record_every < 1:
            raise NhInputError(f"record_every={self.record_every} must be >= 1")

    @property
    def steps(self) -> int:
        return int(round(self.t_final / self.dt))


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
    adaptive_norms: np.ndarray  # (|f|, |A|_F, |B|_F) per sample (unbatched runs)
    saturated: np.ndarray
    x_final: np.ndarray
    v_final: np.ndarray
    config: ClosedLoopConfig

    @property
    def tracking_error(self) -> np.ndarray:
        return self.v_d - self.v


class ClosedLoop:
    """The three blocks of the paper wired in-process, for one state or a batch."""

    def __init__(self, config: ClosedLoopConfig, batch_shape: tuple[int, ...] = ()) -> None:
        c = config
        self.config = c
        self.system = make_system(c.system, goal=c.goal)
        self.plant = make_plant(c.system, params=c.plant_params, effort_limit=c.effort_limit)
        law = c.law
        if c.law_params:
            law = make_law(c.law or default_law_name(self.system.chained_dim), **c.law_params)
        self.stabilizer = KinematicStabilizer(self.system, law=law, eps=c.eps,
                                              time_scale=c.time_scale)
        model = None
        if c.tracker == "computed_torque":
            model = make_plant(c.system, params=c.model_params)
        self.tracker = None
        if c.tracker != "kinematic_ideal":
            self.tracker = make_tracker(
                c.tracker, self.system.r, c.gains, c.dt, model=model, batch_shape=batch_shape
            )
        self.disturbance = None
        if c.disturbance_bias or c.disturbance_std:
            self.disturbance = PeriodicGaussianDisturbance(
                c.disturbance_bias, c.disturbance_std, period=c.dt, seed=c.seed,
                batch_shape=batch_shape,
            )
        self._saturated = np.zeros(batch_shape, dtype=bool)

    def control(self, t: float, x: np.ndarray, v: np.ndarray):
        """Steps 2-4 of a sample: (stabilizer output, F, T, saturated)."""
        out = self.stabilizer.compute(t, x, v)
        if self.tracker is None:
            return out, None, None, self._saturated
        if hasattr(self.tracker, "set_state"):
            self.tracker.set_state(x)
        F = self.tracker.update(v, out.v_d, out.vdot_d, freeze=bool(np.any(self._saturated)))
        T = self.system.efforts_from_force(x, F)
        limit = self.config.effort_limit
        if limit is not None:
            saturated = np.any(np.abs(T) > limit, axis=-1)
            T = np.clip(T, -limit, limit)
        else:
            saturated = np.zeros(np.shape(T)[:-1], dtype=bool)
        self._saturated = saturated
        return out, F, T, saturated

    def advance(self, k: int, x: np.ndarray, v: np.ndarray, T, v_d: np.ndarray):
        """Step 5: the plant (or the kinematic ideal) over control period k."""
        c = self.config
        if self.tracker is None:
            return self._kinematic_step(x, v_d), v_d
        d = self.disturbance.value(k) if self.disturbance is not None else None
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


def simulate_batch(config: ClosedLoopConfig, x0s: np.ndarray) -> SimResult:
    """Run many initial conditions at once (numpy over the batch axis); x0s is (B, n)."""
    x0s = np.asarray(x0s, dtype=float)
    if x0s.ndim != 2:
        raise NhInputError(f"simulate_batch: x0s has shape {x0s.shape}, expected (B, n)")
    return _run(config, x0s, batch_shape=x0s.shape[:1])


def _run(config: ClosedLoopConfig, x0: np.ndarray, batch_shape: tuple[int, ...]) -> SimResult:
    loop = ClosedLoop(config, batch_shape=batch_shape)
    system = loop.system
    x = x0.copy()
    system.check_state(x)
    v = np.zeros((*batch_shape, system.r))
    every = config.record_every
    n_rec = config.steps // every + 1
    shape = (n_rec, *batch_shape)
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
        "adaptive_norms": np.zeros((n_rec, 3)),
        "saturated": np.zeros(shape, dtype=bool),
    }
    for k in range(config.steps + 1):
        t = k * config.dt
        out, F, T, saturated = loop.control(t, x, v)
        if k % every == 0:
            i = k // every
            rec["t"][i] = t
            rec["x"][i], rec["v"][i] = x, v
            rec["v_d"][i], rec["vdot_d"][i] = out.v_d, out.vdot_d
            rec["rho"][i], rec["z"][i] = out.rho, out.z
            if F is not None:
                rec["force"][i], rec["effort"][i] = F, T
                rec["saturated"][i] = saturated
                if not batch_shape:
                    rec["adaptive_norms"][i] = loop.tracker.norms()
        if k == config.steps:
            break
        x, v = loop.advance(k, x, v, T, out.v_d)
    return SimResult(**rec, x_final=x, v_final=v, config=config)


def max_undisturbed_control_force(config: ClosedLoopConfig) -> float:
    """The paper's disturbance scale for the two-wheel robot.

    "Maximum undisturbed control force": the peak magnitude of the translational
    reduced force F_1 = p1 (T1 + T2) (newtons, the force that pushes the robot
    along its wheels' direction) over an undisturbed run from the same start
    with the same gains. The disturbance is then, on each world axis, a bias of
    half that plus Gaussian noise of one tenth of it (resampled every 2 ms).
    """
    clean = ClosedLoopConfig(**{**config.__dict__, "disturbance_bias": 0.0,
                                "disturbance_std": 0.0, "record_every": 1})
    result = simulate(clean)
    return float(np.max(np.abs(result.force[..., 0])))


def with_paper_disturbance(config: ClosedLoopConfig) -> ClosedLoopConfig:
    """config with the paper's two-wheel disturbance scaled from an undisturbed run."""
    if config.system != "two_wheel":
        raise NhInputError("the paper's disturbance model is defined for the two-wheel robot")
    f_max = max_undisturbed_control_force(config)
    return ClosedLoopConfig(**{**config.__dict__, "disturbance_bias": 0.5 * f_max,
                               "disturbance_std": 0.1 * f_max})
