"""GENERATED FILE -- DO NOT EDIT.

Written by tools/generate_laws.py from nh_kinematic_stabilizer/law_expressions.py
(sympy 1.14.0); regenerate with ``./nh python tools/generate_laws.py``.
src/nh_kinematic_stabilizer/test/test_generated_laws.py fails when this file is stale.

Per law: ``<law>_rho_*(z...)`` -> (rho,); ``<law>_w_*(t, z..., params...)`` -> (w1, w2);
``<law>_full_*(t, z..., params...)`` -> (w1, w2, dw/dz row-major, dw1/dt, dw2/dt, rho,
drho/dz); ``<law>_rate_*(t, z..., m1, m2, params...)`` -> (w1, w2, dw1/dt, dw2/dt,
dw1/dz . f, dw2/dz . f, rho, drho/dz . f), f = (m1, m2, z2 m1, ..) the chained field
at the chained input m.  ``*_scalar`` take floats
and use math; ``*_numpy`` take arrays (or floats) broadcasting over leading dimensions.
Roots enter through their pseudo-inverses (1/q for q > 0, else 0).

Size: generated straight-line code, one function per law, kind and path; the
definitions to read are law_expressions.py's few lines.
"""

# ruff: noqa: E501
from __future__ import annotations

import math

import numpy


def _pinv(q):
    """Elementwise 1/q where q > 0, else 0."""
    return (q > 0.0) / (q + (q == 0.0))


def smooth_time_varying_rho_scalar(z1, z2, z3):
    """smooth_time_varying: generated, see the module docstring."""
    q0 = (z1*z1*z1*z1 + z2*z2*z2*z2 + z3*z3) ** (1/4)
    return (q0,)


def smooth_time_varying_w_scalar(t, z1, z2, z3):
    """smooth_time_varying: generated, see the module docstring."""
    x0 = z3*z3
    return (-z1 + z3*math.cos(t), x0*math.sin(t) - z2)


def smooth_time_varying_full_scalar(t, z1, z2, z3):
    """smooth_time_varying: generated, see the module docstring."""
    x1 = math.cos(t)
    x0 = z3*z3
    x2 = math.sin(t)
    x3 = x2*z3
    q0 = (x0 + z1*z1*z1*z1 + z2*z2*z2*z2) ** (1/4)
    iq0 = 1.0 / q0 if q0 > 0.0 else 0.0
    x4 = iq0*iq0*iq0
    return (x1*z3 - z1, x0*x2 - z2, -1, 0, x1, 0, -1, 2*x3, -x3, x0*x1, q0, x4*z1*z1*z1, x4*z2*z2*z2, (1/2)*x4*z3)


def smooth_time_varying_rate_scalar(t, z1, z2, z3, m1, m2):
    """smooth_time_varying: generated, see the module docstring."""
    x1 = math.cos(t)
    x0 = z3*z3
    x2 = math.sin(t)
    x3 = x2*z3
    x4 = m1*z2
    q0 = (x0 + z1*z1*z1*z1 + z2*z2*z2*z2) ** (1/4)
    iq0 = 1.0 / q0 if q0 > 0.0 else 0.0
    x5 = iq0*iq0*iq0
    return (x1*z3 - z1, x0*x2 - z2, -x3, x0*x1, -m1 + x1*x4, -m2 + 2*x3*x4, q0, m1*x5*z1*z1*z1 + m2*x5*z2*z2*z2 + (1/2)*x4*x5*z3)


def smooth_time_varying_rho_numpy(z1, z2, z3):
    """smooth_time_varying: generated, see the module docstring."""
    q0 = (z1*z1*z1*z1 + z2*z2*z2*z2 + z3**2) ** (1/4)
    return (q0,)


def smooth_time_varying_w_numpy(t, z1, z2, z3):
    """smooth_time_varying: generated, see the module docstring."""
    x0 = z3**2
    return (-z1 + z3*numpy.cos(t), x0*numpy.sin(t) - z2)


def smooth_time_varying_full_numpy(t, z1, z2, z3):
    """smooth_time_varying: generated, see the module docstring."""
    x1 = numpy.cos(t)
    x0 = z3**2
    x2 = numpy.sin(t)
    x3 = x2*z3
    q0 = (x0 + z1*z1*z1*z1 + z2*z2*z2*z2) ** (1/4)
    iq0 = _pinv(q0)
    x4 = iq0*iq0*iq0
    return (x1*z3 - z1, x0*x2 - z2, -1, 0, x1, 0, -1, 2*x3, -x3, x0*x1, q0, x4*z1*z1*z1, x4*z2*z2*z2, (1/2)*x4*z3)


def smooth_time_varying_rate_numpy(t, z1, z2, z3, m1, m2):
    """smooth_time_varying: generated, see the module docstring."""
    x1 = numpy.cos(t)
    x0 = z3**2
    x2 = numpy.sin(t)
    x3 = x2*z3
    x4 = m1*z2
    q0 = (x0 + z1*z1*z1*z1 + z2*z2*z2*z2) ** (1/4)
    iq0 = _pinv(q0)
    x5 = iq0*iq0*iq0
    return (x1*z3 - z1, x0*x2 - z2, -x3, x0*x1, -m1 + x1*x4, -m2 + 2*x3*x4, q0, m1*x5*z1*z1*z1 + m2*x5*z2*z2*z2 + (1/2)*x4*x5*z3)


def rho_exponential_rho_scalar(z1, z2, z3):
    """rho_exponential: generated, see the module docstring."""
    q0 = (z1*z1*z1*z1 + z2*z2*z2*z2 + z3*z3) ** (1/4)
    return (q0,)


def rho_exponential_w_scalar(t, z1, z2, z3):
    """rho_exponential: generated, see the module docstring."""
    x0 = z3*z3
    q0 = (x0 + z1*z1*z1*z1 + z2*z2*z2*z2) ** (1/4)
    iq0 = 1.0 / q0 if q0 > 0.0 else 0.0
    return (iq0*z3*math.cos(t) - z1, iq0*iq0*iq0*x0*math.sin(t) - z2)


def rho_exponential_full_scalar(t, z1, z2, z3):
    """rho_exponential: generated, see the module docstring."""
    x1 = math.cos(t)
    x0 = z3*z3
    q0 = (x0 + z1*z1*z1*z1 + z2*z2*z2*z2) ** (1/4)
    iq0 = 1.0 / q0 if q0 > 0.0 else 0.0
    x2 = math.sin(t)
    x3 = iq0*iq0*iq0
    x4 = x0*x3
    x5 = z1*z1*z1
    iq0_2 = iq0*iq0
    iq0_4 = iq0_2*iq0_2
    x6 = iq0*iq0_4*x1
    x7 = x6*z3
    x8 = z2*z2*z2
    x9 = iq0*iq0_2*iq0_4*x2
    x10 = 3*x0*x9
    return (iq0*x1*z3 - z1, x2*x4 - z2, -x5*x7 - 1, -x7*x8, iq0*x1 - 1/2*x0*x6, -x10*x5, -x10*x8 - 1, 2*x2*x3*z3 - 3/2*x9*z3*z3*z3, -iq0*x2*z3, x1*x4, q0, x3*x5, x3*x8, (1/2)*x3*z3)


def rho_exponential_rate_scalar(t, z1, z2, z3, m1, m2):
    """rho_exponential: generated, see the module docstring."""
    x1 = math.cos(t)
    x0 = z3*z3
    q0 = (x0 + z1*z1*z1*z1 + z2*z2*z2*z2) ** (1/4)
    iq0 = 1.0 / q0 if q0 > 0.0 else 0.0
    x2 = math.sin(t)
    x3 = iq0*iq0*iq0
    x4 = x0*x3
    x5 = z1*z1*z1
    iq0_2 = iq0*iq0
    iq0_4 = iq0_2*iq0_2
    x6 = iq0*iq0_4*x1
    x7 = x6*z3
    x8 = m1*z2
    x9 = z2*z2*z2
    x10 = m2*x9
    x11 = iq0*iq0_2*iq0_4*x2
    x12 = 3*x0*x11
    x13 = m1*x5
    return (iq0*x1*z3 - z1, x2*x4 - z2, -iq0*x2*z3, x1*x4, m1*(-x5*x7 - 1) - x10*x7 + x8*(iq0*x1 - 1/2*x0*x6), m2*(-x12*x9 - 1) - x12*x13 + x8*(-3/2*x11*z3*z3*z3 + 2*x2*x3*z3), q0, x10*x3 + x13*x3 + (1/2)*x3*x8*z3)


def rho_exponential_rho_numpy(z1, z2, z3):
    """rho_exponential: generated, see the module docstring."""
    q0 = (z1*z1*z1*z1 + z2*z2*z2*z2 + z3**2) ** (1/4)
    return (q0,)


def rho_exponential_w_numpy(t, z1, z2, z3):
    """rho_exponential: generated, see the module docstring."""
    x0 = z3**2
    q0 = (x0 + z1*z1*z1*z1 + z2*z2*z2*z2) ** (1/4)
    iq0 = _pinv(q0)
    return (iq0*z3*numpy.cos(t) - z1, iq0*iq0*iq0*x0*numpy.sin(t) - z2)


def rho_exponential_full_numpy(t, z1, z2, z3):
    """rho_exponential: generated, see the module docstring."""
    x1 = numpy.cos(t)
    x0 = z3**2
    q0 = (x0 + z1*z1*z1*z1 + z2*z2*z2*z2) ** (1/4)
    iq0 = _pinv(q0)
    x2 = numpy.sin(t)
    x3 = iq0*iq0*iq0
    x4 = x0*x3
    x5 = z1*z1*z1
    iq0_2 = iq0*iq0
    iq0_4 = iq0_2*iq0_2
    x6 = iq0*iq0_4*x1
    x7 = x6*z3
    x8 = z2*z2*z2
    x9 = iq0*iq0_2*iq0_4*x2
    x10 = 3*x0*x9
    return (iq0*x1*z3 - z1, x2*x4 - z2, -x5*x7 - 1, -x7*x8, iq0*x1 - 1/2*x0*x6, -x10*x5, -x10*x8 - 1, 2*x2*x3*z3 - 3/2*x9*z3*z3*z3, -iq0*x2*z3, x1*x4, q0, x3*x5, x3*x8, (1/2)*x3*z3)


def rho_exponential_rate_numpy(t, z1, z2, z3, m1, m2):
    """rho_exponential: generated, see the module docstring."""
    x1 = numpy.cos(t)
    x0 = z3**2
    q0 = (x0 + z1*z1*z1*z1 + z2*z2*z2*z2) ** (1/4)
    iq0 = _pinv(q0)
    x2 = numpy.sin(t)
    x3 = iq0*iq0*iq0
    x4 = x0*x3
    x5 = z1*z1*z1
    iq0_2 = iq0*iq0
    iq0_4 = iq0_2*iq0_2
    x6 = iq0*iq0_4*x1
    x7 = x6*z3
    x8 = m1*z2
    x9 = z2*z2*z2
    x10 = m2*x9
    x11 = iq0*iq0_2*iq0_4*x2
    x12 = 3*x0*x11
    x13 = m1*x5
    return (iq0*x1*z3 - z1, x2*x4 - z2, -iq0*x2*z3, x1*x4, m1*(-x5*x7 - 1) - x10*x7 + x8*(iq0*x1 - 1/2*x0*x6), m2*(-x12*x9 - 1) - x12*x13 + x8*(-3/2*x11*z3*z3*z3 + 2*x2*x3*z3), q0, x10*x3 + x13*x3 + (1/2)*x3*x8*z3)


def rho_exponential_4_rho_scalar(z1, z2, z3, z4):
    """rho_exponential_4: generated, see the module docstring."""
    z1_2 = z1*z1
    z1_4 = z1_2*z1_2
    z1_8 = z1_4*z1_4
    z3_2 = z3*z3
    z2_2 = z2*z2
    z2_4 = z2_2*z2_2
    z3_4 = z3_2*z3_2
    z2_8 = z2_4*z2_4
    x0 = z2_4*z2_8 + z3_2*z3_4 + z4*z4*z4*z4
    x1 = x0 + z1_4*z1_8
    q0 = (x1) ** (1/12)
    return (q0,)


def rho_exponential_4_w_scalar(t, z1, z2, z3, z4, k1, alpha, omega, k2, k3, k4, delta):
    """rho_exponential_4: generated, see the module docstring."""
    delta_2 = delta*delta
    delta_4 = delta_2*delta_2
    delta_8 = delta_4*delta_4
    z3_2 = z3*z3
    z2_2 = z2*z2
    z2_4 = z2_2*z2_2
    z3_4 = z3_2*z3_2
    z2_8 = z2_4*z2_4
    x0 = z2_4*z2_8 + z3_2*z3_4 + z4*z4*z4*z4
    z1_2 = z1*z1
    z1_4 = z1_2*z1_2
    z1_8 = z1_4*z1_4
    x1 = x0 + z1_4*z1_8
    q1 = (delta_4*delta_8*x1 + x0) ** (1/12)
    x2 = alpha*q1*math.sin(omega*t) - k1*z1
    q0 = (x1) ** (1/12)
    iq0 = 1.0 / q0 if q0 > 0.0 else 0.0
    q2 = math.sqrt(delta*delta*q0*q0 + x2*x2)
    return (x2, -iq0*iq0*iq0*k4*q2*z4 - iq0*iq0*k3*x2*z3 - iq0*k2*q2*z2)


def rho_exponential_4_full_scalar(t, z1, z2, z3, z4, k1, alpha, omega, k2, k3, k4, delta):
    """rho_exponential_4: generated, see the module docstring."""
    x3 = omega*t
    x4 = math.sin(x3)
    z3_2 = z3*z3
    z2_2 = z2*z2
    z2_4 = z2_2*z2_2
    z3_4 = z3_2*z3_2
    z2_8 = z2_4*z2_4
    x0 = z2_4*z2_8 + z3_2*z3_4 + z4*z4*z4*z4
    z1_2 = z1*z1
    z1_4 = z1_2*z1_2
    z1_8 = z1_4*z1_4
    x1 = x0 + z1_4*z1_8
    delta_2 = delta*delta
    delta_4 = delta_2*delta_2
    delta_8 = delta_4*delta_4
    x2 = delta_4*delta_8
    q1 = (x0 + x1*x2) ** (1/12)
    x5 = alpha*q1
    x6 = -k1*z1 + x4*x5
    x8 = k2*z2
    q0 = (x1) ** (1/12)
    iq0 = 1.0 / q0 if q0 > 0.0 else 0.0
    x9 = iq0*x8
    x10 = iq0*iq0
    x11 = k3*x10
    x12 = x11*x6
    x13 = iq0*iq0*iq0*k4
    x14 = x13*z4
    x7 = delta*delta
    q2 = math.sqrt(q0*q0*x7 + x6*x6)
    x15 = z1*z1_2*z1_8
    iq1 = 1.0 / q1 if q1 > 0.0 else 0.0
    iq1_2 = iq1*iq1
    iq1_4 = iq1_2*iq1_2
    iq1_8 = iq1_4*iq1_4
    x16 = alpha*iq1*iq1_2*iq1_8*x4
    x17 = x15*x16*x2
    x18 = z2*z2_2*z2_8
    x19 = 12*x18
    x20 = x19*x2 + x19
    x21 = (1/12)*x16
    x22 = x20*x21
    x23 = z3*z3_4
    x24 = 6*x23
    x25 = x2*x24 + x24
    x26 = x21*x25
    x27 = z4*z4*z4
    x28 = 4*x27
    x29 = x2*x28 + x28
    x30 = x21*x29
    x31 = 2*x6
    iq0_2 = iq0*iq0
    iq0_4 = iq0_2*iq0_2
    iq0_8 = iq0_4*iq0_4
    x32 = iq0*iq0_4*iq0_8*(-iq0*k3*x31*z3 - 3*k4*q2*x10*z4 - q2*x8)
    x33 = -x14 - x9
    x34 = iq0*iq0_2*iq0_8
    x35 = x15*x34
    x36 = q0*x7
    x37 = 2*x36
    x38 = x11*z3
    iq2 = 1.0 / q2 if q2 > 0.0 else 0.0
    x39 = x18*x34
    x40 = (1/6)*x16*x6
    x41 = x23*x34
    x42 = (1/3)*x27
    x43 = math.cos(x3)
    x44 = omega*x43*x5
    return (x6, -q2*x14 - q2*x9 - x12*z3, -k1 + x17, x22, x26, x30, (1/2)*iq2*x33*(-k1*x31 + x17*x31 + x35*x37) + k1*k3*x10*z3 - x15*x32 - x17*x38, -iq0*k2*q2 + (1/2)*iq2*x33*(x20*x40 + x37*x39) - x18*x32 - x22*x38, (1/2)*iq2*x33*(x25*x40 + x36*x41) - x12 - 1/2*x23*x32 - x26*x38, (1/2)*iq2*x33*((2/3)*x27*x34*x36 + x29*x40) - q2*x13 - x30*x38 - x32*x42, x44, alpha*iq2*omega*q1*x33*x43*x6 - x38*x44, q0, x35, x39, (1/2)*x41, x34*x42)


def rho_exponential_4_rate_scalar(t, z1, z2, z3, z4, m1, m2, k1, alpha, omega, k2, k3, k4, delta):
    """rho_exponential_4: generated, see the module docstring."""
    x3 = omega*t
    x4 = math.sin(x3)
    z3_2 = z3*z3
    z2_2 = z2*z2
    z2_4 = z2_2*z2_2
    z3_4 = z3_2*z3_2
    z2_8 = z2_4*z2_4
    x0 = z2_4*z2_8 + z3_2*z3_4 + z4*z4*z4*z4
    z1_2 = z1*z1
    z1_4 = z1_2*z1_2
    z1_8 = z1_4*z1_4
    x1 = x0 + z1_4*z1_8
    delta_2 = delta*delta
    delta_4 = delta_2*delta_2
    delta_8 = delta_4*delta_4
    x2 = delta_4*delta_8
    q1 = (x0 + x1*x2) ** (1/12)
    x5 = alpha*q1
    x6 = -k1*z1 + x4*x5
    x8 = k2*z2
    q0 = (x1) ** (1/12)
    iq0 = 1.0 / q0 if q0 > 0.0 else 0.0
    x9 = iq0*x8
    x10 = iq0*iq0
    x11 = k3*x10
    x12 = x11*x6
    x13 = iq0*iq0*iq0*k4
    x14 = x13*z4
    x7 = delta*delta
    q2 = math.sqrt(q0*q0*x7 + x6*x6)
    x15 = math.cos(x3)
    x16 = omega*x15*x5
    x17 = x11*z3
    x18 = -x14 - x9
    iq2 = 1.0 / q2 if q2 > 0.0 else 0.0
    x19 = z1*z1_2*z1_8
    iq1 = 1.0 / q1 if q1 > 0.0 else 0.0
    iq1_2 = iq1*iq1
    iq1_4 = iq1_2*iq1_2
    iq1_8 = iq1_4*iq1_4
    x20 = alpha*iq1*iq1_2*iq1_8*x4
    x21 = x19*x2*x20
    x22 = z2*z2_2*z2_8
    x23 = 12*x22
    x24 = x20*(x2*x23 + x23)
    x25 = (1/12)*x24
    x26 = m1*z2
    x27 = z3*z3_4
    x28 = 6*x27
    x29 = x2*x28 + x28
    x30 = (1/12)*x20
    x31 = x29*x30
    x32 = m1*z3
    x33 = z4*z4*z4
    x34 = 4*x33
    x35 = x2*x34 + x34
    x36 = x30*x35
    x37 = 2*x6
    iq0_2 = iq0*iq0
    iq0_4 = iq0_2*iq0_2
    iq0_8 = iq0_4*iq0_4
    x38 = iq0*iq0_4*iq0_8*(-iq0*k3*x37*z3 - 3*k4*q2*x10*z4 - q2*x8)
    x39 = iq0*iq0_2*iq0_8
    x40 = x19*x39
    x41 = q0*x7
    x42 = 2*x41
    x43 = x22*x39
    x44 = (1/6)*x6
    x45 = x27*x39
    x46 = x20*x44
    x47 = (1/3)*x33
    return (x6, -q2*x14 - q2*x9 - x12*z3, x16, alpha*iq2*omega*q1*x15*x18*x6 - x16*x17, m1*(-k1 + x21) + m2*x25 + x26*x31 + x32*x36, m1*((1/2)*iq2*x18*(-k1*x37 + x21*x37 + x40*x42) + k1*k3*x10*z3 - x17*x21 - x19*x38) + m2*(-iq0*k2*q2 + (1/2)*iq2*x18*(x24*x44 + x42*x43) - x17*x25 - x22*x38) + x26*((1/2)*iq2*x18*(x29*x46 + x41*x45) - x12 - x17*x31 - 1/2*x27*x38) + x32*((1/2)*iq2*x18*((2/3)*x33*x39*x41 + x35*x46) - q2*x13 - x17*x36 - x38*x47), q0, m1*x40 + m2*x43 + (1/2)*x26*x45 + x32*x39*x47)


def rho_exponential_4_rho_numpy(z1, z2, z3, z4):
    """rho_exponential_4: generated, see the module docstring."""
    z1_2 = z1*z1
    z1_4 = z1_2*z1_2
    z1_8 = z1_4*z1_4
    z3_2 = z3*z3
    z2_2 = z2*z2
    z2_4 = z2_2*z2_2
    z3_4 = z3_2*z3_2
    z2_8 = z2_4*z2_4
    x0 = z2_4*z2_8 + z3_2*z3_4 + z4*z4*z4*z4
    x1 = x0 + z1_4*z1_8
    q0 = (x1) ** (1/12)
    return (q0,)


def rho_exponential_4_w_numpy(t, z1, z2, z3, z4, k1, alpha, omega, k2, k3, k4, delta):
    """rho_exponential_4: generated, see the module docstring."""
    delta_2 = delta*delta
    delta_4 = delta_2*delta_2
    delta_8 = delta_4*delta_4
    z3_2 = z3*z3
    z2_2 = z2*z2
    z2_4 = z2_2*z2_2
    z3_4 = z3_2*z3_2
    z2_8 = z2_4*z2_4
    x0 = z2_4*z2_8 + z3_2*z3_4 + z4*z4*z4*z4
    z1_2 = z1*z1
    z1_4 = z1_2*z1_2
    z1_8 = z1_4*z1_4
    x1 = x0 + z1_4*z1_8
    q1 = (delta_4*delta_8*x1 + x0) ** (1/12)
    x2 = alpha*q1*numpy.sin(omega*t) - k1*z1
    q0 = (x1) ** (1/12)
    iq0 = _pinv(q0)
    q2 = numpy.sqrt(delta**2*q0**2 + x2**2)
    return (x2, -iq0*iq0*iq0*k4*q2*z4 - iq0**2*k3*x2*z3 - iq0*k2*q2*z2)


def rho_exponential_4_full_numpy(t, z1, z2, z3, z4, k1, alpha, omega, k2, k3, k4, delta):
    """rho_exponential_4: generated, see the module docstring."""
    x3 = omega*t
    x4 = numpy.sin(x3)
    z3_2 = z3*z3
    z2_2 = z2*z2
    z2_4 = z2_2*z2_2
    z3_4 = z3_2*z3_2
    z2_8 = z2_4*z2_4
    x0 = z2_4*z2_8 + z3_2*z3_4 + z4*z4*z4*z4
    z1_2 = z1*z1
    z1_4 = z1_2*z1_2
    z1_8 = z1_4*z1_4
    x1 = x0 + z1_4*z1_8
    delta_2 = delta*delta
    delta_4 = delta_2*delta_2
    delta_8 = delta_4*delta_4
    x2 = delta_4*delta_8
    q1 = (x0 + x1*x2) ** (1/12)
    x5 = alpha*q1
    x6 = -k1*z1 + x4*x5
    x8 = k2*z2
    q0 = (x1) ** (1/12)
    iq0 = _pinv(q0)
    x9 = iq0*x8
    x10 = iq0**2
    x11 = k3*x10
    x12 = x11*x6
    x13 = iq0*iq0*iq0*k4
    x14 = x13*z4
    x7 = delta**2
    q2 = numpy.sqrt(q0**2*x7 + x6**2)
    x15 = z1*z1_2*z1_8
    iq1 = _pinv(q1)
    iq1_2 = iq1*iq1
    iq1_4 = iq1_2*iq1_2
    iq1_8 = iq1_4*iq1_4
    x16 = alpha*iq1*iq1_2*iq1_8*x4
    x17 = x15*x16*x2
    x18 = z2*z2_2*z2_8
    x19 = 12*x18
    x20 = x19*x2 + x19
    x21 = (1/12)*x16
    x22 = x20*x21
    x23 = z3*z3_4
    x24 = 6*x23
    x25 = x2*x24 + x24
    x26 = x21*x25
    x27 = z4*z4*z4
    x28 = 4*x27
    x29 = x2*x28 + x28
    x30 = x21*x29
    x31 = 2*x6
    iq0_2 = iq0*iq0
    iq0_4 = iq0_2*iq0_2
    iq0_8 = iq0_4*iq0_4
    x32 = iq0*iq0_4*iq0_8*(-iq0*k3*x31*z3 - 3*k4*q2*x10*z4 - q2*x8)
    x33 = -x14 - x9
    x34 = iq0*iq0_2*iq0_8
    x35 = x15*x34
    x36 = q0*x7
    x37 = 2*x36
    x38 = x11*z3
    iq2 = _pinv(q2)
    x39 = x18*x34
    x40 = (1/6)*x16*x6
    x41 = x23*x34
    x42 = (1/3)*x27
    x43 = numpy.cos(x3)
    x44 = omega*x43*x5
    return (x6, -q2*x14 - q2*x9 - x12*z3, -k1 + x17, x22, x26, x30, (1/2)*iq2*x33*(-k1*x31 + x17*x31 + x35*x37) + k1*k3*x10*z3 - x15*x32 - x17*x38, -iq0*k2*q2 + (1/2)*iq2*x33*(x20*x40 + x37*x39) - x18*x32 - x22*x38, (1/2)*iq2*x33*(x25*x40 + x36*x41) - x12 - 1/2*x23*x32 - x26*x38, (1/2)*iq2*x33*((2/3)*x27*x34*x36 + x29*x40) - q2*x13 - x30*x38 - x32*x42, x44, alpha*iq2*omega*q1*x33*x43*x6 - x38*x44, q0, x35, x39, (1/2)*x41, x34*x42)


def rho_exponential_4_rate_numpy(t, z1, z2, z3, z4, m1, m2, k1, alpha, omega, k2, k3, k4, delta):
    """rho_exponential_4: generated, see the module docstring."""
    x3 = omega*t
    x4 = numpy.sin(x3)
    z3_2 = z3*z3
    z2_2 = z2*z2
    z2_4 = z2_2*z2_2
    z3_4 = z3_2*z3_2
    z2_8 = z2_4*z2_4
    x0 = z2_4*z2_8 + z3_2*z3_4 + z4*z4*z4*z4
    z1_2 = z1*z1
    z1_4 = z1_2*z1_2
    z1_8 = z1_4*z1_4
    x1 = x0 + z1_4*z1_8
    delta_2 = delta*delta
    delta_4 = delta_2*delta_2
    delta_8 = delta_4*delta_4
    x2 = delta_4*delta_8
    q1 = (x0 + x1*x2) ** (1/12)
    x5 = alpha*q1
    x6 = -k1*z1 + x4*x5
    x8 = k2*z2
    q0 = (x1) ** (1/12)
    iq0 = _pinv(q0)
    x9 = iq0*x8
    x10 = iq0**2
    x11 = k3*x10
    x12 = x11*x6
    x13 = iq0*iq0*iq0*k4
    x14 = x13*z4
    x7 = delta**2
    q2 = numpy.sqrt(q0**2*x7 + x6**2)
    x15 = numpy.cos(x3)
    x16 = omega*x15*x5
    x17 = x11*z3
    x18 = -x14 - x9
    iq2 = _pinv(q2)
    x19 = z1*z1_2*z1_8
    iq1 = _pinv(q1)
    iq1_2 = iq1*iq1
    iq1_4 = iq1_2*iq1_2
    iq1_8 = iq1_4*iq1_4
    x20 = alpha*iq1*iq1_2*iq1_8*x4
    x21 = x19*x2*x20
    x22 = z2*z2_2*z2_8
    x23 = 12*x22
    x24 = x20*(x2*x23 + x23)
    x25 = (1/12)*x24
    x26 = m1*z2
    x27 = z3*z3_4
    x28 = 6*x27
    x29 = x2*x28 + x28
    x30 = (1/12)*x20
    x31 = x29*x30
    x32 = m1*z3
    x33 = z4*z4*z4
    x34 = 4*x33
    x35 = x2*x34 + x34
    x36 = x30*x35
    x37 = 2*x6
    iq0_2 = iq0*iq0
    iq0_4 = iq0_2*iq0_2
    iq0_8 = iq0_4*iq0_4
    x38 = iq0*iq0_4*iq0_8*(-iq0*k3*x37*z3 - 3*k4*q2*x10*z4 - q2*x8)
    x39 = iq0*iq0_2*iq0_8
    x40 = x19*x39
    x41 = q0*x7
    x42 = 2*x41
    x43 = x22*x39
    x44 = (1/6)*x6
    x45 = x27*x39
    x46 = x20*x44
    x47 = (1/3)*x33
    return (x6, -q2*x14 - q2*x9 - x12*z3, x16, alpha*iq2*omega*q1*x15*x18*x6 - x16*x17, m1*(-k1 + x21) + m2*x25 + x26*x31 + x32*x36, m1*((1/2)*iq2*x18*(-k1*x37 + x21*x37 + x40*x42) + k1*k3*x10*z3 - x17*x21 - x19*x38) + m2*(-iq0*k2*q2 + (1/2)*iq2*x18*(x24*x44 + x42*x43) - x17*x25 - x22*x38) + x26*((1/2)*iq2*x18*(x29*x46 + x41*x45) - x12 - x17*x31 - 1/2*x27*x38) + x32*((1/2)*iq2*x18*((2/3)*x33*x39*x41 + x35*x46) - q2*x13 - x17*x36 - x38*x47), q0, m1*x40 + m2*x43 + (1/2)*x26*x45 + x32*x39*x47)
