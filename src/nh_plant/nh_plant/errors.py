"""Exceptions raised by the plant core.

The project contract (docs/CORE_API.md) puts the shared error classes in
``nh_kinematics.errors``.  The plant's dynamics are its own (nothing of the
kinematic model is imported), so it defines its own classes with the same
semantics: both derive from ``ValueError``, so a caller that catches
``ValueError`` handles plant and kinematics errors alike.  Numeric arguments are
checked by the project's one validator (``nh_kinematics.errors.check_number``)
raising these classes.
"""

from __future__ import annotations


class PlantInputError(ValueError):
    """Bad input to the plant: wrong length, non-finite value or bad parameter.

    The message always names the system and the offending quantity, e.g.
    ``"two_wheel: x has length 4, expected 3 (x, y, theta)"``.
    """


class PlantSingularStateError(PlantInputError):
    """The state is outside the set on which the true dynamics are defined.

    Examples: the car's steering angle at +-pi/2 (tan(phi) in R(x) blows up) or
    the hopping robot's leg length r <= 0 (the reduced inertia is singular).
    Also raised when an integration step leaves that set or produces a
    non-finite state, so that the plant never returns NaN.
    """
