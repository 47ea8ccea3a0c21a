"""Invalid parameters and params files are refused at start-up: one clear line, exit code 2.

Each case runs the node's real ``main`` body (``node_tools.run_node``) in this
process (fast); one case per node also runs as a real process, to see the
process exit code and stderr.
"""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest
from nh_adaptive_tracker.tracker_node import TrackerNode
from nh_kinematic_stabilizer.stabilizer_node import StabilizerNode
from nh_node_tools.node_tools import EXIT_BAD_PARAMETER, run_node
from nh_plant.plant_node import PlantNode

FACTORIES = {"plant": PlantNode, "kinematic_stabilizer": StabilizerNode,
             "adaptive_tracker": TrackerNode}
MODULES = {"plant": "nh_plant.plant_node",
           "kinematic_stabilizer": "nh_kinematic_stabilizer.stabilizer_node",
           "adaptive_tracker": "nh_adaptive_tracker.tracker_node"}

COMMON = [("system:=tricycle", "system"), ("mode:=fast", "mode"),
          ("qos_reliability:=sometimes", "qos_reliability"), ("qos_depth:=0", "qos_depth"),
          ("thread_priority:=100", "thread_priority"), ("thread_priority:=-1", "thread_priority"),
          ("cpu_affinity:=[-2]", "cpu_affinity"), ("cpu_affinity:=[0, -1]", "cpu_affinity"),
          ("cpu_affinity:=fast", "cpu_affinity"), ("cpu_affinity:=[99999]", "cpu_affinity"),
          ("qos_depth:=1.5", "qos_depth")]
BAD = {
    "plant": COMMON + [
        ("dt:=-0.001", "dt"), ("dt:=fast", "dt"), ("substeps:=0", "substeps"),
        ("substeps:=2.5", "substeps"), ("effort_limit:=0.0", "effort_limit"),
        ("command_timeout:=-1.0", "command_timeout"), ("lockstep_timeout:=0.0", "lockstep_timeout"),
        ("initial_state:=[1.0, 2.0]", "initial_state"),
        ("initial_state:=[0.0, 0.0, .nan]", "initial_state"),
        ("drop_probability:=1.5", "drop_probability"), ("dynamics.m:=-1.0", "dynamics.m"),
        ("t_final:=-5.0", "t_final"), ("seed:=-1", "seed"),
        ("initial_state:=[1e308, 0.0, 0.0]", "initial_state"),
        ("dynamics.m:=1e-300", "dynamics.m"), ("dynamics.J:=1e300", "dynamics.J"),
        ("dt:='0.002'", "dt"), ("t_final:=1e400", "t_final"),
    ],
    "kinematic_stabilizer": COMMON + [
        ("law:=pid", "law"), ("eps:=0.0", "eps"), ("singular_margin:=-0.1", "singular_margin"),
        ("goal:=[1.0]", "goal"), ("max_state_age:=-1.0", "max_state_age"),
        ("time_jump:=0.0", "time_jump"), ("kinematics.p1:=-1.0", "kinematics.p1"),
        ("time_scale:=abc", "time_scale"), ("goal:=[1e308, 0.0, 0.0]", "goal"),
        ("eps:=.inf", "eps"),
    ],
    "adaptive_tracker": COMMON + [
        ("law:=computed_torque", "law"), ("k:=0.0", "k"), ("sigma:=-1.0", "sigma"),
        ("beta:=abc", "beta"), ("dt:=0.0", "dt"), ("effort_limit:=-5.0", "effort_limit"),
        ("max_input_age:=-0.1", "max_input_age"), ("stale_check_rate:=0.0", "stale_check_rate"),
        ("anti_windup:=maybe", "anti_windup"), ("qos_depth:=100000", "qos_depth"),
    ],
}
CASES = [(node, value, name) for node, cases in BAD.items() for value, name in cases]


@pytest.fixture
def _restore_sigterm():
    previous = signal.getsignal(signal.SIGTERM)
    yield
    signal.signal(signal.SIGTERM, previous)


@pytest.mark.usefixtures("_restore_sigterm")
@pytest.mark.parametrize(("node", "value", "name"), CASES,
                         ids=[f"{n}-{v}" for n, v, _ in CASES])
def test_bad_parameter_refused(node: str, value: str, name: str, domain_id: int, capfd) -> None:
    code = run_node(FACTORIES[node], node, ["x", "--ros-args", "-p", value])
    err = capfd.readouterr().err
    assert code == EXIT_BAD_PARAMETER, err
    assert f"[{node}] invalid parameters" in err and repr(name) in err, err
    assert "Traceback" not in err


def test_singular_initial_state_refused(domain_id: int, capfd, _restore_sigterm) -> None:
    args = ["x", "--ros-args", "-p", "system:=car", "-p", "initial_state:=[0.0, 0.0, 1.5708, 0.0]"]
    assert run_node(PlantNode, "plant", args) == EXIT_BAD_PARAMETER
    err = capfd.readouterr().err
    assert "parameter 'initial_state'" in err and "chart" in err, err


PARAMS_FILES = {
    "syntax": ("plant:\n  ros__parameters:\n    dt: [1, 2\n", "YAML syntax error at line 4"),
    "duplicate_key": ("plant:\n  ros__parameters:\n    dt: 0.002\n    dt: 0.004\n",
                      "key 'dt' is given twice (lines 3 and 4)"),
    "python_tag": ("plant:\n  ros__parameters:\n    dt: !!python/object/apply:os.system "
                   "['touch /tmp/nh_pwned']\n", "could not determine a constructor"),
    "not_a_mapping": ("- plant\n- 3\n", "--params-file"),
    "null_value": ("/**:\n  ros__parameters:\n    dt:\n", "no value"),
}


@pytest.mark.usefixtures("_restore_sigterm")
@pytest.mark.parametrize("node", list(FACTORIES))
@pytest.mark.parametrize("kind", list(PARAMS_FILES))
def test_malformed_params_file_refused(node: str, kind: str, domain_id: int, tmp_path,
                                       capfd) -> None:
    text, needle = PARAMS_FILES[kind]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    code = run_node(FACTORIES[node], node, ["x", "--ros-args", "--params-file", str(path)])
    err = capfd.readouterr().err
    assert code == EXIT_BAD_PARAMETER, err
    assert f"[{node}] invalid" in err and needle in err, err
    assert "Traceback" not in err
    assert len([ln for ln in err.splitlines() if ln.strip()]) == 1, err


def test_params_files_are_parsed_safely(tmp_path) -> None:
    """No YAML tag can construct Python objects (SafeLoader), in the runtime and in bringup."""
    from nh_bringup.params import node_parameters
    from nh_dds_runtime.params_yaml import ParamsFileError, load_params_file

    path = tmp_path / "evil.yaml"
    path.write_text("plant:\n  ros__parameters:\n    dt: !!python/object/apply:os.getpid []\n")
    with pytest.raises(ParamsFileError):
        load_params_file(path)
    with pytest.raises(ParamsFileError, match="could not determine a constructor"):
        node_parameters(path)  # the same reader


@pytest.mark.parametrize(("node", "value", "name"), [
    ("plant", "effort_limit:=-1.0", "effort_limit"),
    ("kinematic_stabilizer", "system:=tricycle", "system"),
    ("adaptive_tracker", "k:=fast", "k"),
])
def test_process_exits_2_with_one_clear_line(node: str, value: str, name: str,
                                             domain_id: int) -> None:
    proc = subprocess.run([sys.executable, "-m", MODULES[node], "--ros-args", "-p", value],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == EXIT_BAD_PARAMETER, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"[{node}] invalid parameters: "), lines
    assert repr(name) in lines[0]


@pytest.mark.usefixtures("_restore_sigterm")
def test_ignored_overrides_are_reported(domain_id: int, tmp_path, capfd) -> None:
    """Real rclpy ignores overrides no declaration uses; the nodes say so (one line each)."""
    params = tmp_path / "p.yaml"
    params.write_text("plant:\n  ros__parameters:\n    k: 5.0\n"
                      "plnt:\n  ros__parameters:\n    dt: 0.001\n")
    empty = tmp_path / "empty.yaml"
    empty.write_text("# nothing\n")
    args = ["x", "--ros-args", "--params-file", str(params), "--params-file", str(empty),
            "-p", "kk:=5", "-p", "dynamics.mass:=3.0", "-p", "k:=7.0",
            "-p", "expected_subscribers:=0", "-p", "t_final:=0.004", "-p", "startup_delay:=0.0",
            "-p", "mode:=realtime"]
    assert run_node(PlantNode, "plant", args) == 0
    out = capfd.readouterr()
    text = out.out + out.err
    assert "parameter 'kk' (from '-p kk:=5') is declared by no node of this project" in text
    assert "parameter 'dynamics.mass'" in text
    assert "section '/plnt' is for no node of this project" in text
    assert f"params file {empty} has no parameters" in text
    assert ("parameter 'k' (from --params-file " in text
            and "not declared by this node (only by adaptive_tracker)" in text)
    assert "'k:=7.0'" not in text  # /** override declared by another node: nothing to say


def test_descriptor_ranges_match_the_schema() -> None:
    from nh_node_tools.node_tools import descriptor
    from nh_node_tools.schema import load_schema

    spec = load_schema("adaptive_tracker")["k"]
    d = descriptor(spec)
    assert d.read_only and d.description == spec.description
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0, 1e6)
    assert d.additional_constraints == "finite; > 0 and <= 1e+06"


GRAPH_REFUSALS = [
    (["--domain-id", "300"], "--domain-id"), (["--domain-id", "-1"], "--domain-id"),
    (["--timeout", "-1"], "--timeout"), (["--t-final", "-1"], "'t_final'"),
    (["-p", "cpu_affinity:=[99999]"], "'cpu_affinity'"),
    (["-p", "initial_state:=[1e308, 0.0, 0.0]"], "'initial_state'"),
    (["-p", "goal:=[1e308, 0.0, 0.0]"], "'goal'"),
    (["-p", "plant:dynamics.m:=1e-300"], "'dynamics.m'"),
    (["-p", "plnt:dt:=0.001"], "'plnt' is no node of the graph"),
    (["-p", "k:=[1, 2.5]"], "mixes element types"),
    (["-p", "eps:=1e-3", "-p", "eps:=0.0"], "'eps'"),
]


@pytest.mark.parametrize(("args", "needle"), GRAPH_REFUSALS,
                         ids=[" ".join(a) for a, _ in GRAPH_REFUSALS])
def test_graph_refuses_before_starting_anything(args: list[str], needle: str, tmp_path) -> None:
    run_dir = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "nh_bringup.graph", "--run-dir", str(run_dir),
                           *args], capture_output=True, text=True, timeout=60)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == EXIT_BAD_PARAMETER, proc.stderr
    assert len(lines) == 1 and lines[0].startswith("graph: ") and needle in lines[0], lines
    assert not run_dir.exists()  # no node was started


def test_graph_warns_about_overrides_no_node_uses(tmp_path) -> None:
    from nh_bringup.graph import graph_run_from_args, parse_args

    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    ns = parse_args(["-p", "kk:=5", "-p", "plant:k:=5", "-p", "dtt:=1", "-p", "eps:=1e-3"])
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        run = graph_run_from_args(ns)
    text = err.getvalue()
    assert "parameter 'kk' is declared by no node of this project" in text
    assert "parameter 'dtt' is declared by no node" in text
    assert "node 'plant' does not declare 'k'" in text
    assert "eps" not in text and "eps:=1e-3" in run.overrides
    ns = parse_args(["--params-file", str(empty)])
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        graph_run_from_args(ns)
    assert f"params file {empty} has no parameters" in err.getvalue()
