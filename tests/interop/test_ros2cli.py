"""Real ``ros2`` commands against runtime nodes give what they give against rclpy nodes.

The project's nodes run as real processes twice, side by side on two private domains:
on this runtime (``NH_ROS_BACKEND=dds``) and on real rclpy (rmw_cyclonedds_cpp). The
real side sets nothing but ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and its domain.
Every command runs against both and the outputs must be equal (after blanking what
differs in every run: GIDs, the CLI's own node name, stamps and values of live data):
``ros2 node list/info``, ``topic list -t``, ``topic info -v`` (whose type hashes must
also be rosidl's), ``service list``, ``param list/get/set/describe/dump`` on every
node, without the daemon (``--no-daemon``) and with a daemon on the test's domain.
Data-path commands are checked for effect: ``topic hz`` (the realtime plant at
~500 Hz), ``topic echo --once``, ``topic pub`` (efforts accelerate the plant),
``topic echo /rosout`` (the nodes' log lines).

The plant runs alone in realtime (``expected_subscribers:=0``: it does not wait for
controllers); the controllers run in their default lockstep mode without a plant,
so they idle.
"""

from __future__ import annotations

import json
import re
import time

import pytest
import yaml
from ros2cli_helpers import Graph, finish, poll, run_batch, run_on, without_gids

BACKENDS = ("dds", "rclpy")
PLANT_ARGS = ["-p", "mode:=realtime", "-p", "expected_subscribers:=0", "-p", "t_final:=0.0",
              "-p", "stats_window:=2.0"]
CONTROLLERS = {"kinematic_stabilizer": [], "adaptive_tracker": []}
ALL_NODES = ("plant", *CONTROLLERS)
PARAMETER_SERVICES = ("describe_parameters", "get_parameter_types", "get_parameters",
                      "get_type_description", "list_parameters", "set_parameters",
                      "set_parameters_atomically")
# per node: a parameter to describe/get, and one it reads at start-up only (read-only)
PROBES = {"plant": ("initial_state", "dt"), "kinematic_stabilizer": ("goal", "eps"),
          "adaptive_tracker": ("k", "sigma")}


def _start(ros2_session, nodes: dict[str, list[str]], salt: int) -> dict[str, Graph]:
    graphs: dict[str, Graph] = {}
    try:
        for i, backend in enumerate(BACKENDS):
            graphs[backend] = Graph.start(ros2_session, backend, nodes, salt=salt + i)
        for graph in graphs.values():
            graph.wait_for_nodes()
    except BaseException:
        for graph in graphs.values():
            graph.stop()
        raise
    return graphs


@pytest.fixture(scope="module")
def plants(ros2_session):
    graphs = _start(ros2_session, {"plant": PLANT_ARGS}, salt=1)
    yield graphs
    for graph in graphs.values():
        graph.stop()


@pytest.fixture(scope="module")
def controllers(ros2_session):
    graphs = _start(ros2_session, CONTROLLERS, salt=3)
    yield graphs
    for graph in graphs.values():
        graph.stop()


def _graphs_of(node: str, plants, controllers) -> dict[str, Graph]:
    return plants if node == "plant" else controllers


def _same(outputs: dict[str, str], what: str) -> str:
    assert outputs["dds"] == outputs["rclpy"], (
        f"{what} differs\n--- runtime (dds):\n{outputs['dds']}\n--- rclpy:\n{outputs['rclpy']}")
    return outputs["dds"]


def _json_hash(ros2_session, type_name: str) -> str:
    """rosidl's hash of a type, from the real install's ``<pkg>/<kind>/<Type>.json``."""
    pkg, kind, name = type_name.split("/")
    for prefix in ros2_session.base_env["AMENT_PREFIX_PATH"].split(":"):
        path = f"{prefix}/share/{pkg}/{kind}/{name}.json"
        try:
            with open(path) as f:
                return json.load(f)["type_hashes"][0]["hash_string"]
        except FileNotFoundError:
            continue
    raise AssertionError(f"no {pkg}/{kind}/{name}.json under AMENT_PREFIX_PATH")


# --------------------------------------------------------------------------- graph


def test_node_list_info_topic_and_service_list(plants, controllers) -> None:
    where = {"plants": plants, "controllers": controllers}
    lines = [(w, f"ros2 {verb} --no-daemon") for w in where
             for verb in ("node list", "topic list -t", "service list -t")]
    lines += [("plants" if n == "plant" else "controllers", f"ros2 node info /{n} --no-daemon")
              for n in ALL_NODES]
    started = [(w, line, {b: g.cli(line) for b, g in where[w].items()}) for w, line in lines]
    out = {(w, line.split(" --")[0]): _same({b: finish(p).stdout for b, p in procs.items()},
                                            f"{w}: {line}")
           for w, line, procs in started}
    assert out["plants", "ros2 node list"].split() == ["/plant"]
    assert out["controllers", "ros2 node list"].split() == sorted(f"/{n}" for n in CONTROLLERS)
    services = [line.split()[0] for line in out["controllers", "ros2 service list -t"].split("\n")
                if line]
    assert services == sorted(f"/{n}/{s}" for n in CONTROLLERS for s in PARAMETER_SERVICES)
    assert "/plant/list_parameters [rcl_interfaces/srv/ListParameters]" in out[
        "plants", "ros2 service list -t"]
    assert "/desired_velocity [nh_msgs/msg/ReducedVelocityStamped]" in out[
        "controllers", "ros2 topic list -t"]
    info = out["plants", "ros2 node info /plant"]
    assert "/joint_states: sensor_msgs/msg/JointState" in info
    assert "/rosout: rcl_interfaces/msg/Log" in info
    assert "/plant/get_type_description: type_description_interfaces/srv/" in info


def _endpoint_blocks(text: str) -> list[str]:
    """``ros2 topic info -v`` as paragraphs, each section's endpoints sorted (their
    discovery order varies)."""
    text = re.sub(r"_ros2cli_\w+", "_ros2cli_", without_gids(text))
    out: list[str] = []
    endpoints: list[str] = []
    for paragraph in text.strip().split("\n\n"):
        if paragraph.startswith("Node name: "):
            endpoints.append(paragraph)
            continue
        out += sorted(endpoints) + [paragraph]
        endpoints = []
    return out + sorted(endpoints)


@pytest.mark.parametrize(("where", "topic", "type_name"), [
    ("plants", "/odom", "nav_msgs/msg/Odometry"),
    ("plants", "/joint_states", "sensor_msgs/msg/JointState"),
    ("plants", "/effort_controller/commands", "std_msgs/msg/Float64MultiArray"),
    ("plants", "/rosout", "rcl_interfaces/msg/Log"),
    ("plants", "/parameter_events", "rcl_interfaces/msg/ParameterEvent"),
    ("controllers", "/desired_velocity", "nh_msgs/msg/ReducedVelocityStamped"),
    ("controllers", "/adaptive_tracker/diagnostics", "nh_msgs/msg/TrackerDiagnostics"),
])
def test_topic_info_verbose_and_type_hashes(request, ros2_session, where: str, topic: str,
                                            type_name: str) -> None:
    graphs = request.getfixturevalue(where)
    outputs = run_on(graphs.values(), f"ros2 topic info -v {topic} --no-daemon")
    blocks = {b: _endpoint_blocks(o) for b, o in outputs.items()}
    assert blocks["dds"] == blocks["rclpy"], f"{topic}: {outputs}"
    hashes = set(re.findall(r"Topic type hash: (\S+)", outputs["dds"]))
    assert hashes == {_json_hash(ros2_session, type_name)}, outputs["dds"]
    assert f"Topic type: {type_name}" in outputs["dds"]


# --------------------------------------------------------------------------- data


def _rates(text: str) -> list[float]:
    return [float(r) for r in re.findall(r"average rate: ([0-9.]+)", text)]


_WINDOW = re.compile(r"\[(\d+\.\d+)\] \[plant\]: window \d+: (\d+) steps, .*?, "
                     r"(\d+) missed deadlines")


def _published_rate(log: str, start: float, end: float) -> float | None:
    """Messages per second the plant itself published between two wall times: one per
    period whose deadline it met (a descheduled plant integrates the periods it missed
    and publishes once), from its ``stats_window`` log lines."""
    windows = [(int(steps) - int(missed)) / 2.0 for stamp, steps, missed in _WINDOW.findall(log)
               if start <= float(stamp) <= end]
    return sum(windows) / len(windows) if windows else None


def test_topic_hz_of_the_realtime_plant(plants) -> None:
    """``ros2 topic hz`` sees the rate the plant publishes at: ~500 Hz, less by the
    deadlines this shared machine makes it miss (its own log counts them). Measured
    one backend after the other, up to three times (a best-effort subscriber that gets
    no CPU loses samples too)."""
    for backend, graph in plants.items():
        attempts = []
        for _ in range(3):
            start = time.time()
            out = finish(graph.cli("timeout -s INT 5 ros2 topic hz /joint_states --window 500"),
                         check=False).stdout
            rates = sorted(_rates(out))
            published = _published_rate(graph.log("plant"), start + 2.0, time.time())
            attempts.append((rates, published))
            if len(rates) >= 2 and published and published >= 250.0 and (
                    abs(rates[len(rates) // 2] - published) <= 0.2 * published):
                break
        else:
            raise AssertionError(f"{backend}: ros2 topic hz averages vs the plant's own "
                                 f"publication rate, per attempt: {attempts}")
        assert rates[-1] <= 600.0, rates


def test_topic_echo_once(plants) -> None:
    outputs = run_on(plants.values(), "ros2 topic echo --once /joint_states --no-daemon")
    msgs = {b: yaml.safe_load(o.split("\n---")[0]) for b, o in outputs.items()}
    assert msgs["dds"].keys() == msgs["rclpy"].keys() == {"header", "name", "position",
                                                          "velocity", "effort"}
    for msg in msgs.values():
        assert msg["name"] == ["right_wheel_joint", "left_wheel_joint"]
        assert msg["header"]["frame_id"] == msgs["rclpy"]["header"]["frame_id"]
        assert len(msg["position"]) == len(msg["velocity"]) == 2


def test_topic_pub_drives_the_plant(plants) -> None:
    """Efforts published with ``ros2 topic pub`` reach the plant: it starts moving."""
    echoes = {b: g.cli("ros2 topic echo --once --no-daemon --field twist.twist.linear.x "
                       "--filter 'm > 0.01' /odom")
              for b, g in plants.items()}
    pubs = {b: g.cli("ros2 topic pub -w 1 -r 50 --times 250 /effort_controller/commands "
                     "std_msgs/msg/Float64MultiArray '{data: [5.0, 5.0]}'")
            for b, g in plants.items()}
    try:
        for backend in BACKENDS:
            speed = finish(echoes[backend]).stdout.split("\n---")[0].strip()
            assert float(speed) > 0.01, f"{backend}: {speed}"
    finally:
        for proc in (*pubs.values(), *echoes.values()):
            if proc.poll() is None:
                proc.terminate()
            finish(proc, check=False)


def test_rosout_carries_the_node_log(plants) -> None:
    """The plant's log lines on /rosout, field for field as rcl publishes rclpy's."""
    outputs = run_on(plants.values(), "ros2 topic echo --once --no-daemon "
                     "--filter \"m.msg.startswith('window ')\" /rosout")
    logs = {b: yaml.safe_load(o.split("\n---")[0]) for b, o in outputs.items()}
    for log in logs.values():
        log.pop("stamp")
        log["msg"] = log["msg"].split(":")[0]  # "window N" (the counts differ)
    assert logs["dds"]["name"] == "plant" and logs["dds"]["level"] == 20
    assert {k: v for k, v in logs["dds"].items() if k != "msg"} == {
        k: v for k, v in logs["rclpy"].items() if k != "msg"}, logs


# --------------------------------------------------------------------------- parameters


def _undeclared_names_blanked(result) -> str:
    """Output of a ``ros2`` command; the names in an "undeclared parameter(s)" refusal
    blanked. (rclpy Jazzy's list there misses the first name -- a generator consumed by
    ``any()`` in ``_check_undeclared_parameters`` -- so it says ``[]`` for one unknown
    parameter; the runtime names it.)"""
    return re.sub(r"(undeclared parameter\(s\)): .*", r"\1: <names>", result.stdout + result.stderr)


def _param_lines(node: str) -> list[str]:
    shown, read_only = PROBES[node]
    lines = [f"ros2 param list /{node}", f"ros2 param dump /{node}",
             f"ros2 param describe /{node} {shown} {read_only} use_sim_time "
             "start_type_description_service",
             f"ros2 param get /{node} {shown}",
             f"ros2 param set /{node} {read_only} 0.5"]
    if node == "plant":  # the same answers from the other nodes add nothing
        lines += [f"ros2 param set /{node} use_sim_time false",
                  f"ros2 param set /{node} not_a_parameter 1"]
    return [f"{line} --no-daemon" for line in lines]


def test_param_verbs_on_every_node(plants, controllers) -> None:
    jobs = [(node, line, backend) for node in ALL_NODES for line in _param_lines(node)
            for backend in BACKENDS]
    results = run_batch([(_graphs_of(n, plants, controllers)[b], line) for n, line, b in jobs],
                        check=False)
    got: dict[tuple[str, str], dict[str, str]] = {}
    for (node, line, backend), result in zip(jobs, results, strict=True):
        got.setdefault((node, line), {})[backend] = _undeclared_names_blanked(result)
    for node in ALL_NODES:
        shown, read_only = PROBES[node]
        out = [_same(got[node, line], line) for line in _param_lines(node)]
        names = out[0].split()
        assert {"use_sim_time", "start_type_description_service", shown, read_only} <= set(
            names)
        dumped = yaml.safe_load(out[1])[f"/{node}"]["ros__parameters"]
        assert dumped["use_sim_time"] is False and read_only in dumped
        assert "Read only: true" in out[2] and "Description:" in out[2]
        assert out[3].strip()
        assert f"Trying to set a read-only parameter: {read_only}." in out[4]
        if node == "plant":
            assert "Set parameter successful" in out[5]
            assert out[6].startswith("Setting parameter failed: Invalid access to undeclared")


# --------------------------------------------------------------------------- daemon


def test_with_the_daemon(plants) -> None:
    """The same answers through a ``ros2`` daemon (one per graph, on its own domain),
    stopped at the end."""
    lines = ["ros2 node list", "ros2 node info /plant", "ros2 topic list -t",
             "ros2 service list", "ros2 param list /plant"]
    try:
        for proc in [g.cli("ros2 daemon start") for g in plants.values()]:
            finish(proc)
        for backend, graph in plants.items():
            def listed(graph: Graph = graph) -> tuple[bool, str]:
                seen = finish(graph.cli("ros2 node list"), check=False).stdout
                return seen.split() == ["/plant"], seen

            poll(f"{backend}: the daemon lists /plant", listed, explain=graph.diagnosis)
        jobs = [(backend, line) for line in lines for backend in BACKENDS]
        via = run_batch([(plants[b], line) for b, line in jobs])
        direct = run_batch([(plants["dds"], f"{line} --no-daemon") for line in lines])
        for line, no_daemon in zip(lines, direct, strict=True):
            daemon = _same({b: r.stdout for (b, ln), r in zip(jobs, via, strict=True)
                            if ln == line}, f"{line} (through the daemon)")
            assert daemon == no_daemon.stdout, (
                f"{line}\n--- with the daemon:\n{daemon}\n--- without:\n{no_daemon.stdout}")
    finally:
        for proc in [g.cli("ros2 daemon stop") for g in plants.values()]:
            finish(proc, check=False)
