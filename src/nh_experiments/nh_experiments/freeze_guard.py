"""``on_singular="freeze"`` of a batch run (closed_loop.py's module docstring).

A start that comes within :data:`FREEZE_MARGIN` of its chart's singular set,
whose plant step fails, whose stabilizer or tracker output is not finite or
whose state goes further than :data:`DIVERGED_DISTANCE` from the goal is
stopped: its state is held from then on and its time reported, while the other
starts go on.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from nh_adaptive_tracker.sampled import CommandSample
from nh_kinematics.errors import SingularStateError
from nh_plant.errors import PlantSingularStateError

if TYPE_CHECKING:
    from .closed_loop import ClosedLoop

#: chart margin (chart units: rad, or m for the hopping robot's r) below which a
#: start of a batch run with ``on_singular="freeze"`` counts as failed.
FREEZE_MARGIN = 0.05
#: distance from the goal (max-abs over coordinates) beyond which a start of a
#: freeze-mode batch counts as diverged.
DIVERGED_DISTANCE = 1e3


class FreezeGuard:
    """``on_singular="freeze"`` bookkeeping of a batch run (module docstring).

    Failed starts keep their last state; the blocks are fed the goal at rest
    for them instead (where every law's output is zero), so the batch stays
    in the charts.
    """

    def __init__(self, loop: ClosedLoop, x0: np.ndarray) -> None:
        self.loop = loop
        b = x0.shape[0]
        self.alive = np.ones(b, dtype=bool)
        self.all_alive = True
        self.failed_at = np.full(b, math.inf)
        self.safe_x = np.broadcast_to(loop.system.goal, x0.shape)
        self.last_rho = np.zeros(b)
        self.last_z = np.zeros((b, loop.system.chained_dim))
        self._t = 0.0
        loop.on_invalid = self.fail_invalid

    def fail_invalid(self, invalid: np.ndarray) -> None:
        """Fail the live starts whose stabilizer output was not finite."""
        bad = self.alive & invalid
        if bad.any():
            self._kill(bad, self._t)

    def after(self, cmd: CommandSample) -> tuple[np.ndarray, np.ndarray]:
        """Fail the live starts whose force was not finite (the tracker zeroed them and
        reset their adaptation); (F, T) with zero for every failed start."""
        bad = self.alive & np.asarray(cmd.reset, dtype=bool)
        if bad.any():
            self._kill(bad, self._t)
        if self.all_alive:
            return cmd.force, cmd.effort
        m = self.alive[:, None]
        return np.where(m, cmd.force, 0.0), np.where(m, cmd.effort, 0.0)

    def _kill(self, dead: np.ndarray, t: float) -> None:
        self.alive &= ~dead
        self.failed_at[dead] = t
        self.all_alive = bool(self.alive.all())

    def before(self, k: int, t: float, x: np.ndarray, v: np.ndarray):
        self._t = t
        margin = self.loop.system.chart_margin(x)
        far = np.max(np.abs(x - self.loop.system.goal), axis=-1)
        dead = self.alive & ~((margin > FREEZE_MARGIN) & (far < DIVERGED_DISTANCE))
        if dead.any():
            self._kill(dead, t)
        if self.all_alive:
            return x, v
        m = self.alive[:, None]
        return np.where(m, x, self.safe_x), np.where(m, v, 0.0)

    def record(self, rec: dict, i: int, x: np.ndarray, v: np.ndarray, out) -> None:
        a = self.alive
        self.last_rho = np.where(a, out.rho, self.last_rho)
        self.last_z = np.where(a[:, None], out.z, self.last_z)
        rec["x"][i], rec["v"][i] = x, v
        rec["v_d"][i] = np.where(a[:, None], out.v_d, 0.0)
        rec["vdot_d"][i] = np.where(a[:, None], out.vdot_d, 0.0)
        rec["rho"][i], rec["z"][i] = self.last_rho, self.last_z

    def advance(self, k, t, x, v, xs, vs, T, v_d):
        loop = self.loop
        try:
            xn, vn = loop.advance(k, xs, vs, T, v_d)
        except (PlantSingularStateError, SingularStateError):
            # some start's step left the model's domain: step them one by one
            xn, vn = xs.copy(), vs.copy()
            dead = np.zeros_like(self.alive)
            for j in np.flatnonzero(self.alive):
                sl = slice(j, j + 1)
                Tj = None if T is None else T[sl]
                try:
                    xn[sl], vn[sl] = loop.advance(k, xs[sl], vs[sl], Tj, v_d[sl], index=sl)
                except (PlantSingularStateError, SingularStateError):
                    dead[j] = True
            self._kill(dead, t + loop.config.dt)
        if self.all_alive:
            return xn, vn
        m = self.alive[:, None]
        return np.where(m, xn, x), np.where(m, vn, v)
