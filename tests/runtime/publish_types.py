"""Child process: publish one deterministic sample of every message type, then linger.

Topics are /types/<pkg>_<Type> (transient-local, so a late subscriber still gets them),
plus /types/long: a 10k-element ReducedVelocityStamped (fragmented on the wire).
Values come from msg_values.build with the seed given on the command line.
"""

from __future__ import annotations

import sys

import numpy as np
from msg_values import EXTRA_TYPES, USED_TYPES, build
from nh_dds_runtime.seam import (
    DurabilityPolicy,
    ExternalShutdownException,
    Node,
    QoSProfile,
    rclpy,
)

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def topic_for(typename: str) -> str:
    pkg, _, name = typename.split("/")
    return f"/types/{pkg}_{name}"


def main() -> None:
    seed, linger = int(sys.argv[1]), float(sys.argv[2])
    rclpy.init(args=sys.argv)
    node = Node("type_publisher")
    keep = []
    for typename in USED_TYPES + EXTRA_TYPES:
        msg, _ = build(typename, np.random.default_rng(seed))
        pub = node.create_publisher(type(msg), topic_for(typename), LATCHED)
        pub.publish(msg)
        keep.append(pub)
    long_msg, _ = build("nh_msgs/msg/ReducedVelocityStamped", np.random.default_rng(seed), "long")
    pub = node.create_publisher(type(long_msg), "/types/long", LATCHED)
    pub.publish(long_msg)
    print("READY", flush=True)
    node.create_timer(linger, rclpy.try_shutdown)
    try:
        rclpy.spin(node)
    except ExternalShutdownException:
        pass
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
