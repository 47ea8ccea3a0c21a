"""The topics of the node graph, as the nodes name them (ROS-free, import anywhere).

Names are relative, as ros2_control's broadcasters and controllers write them
(``joint_states``, ``odom``, ``effort_controller/commands``; the tracker's
``~/diagnostics``), so ``__ns:=/robot1`` moves a whole robot into its namespace. ``/clock``
is absolute (ROS's one simulated-time topic); the graph runner remaps it into the
namespace of a namespaced lockstep run, whose plant owns that robot's time.
"""

from __future__ import annotations

#: topic as the nodes name it -> type
GRAPH_TOPICS: dict[str, str] = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "joint_states": "sensor_msgs/msg/JointState",
    "odom": "nav_msgs/msg/Odometry",
    "desired_velocity": "nh_msgs/msg/ReducedVelocityStamped",
    "effort_controller/commands": "std_msgs/msg/Float64MultiArray",
    "adaptive_tracker/diagnostics": "nh_msgs/msg/TrackerDiagnostics",
}


def resolve(topic: str, namespace: str = "/") -> str:
    """Fully qualified name of a graph topic in ``namespace`` (no remapping, no ``~``)."""
    if topic.startswith("/"):
        return topic
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    return f"{ns}/{topic}"


def unqualified(fqn: str, namespace: str = "/") -> str:
    """The graph's own name of a fully qualified topic (``/robot1/odom`` -> ``/odom``)."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    return fqn[len(ns):] if ns and fqn.startswith(ns + "/") else fqn


def detect_namespace(topics: list[str] | set[str] | dict) -> str:
    """The robot namespace of a bag's topics (``/robot1`` for ``/robot1/joint_states``,
    "" for the root namespace or when the state topics are not there)."""
    names = set(topics)
    for leaf in ("/joint_states", "/odom", "/desired_velocity"):
        if leaf in names:
            return ""
        found = sorted(n[: -len(leaf)] for n in names if n.endswith(leaf))
        if len(found) == 1:
            return found[0]
    return ""
