"""When a lockstep plant starts: once its state topics have ``expected_subscribers``
and, if told (``expected_clock_subscribers``: the graph runner's 1 when it records), its
``/clock`` has that many too -- a recorder's /clock reader can match after its state
readers, and a plant started before it loses the first clock messages from the bag."""

from __future__ import annotations

from nh_dds_runtime.seam import Node, import_message
from nh_plant.plant_node import PlantNode
from reliability_helpers import InProcess

Clock = import_message("rosgraph_msgs/msg/Clock")


class ClockListener(Node):
    def __init__(self) -> None:
        super().__init__("clock_listener")
        self.stamps: list[int] = []
        self.create_subscription(Clock, "/clock", lambda m: self.stamps.append(
            m.clock.sec * 1_000_000_000 + m.clock.nanosec), 10)


def test_a_recording_lockstep_plant_waits_for_its_clock_subscriber(domain_id: int) -> None:
    params = ["system:=two_wheel", "mode:=lockstep", "expected_subscribers:=0",
              "expected_clock_subscribers:=1", "startup_delay:=0.0"]
    with InProcess(domain_id, params) as g:
        plant = g.add(PlantNode())
        g.spin_for(1.0)  # (a wait for an event that must not come: bounded, not timed)
        assert not plant.started, "started with no /clock subscriber"
        listener = g.add(ClockListener())
        assert g.spin_until(lambda: plant.started, 10), "did not start once /clock matched"
        assert g.spin_until(lambda: listener.stamps, 10)
        assert listener.stamps[0] == 0  # the first step's clock is delivered


def test_without_the_expectation_the_plant_starts_alone(domain_id: int) -> None:
    params = ["system:=two_wheel", "mode:=lockstep", "expected_subscribers:=0",
              "startup_delay:=0.0"]
    with InProcess(domain_id, params) as g:
        plant = g.add(PlantNode())
        assert g.spin_until(lambda: plant.started, 10)
