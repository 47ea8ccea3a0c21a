"""The node parameter schemas: well-formed, consistent with the cores, and the README's tables.

The schemas are the one place a parameter's name, type, default and checks are
written; the cores keep the paper's model constants (nh_plant.params,
nh_kinematics), so the node defaults are checked against those here.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
from nh_kinematic_stabilizer.laws import LAW_NAMES, default_law_name
from nh_node_tools.readme_tables import render
from nh_node_tools.schema import NODE_SCHEMAS, all_schemas, load_schema
from nh_plant.params import default_params

from nh_kinematics import KINEMATIC_PARAMETERS, SYSTEM_NAMES, make_system

ROOT = Path(__file__).resolve().parents[1]


def test_readme_parameter_tables_are_generated_from_the_schemas() -> None:
    readme = (ROOT / "README.md").read_text()
    assert render(readme) == readme, (
        "README parameter tables are stale: run ./nh python -m nh_node_tools.readme_tables "
        "README.md")


@pytest.mark.parametrize("node", list(NODE_SCHEMAS))
def test_defaults_pass_their_own_checks(node: str) -> None:
    schema = load_schema(node)
    systems = SYSTEM_NAMES if "system" in schema else (None,)
    for system in systems:
        for spec in schema.for_system(system):
            if node == "replay" and spec.name == "bag":
                continue  # required: no valid default
            assert spec.problem(spec.default(system), system) is None, (spec.name, system)


@pytest.mark.parametrize("node", list(NODE_SCHEMAS))
def test_schema_is_package_data(node: str) -> None:
    package, filename = NODE_SCHEMAS[node]
    assert (ROOT / "src" / package / package / filename).is_file()
    tree = ast.parse((ROOT / "src" / package / "setup.py").read_text())
    data = next(k.value for k in ast.walk(tree)
                if isinstance(k, ast.keyword) and k.arg == "package_data")
    assert "*_parameters.yaml" in ast.unparse(data)


def test_choices_and_defaults_match_the_cores() -> None:
    s = all_schemas()
    assert s["plant"]["system"].choices == list(SYSTEM_NAMES)
    assert set(s["kinematic_stabilizer"]["law"].choices) == set(LAW_NAMES)
    for system in SYSTEM_NAMES:
        sys_ = make_system(system)
        plant = s["plant"].defaults(system)
        assert {k.split(".", 1)[1]: v for k, v in plant.items()
                if k.startswith("dynamics.")} == default_params(system).as_dict()
        assert len(plant["initial_state"]) == sys_.n
        for node in ("kinematic_stabilizer", "adaptive_tracker"):
            got = {k.split(".", 1)[1]: v for k, v in s[node].defaults(system).items()
                   if k.startswith("kinematics.")}
            assert got == KINEMATIC_PARAMETERS[system]
        stab = s["kinematic_stabilizer"].defaults(system)
        assert np.array_equal(stab["goal"], sys_.goal)
        assert stab["law"] == default_law_name(sys_.chained_dim)


def test_resolve_refuses_like_the_nodes() -> None:
    plant = load_schema("plant")
    for values, needle in [
        ({"initial_state": [1e308, 0.0, 0.0]}, "'initial_state'"),
        ({"system": "car", "initial_state": [1.0, 2.0, 3.0]}, "a list of 4 numbers for car"),
        ({"dynamics.m": 1e-300}, "'dynamics.m'=1e-300 must be >= 1e-06"),
        ({"dt": "1e-3"}, "'dt'='1e-3' must be of type double"),
        ({"cpu_affinity": [99999]}, "CPUs of this machine"),
    ]:
        with pytest.raises(ValueError, match=needle):
            plant.resolve(values, machine=True)
    assert plant.resolve({"dt": 1})["dt"] == 1.0  # an int for a double: the runtime's leniency
    assert plant.resolve({"cpu_affinity": [99999]}, machine=False)["cpu_affinity"] == [99999]
