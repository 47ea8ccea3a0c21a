"""use_sim_time: the clock and timers follow /clock, not the wall clock."""

from __future__ import annotations

import time

from nh_dds_runtime.seam import ClockType, Node, Time, import_message
from runtime_helpers import spin_until

Clock = import_message("rosgraph_msgs/msg/Clock")


def _publish_clock(pub, seconds: float) -> None:
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(int(round(seconds * 1e9)), 1_000_000_000)
    pub.publish(msg)


def test_timer_fires_on_sim_time(ros) -> None:
    ros.try_shutdown()
    ros.init(args=["prog", "--ros-args", "-p", "sim_node:use_sim_time:=true"])
    sim = Node("sim_node")
    driver = Node("clock_driver")  # not on sim time: the node prefix limits the override
    assert sim.get_parameter("use_sim_time").value is True
    assert driver.get_parameter("use_sim_time").value is False
    fired: list[int] = []
    sim.create_timer(1.0, lambda: fired.append(sim.get_clock().now().nanoseconds))
    clock_pub = driver.create_publisher(Clock, "/clock", 10)
    executor = ros.get_global_executor()
    executor.add_node(driver)
    assert spin_until(ros, sim, lambda: clock_pub.get_subscription_count() == 1, 5)

    t_wall = time.monotonic()
    sim_t = 0.0
    for _ in range(50):  # 5 s of simulated time in a fraction of that on the wall
        sim_t += 0.1
        _publish_clock(clock_pub, sim_t)
        target = int(round(sim_t * 1e9))
        assert spin_until(ros, sim, lambda t=target: sim.get_clock().now().nanoseconds == t, 5)
        for _ in range(3):
            ros.spin_once(sim, timeout_sec=0)
    wall = time.monotonic() - t_wall
    assert [round(t / 1e9, 1) for t in fired] == [1.0, 2.0, 3.0, 4.0, 5.0], (fired, wall)
    assert sim.get_clock().now() == Time(seconds=5, clock_type=ClockType.ROS_TIME)

    # the wall clock moves on, sim time does not: no more callbacks
    spin_until(ros, sim, lambda: False, 1.3)
    assert len(fired) == 5

    # sim time jumps back (simulation reset): the timer restarts from the new time
    _publish_clock(clock_pub, 0.5)
    assert spin_until(ros, sim, lambda: sim.get_clock().now().nanoseconds == 500_000_000, 5)
    _publish_clock(clock_pub, 1.4)
    spin_until(ros, sim, lambda: sim.get_clock().now().nanoseconds == 1_400_000_000, 5)
    spin_until(ros, sim, lambda: False, 0.1)
    assert len(fired) == 5
    _publish_clock(clock_pub, 1.6)
    assert spin_until(ros, sim, lambda: len(fired) == 6, 5)
    assert round(fired[-1] / 1e9, 1) == 1.6


def test_wall_timer_rate(ros) -> None:
    node = Node("wall")
    stamps: list[float] = []
    node.create_timer(0.02, lambda: stamps.append(time.monotonic()))
    spin_until(ros, node, lambda: len(stamps) >= 25, 5)
    assert len(stamps) >= 25
    span = stamps[24] - stamps[0]
    assert 0.40 <= span <= 0.75, span  # 24 periods of 20 ms (loaded CI machines: generous)
