"""Physical units and plot labels of each system's coordinates, velocities and efforts.

One table per quantity, in the order of ``nh_kinematics`` (``config_names``,
``velocity_names``, the layout's ``effort_joints``).  Which heading angles are
periodic for the controller (the mobile robots' chained charts use the wrapped
heading, so 2 pi away from the goal *is* the goal) lives here too, because it
decides how a configuration error is measured.
"""

from __future__ import annotations

CONFIG_UNITS: dict[str, tuple[str, ...]] = {
    "two_wheel": ("m", "m", "rad"),
    "car": ("m", "m", "rad", "rad"),
    "hopping": ("rad", "rad", "m"),
    "space": ("rad", "rad", "rad"),
}
CONFIG_LABELS: dict[str, tuple[str, ...]] = {
    "two_wheel": ("$x$", "$y$", r"$\theta$"),
    "car": ("$x$", "$y$", r"$\theta$", r"$\phi$"),
    "hopping": (r"$\theta_1$", r"$\theta_2$", "$r$"),
    "space": (r"$\phi$", r"$\theta_1$", r"$\theta_2$"),
}
VELOCITY_UNITS: dict[str, tuple[str, ...]] = {
    "two_wheel": ("m/s", "rad/s"),
    "car": ("m/s", "rad/s"),
    "hopping": ("rad/s", "m/s"),
    "space": ("rad/s", "rad/s"),
}
VELOCITY_LABELS: dict[str, tuple[str, ...]] = {
    "two_wheel": ("$u$", r"$\omega$"),
    "car": ("$u$", r"$\dot\phi$"),
    "hopping": (r"$\dot\psi$", r"$\dot r$"),  # psi = th2 - th1, the hip angle
    "space": (r"$\dot\theta_1$", r"$\dot\theta_2$"),
}
EFFORT_UNITS: dict[str, tuple[str, ...]] = {
    "two_wheel": ("N m", "N m"),  # wheel torques
    "car": ("N", "N m"),  # drive force, steering torque
    "hopping": ("N m", "N"),  # hip torque, leg force
    "space": ("N m", "N m"),  # shoulder, elbow torques
}
# Chained coordinates z(x) (nh_kinematics docstrings); "1" = dimensionless.
CHAINED_UNITS: dict[str, tuple[str, ...]] = {
    "two_wheel": ("rad", "m", "m"),
    "car": ("m", "1/m", "1", "m"),
    "hopping": ("rad", "1", "rad"),
    "space": ("rad", "1", "rad"),
}
# Configuration indices whose error is measured modulo 2 pi (wrapped headings).
PERIODIC: dict[str, tuple[int, ...]] = {"two_wheel": (2,), "car": (2,), "hopping": (), "space": ()}
PRETTY_NAMES: dict[str, str] = {
    "two_wheel": "two-wheel robot",
    "car": "three-wheel (car-like) robot",
    "hopping": "hopping robot",
    "space": "free-flying space robot",
}


def with_unit(label: str, unit: str) -> str:
    """``"x [m]"``; a dimensionless quantity gets no brackets."""
    return label if unit in ("", "1") else f"{label} [{unit}]"
