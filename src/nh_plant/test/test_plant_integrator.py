"""RK4 with zero-order hold: the one-state (generated) and batch paths against the
textbook RK4 of a linear system, where one step is the degree-4 Taylor polynomial."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nh_plant.integrator import rk4_zoh, unrolled_rk4_source

# y' = A y for the stage components ys (3 of them), plus two cyclic components whose
# rates are linear in ys (they are only accumulated, as a plant's positions are).
A = np.array([[0.0, 1.0, 0.0], [-4.0, -0.3, 0.5], [0.2, 0.0, -1.0]])
C = np.array([[1.0, 0.0, 2.0], [0.0, -1.5, 0.0]])
FULL = np.block([[A, np.zeros((3, 2))], [C, np.zeros((2, 2))]])
ROWS = FULL.tolist()  # Python floats, so the one-state path stays in floats


def linear_rates(ys: list, args: tuple, xp: object) -> list:
    (gain,) = args
    out = [sum(row[j] * ys[j] for j in range(3)) for row in ROWS]
    return [gain * r for r in out]


def taylor_rk4(y0: np.ndarray, h: float, substeps: int, gain: float) -> np.ndarray:
    """Classical RK4 on a linear system: y <- (I + hM + (hM)^2/2 + (hM)^3/6 + (hM)^4/24) y."""
    hm = h * gain * FULL
    step = np.eye(5) + hm + hm @ hm / 2 + hm @ hm @ hm / 6 + hm @ hm @ hm @ hm / 24
    return np.linalg.matrix_power(step, substeps) @ y0


@pytest.mark.parametrize("substeps", [1, 4, 7])
def test_one_state_path_is_classical_rk4(substeps: int) -> None:
    y0 = np.array([0.3, -1.2, 0.7, 5.0, -2.0])
    got = rk4_zoh(linear_rates, y0[:3].tolist(), y0[3:].tolist(), (1.3,), 0.01, substeps, math)
    assert all(type(g) is float for g in got)
    np.testing.assert_allclose(got, taylor_rk4(y0, 0.01, substeps, 1.3), rtol=1e-13, atol=1e-14)


def test_batch_path_equals_the_one_state_path() -> None:
    rng = np.random.default_rng(7)
    y0 = rng.standard_normal((6, 5))
    batch = rk4_zoh(linear_rates, [y0[:, k] for k in range(3)], [y0[:, k] for k in range(3, 5)],
                    (np.array(0.8),), 0.02, 3, np)
    for i in range(6):
        one = rk4_zoh(linear_rates, y0[i, :3].tolist(), y0[i, 3:].tolist(), (0.8,), 0.02, 3,
                      math)
        # the same operations in the same order: equal to the last bit
        assert [float(b[i]) for b in batch] == one


def test_generated_source_is_straight_line_per_component() -> None:
    src = unrolled_rk4_source(2, 1)
    compile(src, "<test>", "exec")
    assert src.count("rates(") == 4  # four stages per substep
    assert "y2 = (((b2 + c2) * 2.0 + a2) + d2) * h6 + y2" in src  # the cyclic component
    assert "h2 * a1 + y1" in src and "h2 * a2" not in src  # stages only for ys
