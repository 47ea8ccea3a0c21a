"""A separate process that publishes hostile or rogue messages into a running graph.

    python hostile_publisher.py MODE SECONDS [RATE_HZ]

MODE (two-wheel robot, ROS time stamps, on this process's ROS_DOMAIN_ID):

- ``stamps``: /joint_states + /odom pairs whose stamps cycle through far future
  (+1e6 s), an hour in the past, negative (-5 s) and zero;
- ``huge``: /joint_states + /odom pairs with current stamps and a 1e308 position, and
  /desired_velocity with v_d = 1e308;
- ``commands``: /effort_controller/commands [1e308, -1e308];
- ``states``: valid but conflicting /joint_states + /odom (current stamps, the robot
  somewhere else) -- a rogue publisher no validation can refuse;
- ``oversize``: /joint_states with 1e6 joint names (19.6 MB) and with 8 MB position
  arrays, alternating, each serialized once, SECONDS x 2 of them (at most two a second:
  a count, not a time, so a loaded machine stretches the attack instead of shortening
  it); this process's own Cyclone has no sample size limit (``CYCLONEDDS_URI``), so the
  samples do go out;
- ``foreign``: valid /adaptive_tracker/diagnostics (as if a second tracker) and /odom
  whose frame id is not UTF-8 (valid CDR, undecodable), for a recorded graph; it waits
  until the recorder has acknowledged every message.

It prints ``matched <wall s>`` once every publisher has a subscriber, ``start <wall s>``
at its first message and ``done <count>`` at the end.
"""

from __future__ import annotations

import os
import sys
import time

from nh_dds_runtime.seam import QoSProfile, ReliabilityPolicy, rclpy
from reliability_helpers import (
    FakeRobot,
    Float64MultiArray,
    JointState,
    Odometry,
    ReducedVelocityStamped,
    TrackerDiagnostics,
    bad_utf8,
)

#: The applied efforts a rogue state carries (the plant's never are these).
MARK_EFFORT = (0.125, -0.125)


def main() -> None:
    mode, seconds = sys.argv[1], float(sys.argv[2])
    rate = float(sys.argv[3]) if len(sys.argv) > 3 else 100.0
    if mode == "oversize":  # loopback as the runtime's default, without MaxSampleSize
        # What is measured is the receivers' cost: building and fragmenting 20 MB samples
        # here must not take the graph's CPU on a 2-core machine.
        os.nice(10)
        os.environ["CYCLONEDDS_URI"] = (
            "<CycloneDDS><Domain id='any'><General><Interfaces><NetworkInterface name='lo'/>"
            "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
            "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32"
            "</MaxAutoParticipantIndex><Peers><Peer address='127.0.0.1'/></Peers>"
            "</Discovery></Domain></CycloneDDS>")
    rclpy.init(args=[])
    node = FakeRobot("two_wheel", name=f"hostile_{mode}", publish=False, listen=())
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    pubs = {}
    if mode in ("stamps", "huge", "states", "oversize"):
        pubs["js"] = node.create_publisher(JointState, "/joint_states", qos)
        pubs["od"] = node.create_publisher(Odometry, "/odom", qos)
    if mode == "huge":
        pubs["vd"] = node.create_publisher(ReducedVelocityStamped, "/desired_velocity", qos)
    if mode == "commands":
        pubs["cmd"] = node.create_publisher(Float64MultiArray, "/effort_controller/commands",
                                            qos)
    if mode == "foreign":
        pubs["diag"] = node.create_publisher(TrackerDiagnostics,
                                             "/adaptive_tracker/diagnostics", qos)
        pubs["od"] = node.create_publisher(Odometry, "/odom", qos)
    # foreign: /odom has the stabilizer, the tracker and (subscribing last) the recorder
    wanted = {"od": 3} if mode == "foreign" else {}
    deadline = time.monotonic() + 30.0
    while (time.monotonic() < deadline
           and not all(p.get_subscription_count() >= wanted.get(k, 1)
                       for k, p in pubs.items())):
        rclpy.spin_once(node, timeout_sec=0.05)
    print(f"matched {time.time():.6f}", flush=True)
    fakes = [lambda now: now + 10**15, lambda now: now - 3600 * 10**9,
             lambda now: -5 * 10**9, lambda now: 0]
    if mode == "oversize":
        del pubs["od"]
        big_names = node.state_msgs([0.0, 0.0, 0.0], None, time.time_ns())[0]
        big_names.name = [f"joint_{i}" for i in range(10**6)]
        big_names.position = big_names.velocity = big_names.effort = []
        big_arrays = node.state_msgs([0.0, 0.0, 0.0], None, time.time_ns())[0]
        big_arrays.position = [0.0] * 10**6
        oversize = [big_names.serialize(), big_arrays.serialize()]
        print(f"sizes {len(oversize[0])} {len(oversize[1])}", flush=True)
        rate = min(rate, 2.0)
    count = 0
    end = time.monotonic() + seconds
    total = round(seconds * rate) if mode == "oversize" else None
    while (count < total) if total is not None else (time.monotonic() < end):
        now = time.time_ns()
        if count == 0:
            print(f"start {time.time():.6f}", flush=True)
        if mode == "stamps":
            js, od = node.state_msgs([5.0, 5.0, 3.0], None, fakes[count % len(fakes)](now))
        elif mode == "huge":
            js, od = node.state_msgs([0.0, 0.0, 0.0], None, now)
            js.position = [1e308, -1e308]
            od.pose.pose.position.x = 1e308
            pubs["vd"].publish(node.vd_msg([1e308, -1e308], now))
        elif mode == "states":
            js, od = node.state_msgs([2.0, -2.0, 1.0], [0.5, 0.0], now)
            js.effort = list(MARK_EFFORT)  # lets the test's monitor tell them apart
        if mode == "oversize":
            pubs["js"].publish(oversize[count % 2])
        elif "js" in pubs:
            pubs["js"].publish(js)
            pubs["od"].publish(od)
        if mode == "commands":
            pubs["cmd"].publish(Float64MultiArray(data=[1e308, -1e308]))
        if mode == "foreign":
            pubs["diag"].publish(TrackerDiagnostics())
            od = node.state_msgs([0.0, 0.0, 0.0], None, now)[1]
            od.header.frame_id = "\x01\x01"
            pubs["od"].publish(bad_utf8(od))
        count += 1
        time.sleep(1.0 / rate)
    if mode == "foreign":
        for pub in pubs.values():
            pub.wait_for_all_acked(10.0)
    print(f"done {count}", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
