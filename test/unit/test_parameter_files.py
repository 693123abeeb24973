"""Scenario / parameter files: ROS 2 params-file semantics, strict types, clear errors."""

from __future__ import annotations

import textwrap
from dataclasses import replace

import pytest

from afc_ros.configuration.checks import validate

from afc_ros.configuration.schema import SCHEMAS

from afc_ros.configuration.build import build_controller, build_plant
from afc_ros.configuration.files import load_scenario
from afc_ros.errors import ParameterError

from support import CONFIG, SCENARIOS


def write(tmp_path, text: str):
    path = tmp_path / "s.yaml"
    path.write_text(textwrap.dedent(text))
    return path


def test_paper_files_load_with_theory_values(paper):
    a, b = paper["a"], paper["b"]
    assert a.controller.afc.robust is False and b.controller.afc.robust is True
    assert a.plant.torque is None and b.plant.torque is not None
    assert b.plant.torque.bias == (2.0, 1.0) and b.plant.torque.amplitude == (5.0, 2.5)
    assert a.controller.afc.lam == (30.0, 30.0) and a.controller.afc.eps0 == 0.001
    assert a.control_period == pytest.approx(1e-3) and a.plant.substeps == 10


def test_paper_files_write_every_float_as_a_float():
    """'3' where a double is declared would make --params-file refuse the file."""
    for path in SCENARIOS.glob("*.yaml"):
        load_scenario(path)  # strict validation: raises on any integer-for-double


@pytest.mark.parametrize(
    "body,match",
    [
        ("plant_node:\n  ros__parameters:\n    step_size: 1\n",
         r"plant_node\.step_size: must be a double .* got 1 \(integer\)"),
        ("controller_node:\n  ros__parameters:\n    afc: {eps: 0.1}\n",
         r"unknown parameter 'afc\.eps' \(did you mean 'afc\.eps0'\?\)"),
        ("controller_node:\n  ros__parameters:\n    lambda_gains: [30.0, 30.0, 30.0]\n",
         r"controller_node\.lambda_gains: needs 2 entries \(or one for all\) for the 2 joint_names "
         r"\(joint1, joint2\), got 3"),
        ("controller_node:\n  ros__parameters:\n    lambda_gains: [30.0, -1.0]\n", r"each in \(0, 10000\]"),
        ("controller_node:\n  ros__parameters:\n    controller_type: lqr\n", r"one of afc, pd, ct"),
        ("controller_node:\n  ros__parameters:\n    afc: {robust: 1}\n", r"afc\.robust: must be a bool"),
        ("plant_node:\n  ros__parameters:\n    substeps: 2.0\n", r"substeps: must be an integer"),
        ("plant_node:\n  ros__parameters:\n    arm: {m1: .nan}\n", r"arm\.m1: must be a double in \(0, inf\)"),
        ("plant_node:\n  step_size: 0.001\n", r"plant_node: expected a 'ros__parameters:' mapping"),
        ("plant_node:\n  ros__parameters:\n    step_size: [0.001\n", r"line \d+: not valid YAML"),
        ("- just a list\n", r"expected a mapping of node names"),
        ("/**:\n  ros__parameters:\n    use_sim_tme: true\n",
         r"unknown parameter 'use_sim_tme' \(did you mean 'use_sim_time'\?\)"),
    ],
)
def test_invalid_files_name_the_file_key_and_rule(tmp_path, body, match):
    path = write(tmp_path, body)
    with pytest.raises(ParameterError, match=match) as info:
        load_scenario(path)
    assert str(path) in str(info.value)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ParameterError, match="cannot read"):
        load_scenario(tmp_path / "nope.yaml")


def test_wildcard_and_namespaced_sections_merge_like_ros(tmp_path):
    path = write(tmp_path, """
        /**:
          ros__parameters:
            use_sim_time: true
            joint_names: [shoulder, elbow]
        /arm1/controller_node:
          ros__parameters:
            joint_names: [a, b]
            control_rate: 500.0
        """)
    s = load_scenario(path)
    assert s.plant.joint_names == ("shoulder", "elbow")
    assert s.controller.joint_names == ("a", "b")
    assert s.control_period == pytest.approx(2e-3)


def test_exponent_floats_are_floats(tmp_path):
    s = load_scenario(write(tmp_path, "controller_node:\n  ros__parameters:\n    afc: {eps0: 1e-3, g_min: 5E-2}\n"))
    assert s.controller.afc.eps0 == 1e-3 and s.controller.afc.g_min == 0.05


def test_builders_follow_the_parameters(paper):
    plant = build_plant(paper["b"].plant)
    assert plant.disturbance is not None and plant.substeps == 10 and plant.step_size == 1e-3
    assert build_plant(paper["a"].plant).disturbance is None
    assert type(build_controller(paper["a"].controller, "ct")).__name__ == "CompiledComputedTorqueController"
    reference = replace(paper["a"].controller, implementation="reference")
    assert type(build_controller(reference, "ct")).__name__ == "ComputedTorqueController"
    assert type(build_plant(replace(paper["a"].plant, implementation="reference"))).__name__ == "Plant"
    assert build_controller(paper["a"].controller).basis.n_rules == 81


def test_every_default_satisfies_its_own_rule():
    for node, specs in SCHEMAS.items():
        validated = validate(node, {s.name: s.default for s in specs}, "defaults")
        assert set(validated) == {s.name for s in specs}
        for spec in specs:
            assert spec.description and spec.rule()


def test_parameter_reference_is_up_to_date():
    """doc/parameters.md is generated from the declarations; regenerate with python -m afc_ros.configuration."""
    from afc_ros.configuration.__main__ import markdown
    from support import REPO

    assert (REPO / "doc" / "parameters.md").read_text() == markdown()


def test_a_second_file_overrides_the_scenario_and_its_errors_name_it(tmp_path):
    """load_scenario(path, layers=...) reads files in order, later files win, as several
    --params-file do in ROS; a bad value names the file that holds it."""
    s = load_scenario(SCENARIOS / "paper_b.yaml", layers=[CONFIG / "realtime.yaml"])
    assert s.plant.mode == s.controller.mode == "realtime"
    assert s.plant.effort_limit == (200.0, 200.0) and s.controller.loop.trip_max_error == 1.0
    assert s.controller.afc.robust is True  # untouched values stay the scenario's
    assert s.params_files == (str(SCENARIOS / "paper_b.yaml"), str(CONFIG / "realtime.yaml"))
    bad = tmp_path / "limits.yaml"
    bad.write_text("plant_node:\n  ros__parameters:\n    effort_limit: [200, 200]\n")
    with pytest.raises(ParameterError, match=r"limits\.yaml: plant_node\.effort_limit: must be a double_array") as info:
        load_scenario(SCENARIOS / "paper_b.yaml", layers=[bad])
    assert "paper_b.yaml" not in str(info.value)


def test_layered_files_merge_file_by_file_as_rcl_does(tmp_path):
    """As rcl reads two --params-file: a later file's /** value beats an earlier file's node
    section (within one file the node's own section wins)."""
    first = tmp_path / "first.yaml"
    first.write_text("controller_node:\n  ros__parameters:\n    control_rate: 500.0\n")
    second = tmp_path / "second.yaml"
    second.write_text("/**:\n  ros__parameters:\n    control_rate: 250.0\n    joint_names: [a, b]\n")
    s = load_scenario(first, layers=[second])
    assert s.controller.control_rate == 250.0 and s.controller.joint_names == ("a", "b")
    assert s.plant.joint_names == ("a", "b")
    import rclpy  # and rcl itself agrees

    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=["--ros-args", "--params-file", str(first), "--params-file", str(second)])
    try:
        node = rclpy.create_node("controller_node", context=ctx)
        assert node.declare_parameter("control_rate", 0.0).value == s.controller.control_rate
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def test_one_value_stands_for_every_joint_of_a_urdf_arm():
    """ur5.yaml gives its gains, effort limits and memberships' spans one value each (what a
    copy for another arm keeps): every reader sees one entry per joint, and the run is the
    run of six equal entries, sample for sample."""
    from afc_ros.study.runs import simulate_run

    one = load_scenario(SCENARIOS / "ur5.yaml")
    each = one.with_params("controller_node", {
        "lambda_gains": [30.0] * 6, "k0_gains": [5.0] * 6, "effort_limit": [0.0] * 6,
        "residual.position_span": [0.5] * 6, "residual.velocity_span": [0.5] * 6})
    c = one.controller
    assert c.lambda_gains == (30.0,) * 6 and c.k0_gains == (5.0,) * 6 and c.effort_limit == (0.0,) * 6
    assert c.residual.position_span == c.residual.velocity_span == (0.5,) * 6 and one.plant.effort_limit == (0.0,) * 6
    assert each.controller == c
    for law in ("afc", "pd", "ct"):
        a, b = simulate_run(one, law, 2.0), simulate_run(each, law, 2.0)
        assert not a.diverged and (a.x == b.x).all() and (a.u == b.u).all(), law
