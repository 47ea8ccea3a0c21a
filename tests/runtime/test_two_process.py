"""Every message type crosses a process boundary over DDS on loopback, values intact."""

from __future__ import annotations

import numpy as np
from msg_values import EXTRA_TYPES, USED_TYPES, build
from nh_dds_runtime.seam import Node
from publish_types import LATCHED, topic_for
from runtime_helpers import child_env, spin_until, start_helper

SEED = 1234


def test_all_types_between_processes(ros, domain_id) -> None:
    child = start_helper("publish_types.py", [str(SEED), "20"], child_env(domain_id))
    try:
        node = Node("type_checker")
        received: dict[str, object] = {}
        expected: dict[str, object] = {}
        for typename in USED_TYPES + EXTRA_TYPES:
            msg, _ = build(typename, np.random.default_rng(SEED))
            expected[typename] = msg
            node.create_subscription(type(msg), topic_for(typename),
                                     lambda m, t=typename: received.__setitem__(t, m), LATCHED)
        long_msg, _ = build("nh_msgs/msg/ReducedVelocityStamped", np.random.default_rng(SEED),
                            "long")
        node.create_subscription(type(long_msg), "/types/long",
                                 lambda m: received.__setitem__("long", m), LATCHED)
        expected["long"] = long_msg
        ok = spin_until(ros, node, lambda: len(received) == len(expected), timeout=20)
        if not ok:
            child.kill()
            _, err = child.communicate(timeout=10)
            raise AssertionError(f"missing: {sorted(set(expected) - set(received))}\n{err}")
        for key, msg in expected.items():
            assert received[key] == msg, key
        assert len(received["long"].v_d) == 10_000
    finally:
        child.kill()
        child.communicate(timeout=10)
