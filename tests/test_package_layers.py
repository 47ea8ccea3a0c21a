"""The package layers the README draws: each package imports only from layers below it.

Read from the code (every ``import``/``from`` of a project package in
``src/<pkg>/<pkg>/``, tests excluded), so the picture in the README cannot drift
from the imports.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
#: package -> layer, as README.md "Architecture" draws them
LAYERS = {
    "nh_dds_runtime": 0, "nh_msgs": 0,
    "nh_kinematics": 1, "nh_node_tools": 1, "nh_bag": 1, "nh_compiled": 1,
    "nh_plant": 2, "nh_kinematic_stabilizer": 2, "nh_adaptive_tracker": 2,
    "nh_analysis": 3, "nh_experiments": 3,
    "nh_bringup": 4,
}


def _imported_packages(pkg: str) -> dict[str, str]:
    """Project package -> first module of ``pkg`` that imports it."""
    found: dict[str, str] = {}
    for path in sorted((SRC / pkg / pkg).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            for name in names:
                top = name.split(".")[0]
                if top in LAYERS and top != pkg:
                    found.setdefault(top, str(path.relative_to(SRC)))
    return found


def test_every_package_has_a_layer() -> None:
    on_disk = {p.parent.name for p in SRC.glob("*/package.xml")}
    assert on_disk == set(LAYERS), on_disk ^ set(LAYERS)


@pytest.mark.parametrize("pkg", sorted(p for p in LAYERS if (SRC / p / p).is_dir()))
def test_imports_only_from_layers_below(pkg: str) -> None:
    wrong = {dep: where for dep, where in _imported_packages(pkg).items()
             if LAYERS[dep] >= LAYERS[pkg]}
    assert not wrong, f"{pkg} (layer {LAYERS[pkg]}) imports from its layer or above: {wrong}"


def test_only_the_plant_and_the_experiments_import_the_dynamics() -> None:
    users = {pkg for pkg in LAYERS if (SRC / pkg / pkg).is_dir()
             and "nh_plant" in _imported_packages(pkg)}
    assert users <= {"nh_experiments", "nh_bringup"}, users
