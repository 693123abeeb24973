"""The ament_python package: manifest, install layout, and the core/ROS boundary."""

from __future__ import annotations

import ast
import configparser
import subprocess
import sys

from catkin_pkg.package import parse_package

from conftest import REPO


def test_package_xml_is_valid_format_3():
    pkg = parse_package(str(REPO / "package.xml"))  # raises on an invalid manifest
    pkg.validate()
    assert pkg.package_format == 3 and pkg.name == "afc_ros"
    deps = {d.name for d in pkg.exec_depends}
    assert {"rclpy", "sensor_msgs", "std_msgs", "trajectory_msgs", "rosgraph_msgs",
            "python3-numpy", "python3-scipy", "python3-yaml"} <= deps
    assert pkg.get_build_type() == "ament_python"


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
