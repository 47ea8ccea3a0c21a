"""A run's bag directory with the real rosbag2 of Jazzy, and the recorder on real rclpy.

* the graph runs with every node, the recorder too, on real rclpy (rmw_cyclonedds_cpp);
* ``ros2 bag info <run>/bag`` reads its metadata.yaml and file (rosbag2_storage_mcap);
* ``ros2 bag play <run>/bag`` republishes it: a subscriber receives every /joint_states;
* the recorder on rclpy imports neither cyclonedds nor rosbags (the runtime's pip
  packages; they are blocked here), and its schemas are the installed ``.msg`` files
  (ament index ``share/<pkg>/msg``), comments included, as rosbag2 writes them.
"""

from __future__ import annotations

import os
import re
import signal
import textwrap
import time

import pytest
import yaml
from nh_bag.message_definition import ament_msg_text, message_definition_text
from nh_bag.reader import open_bag
from nh_bringup.graph_config import CONFIG_DIR, GraphRun

T_FINAL = 1.0
STEPS = round(T_FINAL / 0.002)


@pytest.fixture
def rclpy_run(ros2, tmp_path):
    """A recorded lockstep run with every node (recorder included) on real rclpy."""
    backends = dict.fromkeys(["plant", "kinematic_stabilizer", "adaptive_tracker",
                              "recorder"], "rclpy")
    run = GraphRun(system="two_wheel", run_dir=tmp_path / "run",
                   params_file=CONFIG_DIR / "two_wheel.yaml",
                   overrides=["system:=two_wheel", f"t_final:={T_FINAL}"], record=True,
                   quiet=True, timeout=300.0, domain_id=ros2.domain, backends=backends)
    summary = ros2.run_graph(run)
    assert summary["nodes"]["recorder"]["backend"] == "rclpy"
    assert summary["recording"]["dropped"] == 0, summary["recording"]
    return run.run_dir / "bag"


def test_ros2_bag_info_and_play_of_a_run_recorded_on_rclpy(ros2, rclpy_run) -> None:
    bag = rclpy_run
    info = ros2.run(["ros2", "bag", "info", str(bag)], timeout=120).stdout
    assert re.search(r"Storage id:\s+mcap", info), info
    assert re.search(rf"Messages:\s+{6 * (STEPS + 1)}\b", info), info
    for topic in ("/clock", "/joint_states", "/odom", "/desired_velocity",
                  "/effort_controller/commands", "/adaptive_tracker/diagnostics"):
        assert re.search(rf"Topic: {re.escape(topic)} \| Type: \S+ \| Count: {STEPS + 1}\b",
                         info), (topic, info)
    # the offered QoS and publish times are what rosbag2 records
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    for entry in meta["topics_with_message_count"]:
        (profile,) = entry["topic_metadata"]["offered_qos_profiles"]
        assert profile["reliability"] == "reliable"
        assert profile["depth"] == (10 if entry["topic_metadata"]["name"] == "/clock" else 100)
        assert entry["topic_metadata"]["type_description_hash"].startswith("RIHS01_")

    # ros2 bag play of the directory; a subscriber of the project's runtime counts.
    from nh_dds_runtime.seam import HistoryPolicy, Node, QoSProfile, import_message, rclpy

    rclpy.init(args=[], domain_id=ros2.domain)
    got: list[bytes] = []
    try:
        node = Node("bag_play_listener")
        node.create_subscription(import_message("sensor_msgs/msg/JointState"), "/joint_states",
                                 got.append, QoSProfile(depth=1000,
                                                        history=HistoryPolicy.KEEP_ALL),
                                 raw=True)
        play = ros2.popen(["ros2", "bag", "play", str(bag), "--delay", "3", "--rate", "2"],
                          start_new_session=True)
        deadline = time.monotonic() + 120
        while play.poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        if play.poll() is None:
            os.killpg(play.pid, signal.SIGINT)
        out = play.communicate(timeout=30)[0]
        assert play.returncode == 0, out
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    with open_bag(bag) as b:
        recorded = [m.data for m in b.messages(["/joint_states"])]
    assert got == recorded, f"received {len(got)} of {len(recorded)} /joint_states"


BLOCKED_RECORDER = textwrap.dedent("""
    import sys

    class Block:  # the ROS-free runtime's pip packages must not be needed on rclpy
        @staticmethod
        def find_spec(name, path=None, target=None):
            if name.split(".")[0] in ("cyclonedds", "rosbags"):
                raise ImportError(f"{name} is blocked: not a dependency of the recorder on rclpy")
            return None

    sys.meta_path.insert(0, Block)
    from nh_bringup.recorder_node import main
    main(["recorder", *sys.argv[1:]])
""")


def test_recorder_on_rclpy_uses_declared_dependencies_and_installed_msg_files(
        ros2, tmp_path) -> None:
    bag = tmp_path / "bag"
    rec = ros2.popen([ros2.python, "-c", BLOCKED_RECORDER, "--ros-args", "-p",
                      f"bag_path:={bag}"], start_new_session=True)
    pub = ros2.popen(["ros2", "topic", "pub", "-r", "20", "-t", "40",
                      "/effort_controller/commands", "std_msgs/msg/Float64MultiArray",
                      "{data: [1.0, 2.0]}"], start_new_session=True)
    try:
        pub_out = pub.communicate(timeout=120)[0]
        assert pub.returncode == 0, pub_out
        time.sleep(0.5)
    finally:
        for p in (pub, rec):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
    out = rec.communicate(timeout=30)[0]
    assert rec.returncode == 0, out
    assert "blocked" not in out, out
    with open_bag(bag) as b:
        counts = b.counts()
        assert counts.get("/effort_controller/commands", 0) >= 30, (counts, out)
        schema = next(s for s in b.schemas.values() if s.name == "std_msgs/msg/Float64MultiArray")
    # rosbag2's concatenation of the installed files (ament index), comments included
    env = ros2.env()
    saved = os.environ.get("AMENT_PREFIX_PATH")
    os.environ["AMENT_PREFIX_PATH"] = env["AMENT_PREFIX_PATH"]
    try:
        expected = message_definition_text("std_msgs/msg/Float64MultiArray", None, ament_msg_text)
        own = ament_msg_text("std_msgs/msg/Float64MultiArray")
    finally:
        if saved is None:
            os.environ.pop("AMENT_PREFIX_PATH", None)
        else:
            os.environ["AMENT_PREFIX_PATH"] = saved
    assert schema.data.decode() == expected
    assert own is not None and schema.data.decode().startswith(own)
    assert "# Please look at the MultiArrayLayout message definition" in expected
    assert "MSG: std_msgs/MultiArrayDimension" in expected
