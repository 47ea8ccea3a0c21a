"""Publication order of recorded messages: bursts undone, restarts kept apart."""

from __future__ import annotations

from nh_analysis.timeline import publication_order, topic_ranks


def test_interleaved_bursts_are_put_back_in_stamp_order() -> None:
    # log order: js 1..4 in a burst, then odom 1..4 (what the recorder can log)
    topics = ["/clock", "/joint_states", "/joint_states", "/joint_states", "/joint_states",
              "/odom", "/odom", "/odom", "/odom", "/effort_controller/commands"]
    stamps = [1, 1, 2, 3, 4, 1, 2, 3, 4, None]
    order = publication_order(stamps, topic_ranks(topics))
    assert [(topics[i], stamps[i]) for i in order] == [
        ("/clock", 1), ("/joint_states", 1), ("/odom", 1), ("/joint_states", 2), ("/odom", 2),
        ("/joint_states", 3), ("/odom", 3), ("/joint_states", 4), ("/odom", 4),
        ("/effort_controller/commands", None)]


def test_clock_ranks_first_and_restarts_do_not_interleave() -> None:
    s = 10**9
    topics = ["/odom", "/clock", "/odom", "/clock", "/odom", "/clock"]
    stamps = [5 * s, 5 * s, 6 * s, 0, 0, 1]  # a plant restart: stamps fall back to 0
    order = publication_order(stamps, topic_ranks(topics))
    assert order == [1, 0, 2, 3, 4, 5]
