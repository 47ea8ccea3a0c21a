"""What one graph run is: its nodes, :class:`GraphRun` and each node's arguments.

The graph's nodes (plant, stabilizer, tracker, and the recorder and live-view bridge
when asked for) and the module each one runs, :class:`GraphRun` (the configuration of
one run: system, params file, overrides, backends, composition, namespace), and the
``--ros-args`` the runner gives each node: the params file, the overrides addressed to
the node, what the runner itself adds (the plant's start condition, the bag path) and,
under a namespace, a params file per process keyed by the namespaced node names.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from nh_dds_runtime.network import domain_id_from_env
from nh_node_tools.schema import load_schema

CONFIG_DIR = Path(__file__).resolve().parent.parent / "config"
NODES = (
    ("plant", "nh_plant.plant_node"),
    ("kinematic_stabilizer", "nh_kinematic_stabilizer.stabilizer_node"),
    ("adaptive_tracker", "nh_adaptive_tracker.tracker_node"),
)
RECORDER = ("recorder", "nh_bringup.recorder_node")
LIVE = ("foxglove_bridge", "nh_bringup.foxglove_bridge_node")
NODE_NAMES = frozenset(name for name, _ in (*NODES, RECORDER, LIVE))
BAG_DIR = "bag"  # the run's rosbag2 bag directory: <run>/bag/{metadata.yaml,bag_0.mcap}
SYSTEMS = tuple(load_schema("plant")["system"].choices or ())  # plant_parameters.yaml
BACKENDS = ("rclpy", "dds")
DEFAULT_COMPOSE = "plant,kinematic_stabilizer,adaptive_tracker"
MODULES = dict((*NODES, RECORDER, LIVE))


@dataclass
class GraphRun:
    """Configuration of one graph run."""

    system: str
    run_dir: Path
    params_file: Path
    overrides: list[str] = field(default_factory=list)
    record: bool = True
    progress_period: float = 2.0
    domain_id: int | None = None
    quiet: bool = False
    timeout: float = 0.0  # wall seconds, 0 = none
    #: node name -> "rclpy" or "dds"; nodes not named inherit NH_ROS_BACKEND.
    backends: dict[str, str] = field(default_factory=dict)
    #: groups of nodes that share one process (a container); others run alone.
    compose: list[list[str]] = field(default_factory=list)
    #: a container's nodes hand samples to each other without DDS (the runtime only;
    #: False: the container's --no-intra-process, everything over DDS)
    intra_process: bool = True
    #: the robot's namespace ("" = none): every node runs under it (``__ns``), topics are
    #: relative, and a lockstep plant's /clock becomes <namespace>/clock.
    namespace: str = ""
    #: serve the graph's topics to Foxglove / Lichtblick (foxglove_bridge node)
    live: bool = False
    live_port: int = 8765

    def __post_init__(self) -> None:
        # refused here, not by every node after it has started (as the CLI refuses it)
        if self.domain_id is not None:
            domain_id_from_env(self.domain_id)

    @property
    def bag_dir(self) -> Path:
        return self.run_dir / BAG_DIR

    def processes(self) -> list[list[str]]:
        """The nodes of each process, recorder first (it must subscribe before the
        plant starts), in the order they are started."""
        names = (([RECORDER[0]] if self.record else []) + [name for name, _ in NODES]
                 + ([LIVE[0]] if self.live else []))
        groups = [[n for n in g if n in names] for g in self.compose]
        grouped = {n for g in groups for n in g}
        out, seen = [], set()
        for n in names:
            if n in seen:
                continue
            group = next((g for g in groups if n in g), [n]) if n in grouped else [n]
            out.append(group)
            seen.update(group)
        return out

    def node_args(self, name: str, summary: Path) -> list[str]:
        # Overrides are addressed to the node (``node:name:=value``) so that they
        # win over the node's own section of the params file on both backends.
        # ``node:name:=value`` in the overrides is for that node only.
        args = ["--ros-args", "--params-file", str(self.params_file)]
        for ov in [*self.overrides, f"summary_file:={summary}"]:
            target, sep, rest = ov.partition(":")
            if sep and target in NODE_NAMES and not rest.startswith("="):
                if target == name:
                    args += ["-p", ov]
                continue
            args += ["-p", f"{name}:{ov}"]
        return args


def namespaced_args(run: GraphRun, args: list[str], child: str) -> list[str]:
    """A namespaced process's arguments: rcl matches a params file's ``plant:`` section and
    a ``-p plant:x:=v`` against ``/plant`` only, not ``/robot1/plant``; so the runner
    writes one params file per process with the shipped sections keyed by the
    namespaced node names and every ``-p`` merged in, and passes ``__ns`` (and, in
    lockstep, ``/clock:=<ns>/clock``: this robot's plant owns its simulated time)."""
    import yaml
    from nh_dds_runtime.params_yaml import parse_param_value, read_params_document

    ns = "/" + run.namespace.strip("/")
    doc = read_params_document(run.params_file)
    out: dict[str, dict] = {}
    for key, section in doc.items():
        fqn = key if key.startswith("/*") else f"{ns}/{key.lstrip('/')}"  # wildcards stay
        out.setdefault(fqn, {"ros__parameters": {}})["ros__parameters"].update(
            section.get("ros__parameters", {}))
    rest: list[str] = []
    i = 0
    while i < len(args):
        if args[i] == "-p" and i + 1 < len(args):
            target, _, rule = args[i + 1].partition(":")
            name, _, text = rule.partition(":=")
            value = parse_param_value(text, f"-p {args[i + 1]}")
            out.setdefault(f"{ns}/{target}", {"ros__parameters": {}})[
                "ros__parameters"][name] = value
            i += 2
        elif args[i] in ("--ros-args",):
            i += 1
        elif args[i] == "--params-file":
            i += 2
        else:
            rest.append(args[i])
            i += 1
    path = run.run_dir / f"{child}.params.yaml"
    path.write_text(yaml.safe_dump(out, sort_keys=False))
    remaps = ["-r", f"__ns:={ns}", "-r", f"/clock:={ns}/clock"]
    return [*rest, "--ros-args", "--params-file", str(path), *remaps]


def node_extra_args(run: GraphRun, name: str) -> list[str]:
    """Arguments the runner adds for one node (its bag path, the plant's start condition)."""
    if name == "plant":
        # The plant starts once stabilizer, tracker (and recorder) subscribe; a recording
        # lockstep plant also waits for the recorder's /clock reader (it may match after
        # the state readers: a CI run lost the first 51 clock messages of a busy domain).
        return ["-p", f"plant:expected_subscribers:={3 if run.record else 2}",
                "-p", f"plant:expected_clock_subscribers:={1 if run.record else 0}"]
    if name == RECORDER[0]:
        return ["-p", f"recorder:bag_path:={run.bag_dir}",
                "-p", f"recorder:metadata_file:={run.run_dir / 'run_params.yaml'}"]
    if name == LIVE[0]:
        return ["-p", f"foxglove_bridge:port:={run.live_port}"]
    return []
