"""The typed configuration (afc_ros.configuration.schema): built once from validated values, frozen, nesting
the core's parameter objects; the rules across parameters hold offline as in ROS."""

from __future__ import annotations

import dataclasses
from typing import Dict, Sequence, Tuple

import pytest

from afc_ros.configuration.build import build_plant
from afc_ros.configuration.checks import make_config, validate
from afc_ros.configuration.files import load_scenario
from afc_ros.configuration.schema import (ALL_NODES, ARM_RULES, CONFIGS, SCHEMAS, TOOLS, ControllerConfig, PlantConfig,
                                          ReferenceConfig)
from afc_ros.configuration.spec import group, positive, ros_type
from afc_ros.core.arm import ArmParams
from afc_ros.core.controller import AfcParams
from afc_ros.errors import ParameterError

from support import CONFIG, SCENARIOS


def defaults(node: str) -> dict:
    return {s.name: s.default for s in {**SCHEMAS, **TOOLS}[node]}


def test_every_node_has_a_config_built_from_its_defaults():
    assert set(CONFIGS) == set(SCHEMAS) | set(TOOLS)
    for node, kind in CONFIGS.items():
        config = make_config(node, defaults(node))
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(config, dataclasses.fields(config)[0].name, None)


def test_the_paper_b_plant_nests_the_core_objects(paper):
    c = paper["b"].plant
    assert isinstance(c, PlantConfig) and isinstance(c.arm, ArmParams)
    assert c.torque.bias == (2.0, 1.0) and c.torque.omega == 2.0
    assert c.friction is None and c.noise is None and c.payload is None
    assert list(c.x0) == [0.5, 0.0, 0.25, 0.0]  # THEORY §7
    assert c.loop.lockstep and c.loop.step_size == c.step_size == 1e-3


def test_the_controller_carries_afc_params_and_the_loop_config(paper):
    a, b = paper["a"].controller, paper["b"].controller
    assert isinstance(a, ControllerConfig) and isinstance(a.afc, AfcParams)
    assert a.afc.robust is False and b.afc.robust is True  # case (a) and case (b)
    assert a.loop.lambda_gains == a.afc.lam == (30.0, 30.0) and a.control_period == pytest.approx(1e-3)


def test_each_noisy_plant_draws_its_own_noise():
    """The noise generator holds its draws: two plants built from one config must not share it."""
    values = validate("plant_node", {"disturbance.noise.enabled": True}, "test")
    config = make_config("plant_node", values)
    one, two = build_plant(config), build_plant(config)
    assert one.disturbance is not two.disturbance
    assert one.disturbance(0.123, (0, 0), (0, 0)) == two.disturbance(0.123, (0, 0), (0, 0))


def test_a_cross_parameter_rule_refuses_offline_with_the_file_named(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller_node:\n  ros__parameters:\n    afc: {delta0: 0.0001, delta_min: 0.001}\n")
    with pytest.raises(ParameterError, match=r"bad\.yaml: controller_node: afc\.delta0 .* must be >= delta_min"):
        load_scenario(bad)
    short = tmp_path / "short.yaml"
    short.write_text("reference_node:\n  ros__parameters:\n    horizon_points: 2\n    publish_rate: 100.0\n")
    with pytest.raises(ParameterError, match=r"short\.yaml: reference_node: horizon_points \* sample_period"):
        load_scenario(short)


def test_with_params_validates_and_rebuilds(paper):
    s = paper["b"].with_params("controller_node", {"trip.max_error": 0.5, "afc.eta_f": 0.25})
    assert s.controller.loop.trip_max_error == 0.5 and s.controller.afc.eta_f == 0.25
    assert paper["b"].controller.loop.trip_max_error == 0.0  # the original is untouched
    with pytest.raises(ParameterError, match=r"controller_node\.afc\.eta_f: must be a double in \[0, 1000\]"):
        paper["b"].with_params("controller_node", {"afc.eta_f": -1.0})


def test_a_layer_reaches_the_nested_configs():
    s = load_scenario(SCENARIOS / "paper_b.yaml", layers=[CONFIG / "realtime.yaml"])
    assert not s.plant.loop.lockstep and not s.controller.loop.lockstep
    assert s.plant.effort_limit == s.controller.effort_limit == (200.0, 200.0)  # one value: every joint's
    # realtime.yaml: 5000 points
    assert isinstance(s.reference, ReferenceConfig) and s.reference.horizon_s == pytest.approx(5.0)


def test_a_core_group_must_rule_each_field_exactly():
    """A core dataclass's fields are parameters only through their rules: a misspelt or a
    forgotten rule is an error when the schema is declared (at import), not a missing key later."""
    rules = {k: v for k, v in ARM_RULES.items() if k != "de"}
    with pytest.raises(TypeError, match=r"missing \['de'\]"):
        group(ArmParams, rules=rules)
    with pytest.raises(TypeError, match=r"unknown \['m_1'\]"):
        group(ArmParams, rules={**ARM_RULES, "m_1": positive("a typo")})


def test_the_ros_type_is_the_annotation():
    assert ros_type(float, "x") == "double" and ros_type(int, "x") == "integer" and ros_type(bool, "x") == "bool"
    assert ros_type(Tuple[float, ...], "x") == "double_array" and ros_type(Tuple[float, float], "x") == "double_array"
    assert ros_type(Sequence[float], "x") == "double_array" and ros_type(Tuple[str, ...], "x") == "string_array"
    with pytest.raises(TypeError, match="no ROS parameter type"):
        ros_type(Tuple[int, ...], "x")
    with pytest.raises(TypeError, match="no ROS parameter type"):
        ros_type(Dict[str, float], "x")


def test_every_declared_parameter_reaches_the_config_and_back():
    """Each parameter's value lands in the configuration: change every one from its default and
    find the new value where the schema put it (by building with it and comparing the two);
    every optional group switched on, so that its values are read (the controller's per-joint
    rule base learns around a URDF: the paper's arm's)."""
    for node, specs in ALL_NODES.items():
        on = {**defaults(node), **{s.name: True for s in specs if s.name.endswith(".enabled")}}
        if node == "controller_node":
            on["urdf_file"] = "package://afc_ros/config/urdf/paper_two_link.urdf"
        base = make_config(node, on)
        for s in specs:
            if s.type != "double":
                continue
            changed = dict(on)
            value = s.default + 1.0 if s.high is None or s.default + 1.0 <= s.high else (s.default + (s.low or 0.0)) / 2
            if value == s.default:
                continue
            changed[s.name] = value
            try:
                config = make_config(node, changed)
            except ParameterError:
                continue  # a rule across parameters (e.g. the reference horizon) refuses this one
            assert config != base, f"{node}.{s.name} does not reach the configuration"
