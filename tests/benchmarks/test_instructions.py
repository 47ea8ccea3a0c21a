"""The instruction-count A/B's arithmetic (``benchmarks/instructions.py``; the valgrind
runs themselves take minutes and are a benchmark, not a test)."""

from __future__ import annotations

import instructions
import pytest


def test_reads_the_thread_total_callgrind_writes() -> None:
    text = "# callgrind format\nversion: 1\nevents: Ir\nsummary: 3760572977\n\nfn=(1) x\n"
    assert instructions.instruction_total(text) == 3_760_572_977
    assert instructions.instruction_total("events: Ir\ntotals: 12\n") == 12
    with pytest.raises(RuntimeError, match="no 'summary:' line"):
        instructions.instruction_total("events: Ir\nfn=(1) x\n")


def test_per_step_takes_start_up_out() -> None:
    # start-up 3.7e9 in both; 1.011e6 a step
    short, long = (3_700_000_000 + 500 * 1_011_000, 500), (3_700_000_000 + 1500 * 1_011_000, 1500)
    assert instructions.per_step(short, long) == pytest.approx(1_011_000)
    with pytest.raises(ValueError, match="long run"):
        instructions.per_step(long, short)
