"""The ament_python package: manifest, install layout, and the core/ROS boundary."""

from __future__ import annotations

import ast
import configparser
import subprocess
import sys

from catkin_pkg.package import parse_package

from support import REPO


#: The keys rosdep resolves that this package may use, as rosdistro defines them (read at
#: ros/rosdistro 8468e88, 2026-08-22): ROS packages released for Jazzy
#: (jazzy/distribution.yaml) and system or pip keys (rosdep/python.yaml).  A key that is not
#: here breaks `rosdep install`: check rosdistro before adding one.
JAZZY_PACKAGES = {"rclpy", "builtin_interfaces", "rcl_interfaces", "lifecycle_msgs", "rosgraph_msgs",
                  "sensor_msgs", "std_msgs", "trajectory_msgs", "diagnostic_msgs", "std_srvs",
                  "ament_index_python", "launch", "launch_ros", "ros2launch", "pinocchio"}
#: Needed to run the package but imported by none of its files: the ``ros2 launch`` command.
COMMANDS = {"ros2launch"}
ROSDEP_KEYS = {"python3-numpy", "python3-scipy", "python3-yaml", "python3-matplotlib", "python3-numba",
               "python3-pytest", "python3-catkin-pkg", "python3-flake8", "mcap-ros2-support", "python3-rosbags-pip",
               "python3-mujoco-pip", "python3-psutil"}
#: Imported, but no rosdep key exists (rosdistro 8468e88: neither rosdep/python.yaml nor
#: base.yaml has one): pip installs them (install_requires, requirements/base.txt), and
#: package.xml says so in a comment.
PIP_ONLY = {"distributed", "optuna"}

#: Which key provides an imported top-level module (a message package is its own key).
PROVIDER = {"numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
            "matplotlib": "python3-matplotlib", "numba": "python3-numba", "mcap": "mcap-ros2-support",
            "mcap_ros2": "mcap-ros2-support", "pytest": "python3-pytest", "catkin_pkg": "python3-catkin-pkg",
            "rosbags": "python3-rosbags-pip", "mujoco": "python3-mujoco-pip", "psutil": "python3-psutil"}


def imported(folder: str) -> set:
    """Top-level modules imported anywhere under ``folder``, standard library and own excluded."""
    own = {"afc_ros", "conftest", "support"} | {p.stem for p in (REPO / folder).rglob("*.py")}
    found = set()
    for path in (REPO / folder).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return {m for m in found if m not in sys.stdlib_module_names and m not in own}


def test_package_xml_is_valid_format_3():
    pkg = parse_package(str(REPO / "package.xml"))  # raises on an invalid manifest
    pkg.validate()
    assert pkg.package_format == 3 and pkg.name == "afc_ros"
    assert pkg.get_build_type() == "ament_python"
    assert [lic for lic in pkg.licenses] == ["Apache-2.0"]
    assert "Apache License" in (REPO / "LICENSE").read_text() and "Version 2.0" in (REPO / "LICENSE").read_text()


def test_every_dependency_is_a_rosdep_key_and_every_import_is_declared():
    """rosdep install must resolve every key, and a machine with only the declared keys must
    run the code: each third-party import of afc_ros/ is an exec_depend (and each exec_depend
    is imported), each one of the tests is an exec_ or test_depend."""
    pkg = parse_package(str(REPO / "package.xml"))
    exec_deps, test_deps = {d.name for d in pkg.exec_depends}, {d.name for d in pkg.test_depends}
    assert not (exec_deps | test_deps) - JAZZY_PACKAGES - ROSDEP_KEYS, "not a rosdep key or Jazzy package"
    needed = {PROVIDER.get(m, m) for m in imported("afc_ros") | imported("launch")} - PIP_ONLY | COMMANDS
    assert needed == exec_deps, f"imported, not declared: {needed - exec_deps}; declared, not imported: " \
                                f"{exec_deps - needed}"
    assert {PROVIDER.get(m, m) for m in imported("test")} - PIP_ONLY <= exec_deps | test_deps
    pinned = (REPO / "requirements" / "base.txt").read_text()
    setup = (REPO / "setup.py").read_text()
    manifest = (REPO / "package.xml").read_text()
    for module in PIP_ONLY:  # installed by pip, and said so where rosdep users look
        assert f"\n{module}==" in pinned and f'"{module}"' in setup and module in manifest, module


def test_executables_install_where_ros2_run_looks():
    cfg = configparser.ConfigParser()
    cfg.read(REPO / "setup.cfg")
    assert cfg["develop"]["script_dir"] == "$base/lib/afc_ros"
    assert cfg["install"]["install_scripts"] == "$base/lib/afc_ros"
    assert (REPO / "resource" / "afc_ros").exists()


def test_core_never_imports_rclpy():
    for path in (REPO / "afc_ros" / "core").rglob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n.split(".")[0] in ("rclpy", "rosidl_runtime_py") for n in names), path
    code = "import sys, afc_ros.core.simulate, afc_ros.sim; print('rclpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
