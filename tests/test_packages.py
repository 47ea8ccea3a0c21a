"""The ROS packages under src/ are valid for colcon + `ros2 run` on a Jazzy machine.

Checks package.xml against the format-3 rules that matter (parsed, required
tags, build type), that every dependency the code really imports is declared
(and every one its unit tests in src/<pkg>/test import, as a test or run
dependency), the ament_python install layout (setup.cfg script dirs, resource
marker, data_files), that those unit tests run under colcon test and ./nh test,
and that every console script's target exists and is callable.
"""

from __future__ import annotations

import ast
import configparser
import importlib
import re
import tomllib
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
PACKAGES = sorted(p.parent.name for p in SRC.glob("*/package.xml"))
PYTHON_PACKAGES = [p for p in PACKAGES if (SRC / p / "setup.py").exists()]
# Packages with unit tests of their own in src/<pkg>/test.
TESTED_PACKAGES = [p for p in PYTHON_PACKAGES if (SRC / p / "test").is_dir()]
# Helper module name -> the package whose test/ holds it (another package's tests may use
# it through a conftest that puts that test/ on sys.path: a dependency on that package).
TEST_HELPERS = {f.stem: f.parent.parent.name for f in SRC.glob("*/test/*.py")}

# Import name -> rosdep key (rosdistro rosdep/python.yaml) for third-party Python modules.
PYTHON_ROSDEP = {"numpy": "python3-numpy", "yaml": "python3-yaml",
                 "matplotlib": "python3-matplotlib", "psutil": "python3-psutil",
                 "rosbags": "python3-rosbags-pip", "sympy": "python3-sympy",
                 "pytest": "python3-pytest", "hypothesis": "python3-hypothesis"}
# Import name -> pip package, for modules that have no rosdep key: package.xml names them
# in a comment line "pip: <package>" (and requirements.lock pins them).
PIP_NO_ROSDEP = {"cyclonedds": "cyclonedds", "mcap": "mcap", "mcap_ros2": "mcap-ros2-support",
                 "zstandard": "zstandard", "lz4": "lz4", "foxglove": "foxglove-sdk"}
ROS_MESSAGE_PACKAGES = {
    "std_msgs", "sensor_msgs", "nav_msgs", "geometry_msgs", "rosgraph_msgs",
    "builtin_interfaces", "nh_msgs",
}


def _xml(pkg: str) -> ET.Element:
    return ET.parse(SRC / pkg / "package.xml").getroot()


def _xml_comments(pkg: str) -> list[ET.Element]:
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    root = ET.parse(SRC / pkg / "package.xml", parser).getroot()
    return [e for e in root.iter() if e.tag is ET.Comment]


def test_pip_only_modules_are_pinned() -> None:
    """Every pip package a package.xml names is pinned (exact version) in requirements.lock."""
    lock = (ROOT / "requirements.lock").read_text().lower()
    for pip_name in PIP_NO_ROSDEP.values():
        assert re.search(rf"^{re.escape(pip_name)}==\S+$", lock, re.M), pip_name


def _deps(root: ET.Element) -> set[str]:
    tags = ("depend", "exec_depend", "build_depend", "build_export_depend", "test_depend",
            "buildtool_depend")
    return {e.text.strip() for t in tags for e in root.findall(t) if e.text}


def _code(pkg: str) -> list[Path]:
    return sorted((SRC / pkg / pkg).rglob("*.py"))


def _tests(pkg: str) -> list[Path]:
    return sorted((SRC / pkg / "test").rglob("*.py"))


def _imports(files: Iterable[Path]) -> tuple[set[str], set[str]]:
    """Top-level modules the files import, and ROS message packages they name."""
    modules: set[str] = set()
    message_pkgs: set[str] = set()
    for path in files:
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                modules.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                modules.add(node.module.split(".")[0])
            elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                m = re.fullmatch(r"([a-z_]+)/msg/[A-Za-z0-9]+", node.value)
                if m:
                    message_pkgs.add(m.group(1))
    return modules, message_pkgs


def test_every_package_dir_has_a_manifest() -> None:
    dirs = sorted(p.name for p in SRC.iterdir() if p.is_dir() and not p.name.startswith("."))
    assert dirs == PACKAGES
    assert {"nh_plant", "nh_kinematic_stabilizer", "nh_adaptive_tracker", "nh_msgs"} <= set(dirs)


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_xml_format3_required_tags(pkg: str) -> None:
    root = _xml(pkg)
    assert root.tag == "package" and root.get("format") == "3"
    assert root.findtext("name") == pkg, "package name must equal its directory name"
    assert re.fullmatch(r"\d+\.\d+\.\d+", root.findtext("version") or "")
    assert (root.findtext("description") or "").strip()
    maintainers = root.findall("maintainer")
    assert maintainers and all(m.get("email") for m in maintainers)
    assert (root.findtext("license") or "").strip()
    build_type = root.findtext("export/build_type")
    expected = "ament_python" if (SRC / pkg / "setup.py").exists() else "ament_cmake"
    assert build_type == expected
    # Format-3 element order: name, version, description come first.
    first = [child.tag for child in root][:3]
    assert first == ["name", "version", "description"]


def _undeclared(pkg: str, modules: set[str], declared: set[str]) -> list[str]:
    """The rosdep keys, packages and pip comments ``modules`` need that are not declared."""
    missing = []
    comments = " ".join(c.text or "" for c in _xml_comments(pkg))
    for mod in sorted(modules):
        if mod == pkg:
            continue
        if mod in PIP_NO_ROSDEP:
            if not re.search(rf"pip: {re.escape(PIP_NO_ROSDEP[mod])}\b", comments):
                missing.append(f"<!-- pip: {PIP_NO_ROSDEP[mod]} -->")
        elif mod in PYTHON_ROSDEP:
            if PYTHON_ROSDEP[mod] not in declared:
                missing.append(PYTHON_ROSDEP[mod])
        elif (SRC / mod / "package.xml").exists() or mod in ROS_MESSAGE_PACKAGES | {"rclpy"}:
            if mod not in declared:
                missing.append(mod)
    return missing


@pytest.mark.parametrize("pkg", PYTHON_PACKAGES)
def test_imported_dependencies_are_declared(pkg: str) -> None:
    declared = _deps(_xml(pkg))
    modules, message_pkgs = _imports(_code(pkg))
    missing = _undeclared(pkg, modules, declared)
    missing += sorted(m for m in message_pkgs if m not in declared)
    assert not missing, f"{pkg} imports but does not declare: {missing}"


@pytest.mark.parametrize("pkg", TESTED_PACKAGES)
def test_test_imports_are_declared(pkg: str) -> None:
    """What the unit tests import is a test or run dependency (colcon test runs them with
    only those installed); a helper from another package's test/ is a dependency on that
    package.  Message type names in test data are not dependencies (the bag tests take
    the types from rosbags' typestore), so only imports count here."""
    root = _xml(pkg)
    declared = {e.text.strip() for t in ("depend", "exec_depend", "test_depend")
                for e in root.findall(t) if e.text}
    modules, _ = _imports(_tests(pkg))
    local = {f.stem for f in _tests(pkg)}
    modules = {TEST_HELPERS.get(m, m) for m in modules - local}
    missing = _undeclared(pkg, modules, declared)
    assert not missing, f"the tests of {pkg} import but it does not declare: {missing}"


def _testpaths() -> list[Path]:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = config["tool"]["pytest"]["ini_options"]["testpaths"]
    return sorted({p for pattern in patterns for p in ROOT.glob(pattern)})


@pytest.mark.parametrize("pkg", TESTED_PACKAGES)
def test_package_tests_run_with_pytest(pkg: str) -> None:
    """colcon test uses pytest only for a package that names it as a "test" extra (else it
    falls back to unittest, which finds nothing); ./nh test collects test/ via testpaths."""
    setup_src = (SRC / pkg / "setup.py").read_text()
    assert 'extras_require={"test": ["pytest"]}' in setup_src
    assert 'find_packages(exclude=["test"])' in setup_src
    assert "python3-pytest" in {e.text for e in _xml(pkg).findall("test_depend")}
    assert SRC / pkg / "test" in _testpaths()


def test_test_module_names_are_unique() -> None:
    """The test directories are not packages: pytest's default (prepend) import mode puts
    each on sys.path and imports its files by name, so two test or helper modules with one
    name would collide (conftest.py files excepted: pytest loads those by path)."""
    seen: dict[str, Path] = {}
    for top in _testpaths():
        for f in sorted(top.rglob("*.py")):
            if f.name == "conftest.py" or "node_modules" in f.parts:
                continue
            assert f.stem not in seen, f"{f} and {seen[f.stem]} share a module name"
            seen[f.stem] = f


@pytest.mark.parametrize("pkg", PYTHON_PACKAGES)
def test_ament_python_install_layout(pkg: str) -> None:
    assert (SRC / pkg / "resource" / pkg).is_file(), "ament index marker resource/<pkg>"
    assert (SRC / pkg / pkg / "__init__.py").is_file()
    cfg = configparser.ConfigParser()
    cfg.read(SRC / pkg / "setup.cfg")
    assert cfg["develop"]["script_dir"] == f"$base/lib/{pkg}"
    assert cfg["install"]["install_scripts"] == f"$base/lib/{pkg}"
    setup_src = (SRC / pkg / "setup.py").read_text()
    assert "share/ament_index/resource_index/packages" in setup_src
    assert '"share/" + package_name, ["package.xml"]' in setup_src


def _console_scripts(pkg: str) -> list[str]:
    tree = ast.parse((SRC / pkg / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "entry_points":
            entry_points = ast.literal_eval(node.value)
            return list(entry_points.get("console_scripts", []))
    return []


@pytest.mark.parametrize(
    "spec", [(pkg, s) for pkg in PYTHON_PACKAGES for s in _console_scripts(pkg)],
    ids=lambda s: f"{s[0]}:{s[1].split('=')[0].strip()}",
)
def test_console_script_targets_exist_and_are_callable(spec: tuple[str, str]) -> None:
    pkg, script = spec
    name, target = (part.strip() for part in script.split("="))
    module_name, func_name = target.split(":")
    assert module_name.split(".")[0] == pkg
    module = importlib.import_module(module_name)
    assert callable(getattr(module, func_name)), f"{name} -> {target} is not callable"


def test_node_packages_expose_their_nodes() -> None:
    scripts = {pkg: [s.split("=")[0].strip() for s in _console_scripts(pkg)]
               for pkg in PYTHON_PACKAGES}
    assert "plant_node" in scripts["nh_plant"]
    assert "stabilizer_node" in scripts["nh_kinematic_stabilizer"]
    assert "tracker_node" in scripts["nh_adaptive_tracker"]


def test_nh_msgs_generates_every_interface() -> None:
    root = _xml("nh_msgs")
    deps = _deps(root)
    assert {"ament_cmake", "rosidl_default_generators"} <= deps
    assert root.findtext("member_of_group") == "rosidl_interface_packages"
    assert "rosidl_default_runtime" in deps
    cmake = (SRC / "nh_msgs" / "CMakeLists.txt").read_text()
    assert "rosidl_generate_interfaces(${PROJECT_NAME}" in cmake
    msgs = sorted(p.name for p in (SRC / "nh_msgs" / "msg").glob("*.msg"))
    assert msgs, "nh_msgs has no .msg files"
    for m in msgs:
        assert f'"msg/{m}"' in cmake, f"{m} is not passed to rosidl_generate_interfaces"
    used = set()
    for m in msgs:
        for line in (SRC / "nh_msgs" / "msg" / m).read_text().splitlines():
            field = line.split("#")[0].split()
            if field and "/" in field[0]:
                used.add(field[0].split("/")[0])
    for dep in used:
        assert dep in deps and f"DEPENDENCIES {dep}" in cmake.replace("\n", " ") or dep in cmake


def test_controller_packages_never_import_the_plant() -> None:
    """The paper's separation: tracker and stabilizer never see the dynamic model."""
    for pkg in ("nh_adaptive_tracker", "nh_kinematic_stabilizer", "nh_kinematics"):
        modules, _ = _imports(_code(pkg))
        assert "nh_plant" not in modules, f"{pkg} imports nh_plant"
        assert "nh_plant" not in _deps(_xml(pkg))
