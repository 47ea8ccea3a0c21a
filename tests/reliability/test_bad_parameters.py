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
from nh_dds_runtime.node_tools import EXIT_BAD_PARAMETER, run_node
from nh_kinematic_stabilizer.stabilizer_node import StabilizerNode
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
          ("cpu_affinity:=fast", "cpu_affinity")]
BAD = {
    "plant": COMMON + [
        ("dt:=-0.001", "dt"), ("dt:=fast", "dt"), ("substeps:=0", "substeps"),
        ("substeps:=2.5", "substeps"), ("effort_limit:=0.0", "effort_limit"),
        ("command_timeout:=-1.0", "command_timeout"), ("lockstep_timeout:=0.0", "lockstep_timeout"),
        ("initial_state:=[1.0, 2.0]", "initial_state"),
        ("initial_state:=[0.0, 0.0, .nan]", "initial_state"),
        ("drop_probability:=1.5", "drop_probability"), ("dynamics.m:=-1.0", "dynamics.m"),
        ("t_final:=-5.0", "t_final"), ("seed:=-1", "seed"),
    ],
    "kinematic_stabilizer": COMMON + [
        ("law:=pid", "law"), ("eps:=0.0", "eps"), ("singular_margin:=-0.1", "singular_margin"),
        ("goal:=[1.0]", "goal"), ("max_state_age:=-1.0", "max_state_age"),
        ("time_jump:=0.0", "time_jump"), ("kinematics.p1:=-1.0", "kinematics.p1"),
        ("time_scale:=abc", "time_scale"),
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
    "syntax": ("plant:\n  ros__parameters:\n    dt: [1, 2\n", "YAML syntax error"),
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


def test_params_files_are_parsed_safely(tmp_path) -> None:
    """No YAML tag can construct Python objects (SafeLoader), in the runtime and in bringup."""
    import yaml
    from nh_bringup.params import node_parameters
    from nh_dds_runtime.params_yaml import ParamsFileError, load_params_file

    path = tmp_path / "evil.yaml"
    path.write_text("plant:\n  ros__parameters:\n    dt: !!python/object/apply:os.getpid []\n")
    with pytest.raises(ParamsFileError):
        load_params_file(path)
    with pytest.raises(yaml.constructor.ConstructorError):
        node_parameters(path)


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
