"""The stabilizer tests share nh_kinematics' test helpers (its test/_core_helpers.py: the
systems' cases, chart sampling, finite differences, RK4), from the source tree beside this
package (colcon and ./nh test both run the tests from the sources)."""

from __future__ import annotations

import sys
from pathlib import Path

_KINEMATICS_TESTS = str(Path(__file__).resolve().parents[2] / "nh_kinematics" / "test")
if _KINEMATICS_TESTS not in sys.path:
    sys.path.insert(0, _KINEMATICS_TESTS)
