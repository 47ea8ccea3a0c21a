"""Exceptions shared by every core package (see docs/CORE_API.md).

Both derive from ``ValueError`` so callers that only know the standard library
still catch them; messages always name the system and the offending quantity.
"""

from __future__ import annotations


class NhInputError(ValueError):
    """Bad input: wrong length, non-finite value or invalid parameter."""


class SingularStateError(NhInputError):
    """The state lies outside the chart where the chained form is defined."""


__all__ = ["NhInputError", "SingularStateError"]
