"""When a lockstep plant starts: once its state topics have ``expected_subscribers``
and, if told (``expected_clock_subscribers``: the graph runner's 1 when it records), its
``/clock`` has that many too -- a recorder's /clock reader can match after its state
readers, and a plant started before it loses the first clock messages from the bag.
And what it sends on ``/clock``: a clock per step while something listens, none before."""

from __future__ import annotations

from nh_dds_runtime.seam import Node, import_message
from nh_kinematics.ros_messages import stamp_ns
from nh_plant.plant_node import PlantNode
from reliability_helpers import FakeRobot, InProcess

Clock = import_message("rosgraph_msgs/msg/Clock")
Float64MultiArray = import_message("std_msgs/msg/Float64MultiArray")


class ClockListener(Node):
    def __init__(self) -> None:
        super().__init__("clock_listener")
        self.stamps: list[int] = []
        self.create_subscription(Clock, "/clock",
                                 lambda m: self.stamps.append(stamp_ns(m.clock)), 10)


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


def _answer_states(g: InProcess, plant: PlantNode, fake: FakeRobot, count: int) -> None:
    """Answer ``count`` states with a zero command each, as a lockstep tracker does."""
    for _ in range(count):
        k = plant.states_published
        fake.cmd_pub.publish(Float64MultiArray(data=[0.0, 0.0]))
        assert g.spin_until(lambda k=k: plant.states_published > k, 10), (
            f"no state after command {k}")


def test_the_lockstep_clock_goes_out_only_while_something_listens(domain_id: int) -> None:
    params = ["system:=two_wheel", "mode:=lockstep", "expected_subscribers:=0",
              "startup_delay:=0.0", "lockstep_timeout:=30.0"]
    with InProcess(domain_id, params) as g:
        plant = g.add(PlantNode())
        fake = g.add(FakeRobot("two_wheel", listen=()))
        assert g.spin_until(lambda: plant.started and plant.states_published >= 1
                            and fake.cmd_pub.get_subscription_count() >= 1, 10)
        _answer_states(g, plant, fake, 10)
        assert plant.states_published == 11 and plant.clocks_published == 0

        listener = g.add(ClockListener())
        assert g.spin_until(lambda: plant.clock_pub.get_subscription_count() >= 1, 10)
        joined_at = plant.states_published  # the next state's step
        _answer_states(g, plant, fake, 20)
        assert g.spin_until(lambda: len(listener.stamps) >= 20, 10), len(listener.stamps)
        assert plant.clocks_published == 20 == len(listener.stamps)
        dt_ns = plant.dt_ns
        assert listener.stamps == [(joined_at + i) * dt_ns for i in range(20)]
        assert plant.summary()["clocks_published"] == 20
