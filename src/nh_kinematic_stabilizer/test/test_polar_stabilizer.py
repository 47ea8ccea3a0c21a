"""The polar move-to-pose baseline stabilizer (nh_kinematic_stabilizer.polar)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nh_kinematic_stabilizer.polar import PolarMoveToPose

from nh_kinematics import NhInputError, make_system


def _pythonrobotics(x_diff, y_diff, theta, theta_goal, kp_rho, kp_alpha, kp_beta):
    """PythonRobotics' PathFinderController.calc_control_command (heading theta)."""

    def angle_mod(a):
        return (a + math.pi) % (2 * math.pi) - math.pi

    rho = math.hypot(x_diff, y_diff)
    v = kp_rho * rho
    alpha = angle_mod(math.atan2(y_diff, x_diff) - theta)
    beta = angle_mod(theta_goal - theta - alpha)
    if alpha > math.pi / 2 or alpha < -math.pi / 2:
        alpha = angle_mod(math.atan2(-y_diff, -x_diff) - theta)
        beta = angle_mod(theta_goal - theta - alpha)
        v = -v
    return v, kp_alpha * alpha - kp_beta * beta


def _central(law, x, v, xdot, h):
    """Central difference of v_d along xdot (the law is time-invariant)."""
    return (law.compute(0.0, x + h * xdot, v).v_d - law.compute(0.0, x - h * xdot, v).v_d) / (2 * h)


@pytest.mark.parametrize("goal", [None, (1.0, -0.5, 0.7)])
def test_matches_pythonrobotics_form(goal) -> None:
    sys = make_system("two_wheel", goal)
    law = PolarMoveToPose(sys, k_rho=9.0, k_alpha=15.0, k_beta=-3.0, eps=1e-3)
    rng = np.random.default_rng(3)
    g = sys.goal
    for _ in range(50):
        x = g + rng.uniform(-3, 3, 3)
        v_d = law.compute(0.0, x, np.zeros(2)).v_d
        # two-wheel heading of travel is theta + pi/2
        u, om = _pythonrobotics(g[0] - x[0], g[1] - x[1], x[2] + math.pi / 2,
                                g[2] + math.pi / 2, 9.0, 15.0, 3.0)
        np.testing.assert_allclose(v_d, [u, om], rtol=1e-12, atol=1e-12)


def test_vdot_d_is_the_derivative_along_the_motion() -> None:
    sys = make_system("two_wheel")
    law = PolarMoveToPose(sys)
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(200):
        x = rng.uniform(-2, 2, 3)
        v = rng.uniform(-1, 1, 2)
        rho, alpha, _, _ = law.polar_errors(x)
        if rho < 0.05 or abs(abs(alpha) - math.pi / 2) < 0.05:
            continue  # away from the goal and the reversal switch
        xdot = sys.constraint_map(x) @ v
        h = 1e-6
        fd = _central(law, x, v, xdot, h)
        np.testing.assert_allclose(law.compute(0.0, x, v).vdot_d, fd, rtol=1e-6, atol=1e-6)
        checked += 1
    assert checked > 100


def test_blend_inside_the_ball_and_batch() -> None:
    sys = make_system("two_wheel")
    law = PolarMoveToPose(sys, eps=1e-2)
    # blend region: v_d continuous, derivative includes s'(rho) rhodot v**
    x = np.array([0.0, 0.0075, 0.3])
    v = np.array([0.2, -0.1])
    xdot = sys.constraint_map(x) @ v
    h = 1e-7
    fd = _central(law, x, v, xdot, h)
    np.testing.assert_allclose(law.compute(0.0, x, v).vdot_d, fd, rtol=1e-5, atol=1e-6)
    out = law.compute(0.0, np.array([0.001, 0.002, 0.4]), v)
    assert np.all(out.v_d == 0.0) and np.all(out.vdot_d == 0.0) and out.inside_ball
    out = law.compute(0.0, sys.goal, np.zeros(2))
    assert np.all(np.isfinite(out.vdot_d)) and np.all(out.v_d == 0.0)
    xs = np.random.default_rng(1).uniform(-2, 2, (7, 3))
    vs = np.random.default_rng(2).uniform(-1, 1, (7, 2))
    batch = law.compute(0.0, xs, vs)
    for i in range(7):
        single = law.compute(0.0, xs[i], vs[i])
        np.testing.assert_allclose(batch.v_d[i], single.v_d, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(batch.vdot_d[i], single.vdot_d, rtol=1e-14, atol=1e-14)


def test_rejects_bad_setup() -> None:
    with pytest.raises(NhInputError, match="two_wheel"):
        PolarMoveToPose(make_system("car"))
    sys = make_system("two_wheel")
    with pytest.raises(NhInputError, match="k_beta"):
        PolarMoveToPose(sys, k_beta=0.5)
    with pytest.raises(NhInputError, match="k_alpha"):
        PolarMoveToPose(sys, k_rho=2.0, k_alpha=1.0)
