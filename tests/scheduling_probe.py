"""Whether this process may use SCHED_FIFO (tests that need real-time scheduling skip, or
expect the refusal, where it may not: containers and CI runners usually refuse it)."""

from __future__ import annotations

import os


def can_use_fifo() -> bool:
    """Try SCHED_FIFO priority 1 on this thread and go back to SCHED_OTHER."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except (PermissionError, AttributeError, OSError):
        return False
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return True
