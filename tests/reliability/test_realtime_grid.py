"""The realtime plant counts deadlines on its timer's own period grid.

A missed deadline is a tick woken more than half a period after it was due.
The plant used to start its grid before its start-up log line and first
publish, so its timer woke a fixed, run-dependent fraction of a period off the
grid; near half a period, ordinary jitter read as missed deadlines (0.1-6 % of
periods in the graph bench, varying with how long the log line took). Here the
first publish is made to take 20 ms (ten periods): on the old grid the first tick
was ten periods late and ten missed deadlines; on the timer's it is late by the
wake-up latency only (tens of us; a millisecond or two on a loaded machine, which
a 1.5 ms publish could not tell from the bug: it failed once in CI that way). And a
stall is counted as what it is: one event of several missed periods.
"""

from __future__ import annotations

import statistics
import time

from nh_plant.plant_node import PlantNode
from reliability_helpers import InProcess

PARAMS = ["system:=two_wheel", "mode:=realtime", "expected_subscribers:=0",
          "startup_delay:=0.0", "t_final:=30.0"]


def test_ticks_are_on_the_plants_period_grid(domain_id: int) -> None:
    with InProcess(domain_id, PARAMS) as g:
        plant = g.add(PlantNode())
        slow_once = [True]
        publish = plant.publish_state

        def slow_first_publish() -> None:
            if slow_once:
                slow_once.clear()
                time.sleep(20e-3)  # a console or rosout write that took long
            publish()

        plant.publish_state = slow_first_publish
        phases: list[float] = []
        missed_after: list[int] = []
        tick = plant.realtime_tick

        def timed_tick() -> None:
            # how late this wake-up is for the period it should step, in periods
            phases.append((time.monotonic() - plant.wall_start) / plant.dt - (plant.k + 1))
            tick()
            missed_after.append(plant.missed_deadlines)

        plant.realtime_tick = timed_tick
        assert g.spin_until(lambda: len(phases) >= 200, 20), (
            f"the realtime plant ticked {len(phases)} times in 20 s")
    # The first tick is late only by the machine's timer latency, not by the publish
    # (ten periods on a grid started before the timer; 4 leaves room for a loaded machine).
    assert phases[0] < 4 and missed_after[0] <= 3, (
        f"the first tick was {phases[0]:.2f} periods late ({missed_after[0]} missed "
        "deadlines): the grid started before the timer")
    median = statistics.median(phases)
    # Wake-ups are late by tens of us; 0.45 period (0.9 ms) leaves room for a loaded machine.
    assert 0.0 <= median < 0.45, (
        f"median tick lateness {median:.3f} period (of {len(phases)} ticks, "
        f"{plant.missed_deadlines} missed deadlines): the grid is not the timer's")


def test_a_stall_is_one_event_of_several_missed_periods(domain_id: int) -> None:
    """A 9 ms stall (4.5 periods) is integrated and counted as >= 4 missed periods in one
    event: the summary tells a stalling machine from a loop too slow for its period."""
    with InProcess(domain_id, PARAMS) as g:
        plant = g.add(PlantNode())
        ticks = [0]
        tick = plant.realtime_tick

        def stalling_tick() -> None:
            ticks[0] += 1
            if ticks[0] == 50:
                time.sleep(9e-3)
            tick()

        plant.realtime_tick = stalling_tick
        assert g.spin_until(lambda: ticks[0] >= 100, 20), f"{ticks[0]} ticks in 20 s"
        summary = plant.summary()
    assert summary["longest_missed_periods"] >= 4, summary
    assert 1 <= summary["missed_deadline_events"] <= summary["missed_deadlines"], summary
    # The stalled periods are stepped (simulated time keeps pace), beyond one per tick
    # (less the tick the timer owes for the stalled period, which finds nothing due).
    assert summary["steps"] >= ticks[0] + 2, (summary["steps"], ticks[0])
