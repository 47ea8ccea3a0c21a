"""The analysis' list of what each controller node declares matches the nodes.

``nh_bringup.analysis.node_config.DECLARED`` decides which ``-p`` changes an
offline re-run accepts; it must name exactly the parameters the real nodes
declare (``kinematics.*`` standing for the system's group).
"""

from __future__ import annotations

import pytest
from nh_adaptive_tracker.tracker_node import TrackerNode
from nh_bringup.analysis.node_config import DECLARED
from nh_kinematic_stabilizer.stabilizer_node import StabilizerNode
from reliability_helpers import InProcess


@pytest.mark.parametrize(("name", "factory"), [("kinematic_stabilizer", StabilizerNode),
                                               ("adaptive_tracker", TrackerNode)])
def test_declared_list_matches_the_node(name, factory, domain_id: int) -> None:
    with InProcess(domain_id, ["system:=car"]) as g:
        node = g.add(factory())
        declared = set(node.get_parameters_by_prefix("")) - {"use_sim_time"}
    grouped = {p if not p.startswith("kinematics.") else "kinematics.*" for p in declared}
    assert grouped == set(DECLARED[name])
