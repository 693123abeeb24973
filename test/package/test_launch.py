"""launch/afc.launch.py: installed where ``ros2 launch afc_ros afc.launch.py`` finds it, and
naming only executables and parameter files the install has.

ROS 2's ``launch`` and ``launch_ros`` are not installable on this machine (no wheels), so the
file is checked as far as it can be without them: it compiles, its constants name installed
executables and files, and where launch_ros can be imported its LaunchDescription is built
and resolved (README: "Launch files").
"""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest

from support import REPO, ros2_run_path

LAUNCH = REPO / "launch" / "afc.launch.py"


def constants(path: Path) -> dict:
    """The module-level constants (literals) of a Python file, read without running it."""
    tree = ast.parse(path.read_text(), str(path))
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            try:
                out[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError:
                pass
    return out


def share(env: dict) -> Path:
    return ros2_run_path(env, "plant_node").parents[2] / "share" / "afc_ros"


def test_the_launch_file_is_installed_and_names_what_the_install_has(installed):
    compile(LAUNCH.read_text(), str(LAUNCH), "exec")
    c = constants(LAUNCH)
    assert c["PACKAGE"] == "afc_ros"
    assert (share(installed) / "launch" / "afc.launch.py").read_text() == LAUNCH.read_text()
    for executable in (*c["LOOP_NODES"], c["RECORDER"]):
        ros2_run_path(installed, executable)  # asserts it is where ros2 run looks
    config = share(installed) / "config"
    for scenario in c["SCENARIOS"]:
        assert (config / "scenarios" / f"{scenario}.yaml").is_file(), scenario
    for overlay in (*[f for files in c["MODES"].values() for f in files], c["RECORD_OVERLAY"]):
        assert (config / overlay).is_file(), overlay
    assert set(c["SCENARIOS"]) == {p.stem for p in (REPO / "config" / "scenarios").glob("*.yaml")}
    for profile in c["INTERFACES"]:
        assert (config / "interfaces" / f"{profile}.yaml").is_file(), profile
    assert set(c["INTERFACES"]) == {p.stem for p in (REPO / "config" / "interfaces").glob("*.yaml")}


def test_the_launch_description_resolves_where_launch_ros_is_installed(installed, monkeypatch):
    pytest.importorskip("launch_ros", reason="launch_ros is not installable here (no PyPI wheel); README says so")
    from launch import LaunchContext
    from launch.actions import DeclareLaunchArgument, OpaqueFunction

    monkeypatch.setenv("AMENT_PREFIX_PATH", installed["AMENT_PREFIX_PATH"])
    spec = importlib.util.spec_from_file_location("afc_launch", LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    context = LaunchContext()
    for action in description.entities:
        if isinstance(action, DeclareLaunchArgument):
            action.visit(context)
    context.launch_configurations.update({"mode": "realtime", "record": "true"})
    opaque = next(a for a in description.entities if isinstance(a, OpaqueFunction))
    nodes = opaque.execute(context)
    assert [n.node_executable for n in nodes] == ["recorder_node", "plant_node", "controller_node", "reference_node"]


def test_the_installed_studies_load_with_their_installed_scenarios(installed):
    """config/studies/ is installed beside config/scenarios/, where the study files' relative
    scenario paths point (python -m afc_ros.study $(ros2 pkg prefix afc_ros)/share/...)."""
    from afc_ros.study.spec import load_study

    studies = sorted((share(installed) / "config" / "studies").glob("*.yaml"))
    assert {p.name for p in studies} == {p.name for p in (REPO / "config" / "studies").glob("*.yaml")}
    for path in studies:
        study = load_study(path)
        assert Path(study.scenario).parent == (share(installed) / "config" / "scenarios").resolve(), path
