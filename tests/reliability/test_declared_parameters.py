"""Each node declares exactly its schema's parameters, with the schema's descriptors.

The schemas (``nh_node_tools.schema``, one YAML file per node) are the one place a
parameter's name, type, default and checks are written; the nodes declare from them,
the in-process simulator, the offline re-run and the graph runner resolve from them.
"""

from __future__ import annotations

import pytest
from nh_adaptive_tracker.tracker_node import TrackerNode
from nh_kinematic_stabilizer.stabilizer_node import StabilizerNode
from nh_node_tools.schema import load_schema
from nh_plant.plant_node import PlantNode
from reliability_helpers import InProcess

FACTORIES = {"plant": PlantNode, "kinematic_stabilizer": StabilizerNode,
             "adaptive_tracker": TrackerNode}


@pytest.mark.parametrize("system", ["car", "hopping"])
@pytest.mark.parametrize("name", list(FACTORIES))
def test_node_declares_its_schema(name: str, system: str, domain_id: int) -> None:
    schema = load_schema(name)
    with InProcess(domain_id, [f"system:={system}", "plant:expected_subscribers:=0"]) as g:
        node = g.add(FACTORIES[name]())
        declared = set(node.get_parameters_by_prefix("")) - {"use_sim_time",
                                                              "start_type_description_service"}
        assert declared == set(schema.names(system))
        for spec in schema.for_system(system):
            d = node.describe_parameter(spec.name)
            assert d.description == spec.description and d.read_only
            assert d.additional_constraints == spec.requirement()
            if spec.type == "double":
                lo, hi = spec.bounds
                r = d.floating_point_range[0]
                assert (r.from_value, r.to_value) == (lo, hi)
            elif spec.type == "int":
                r = d.integer_range[0]
                assert (r.from_value, r.to_value) == spec.bounds
            value = node.get_parameter(spec.name).value
            expected = spec.default(system) if spec.name != "system" else system
            if spec.name == "expected_subscribers":
                expected = 0
            assert (list(value) if isinstance(value, (list, tuple)) else value) == expected
