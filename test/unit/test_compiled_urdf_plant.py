"""The compiled plant of a URDF arm (core.compiled.CompiledUrdfPlant, kernels/urdf_plant.py)
against the reference (UrdfArm.step through Pinocchio): the same period, to 1e-12 of the
state, with everything a period carries: the torque held and clamped, the sinusoidal torque
and the noise at every stage, the joints' friction implicit ([P6]: viscous alone, one linear
solve; Coulomb, Newton), the payload's body from its time, a robot interface's pieces."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from afc_ros.configuration.build import build_plant
from afc_ros.configuration.files import load_scenario
from afc_ros.core.compiled import CompiledUrdfPlant
from afc_ros.core.disturbance import Friction
from afc_ros.core.plant import Plant
from afc_ros.errors import SimulationDiverged

from support import CONFIG, SCENARIOS
from support.urdfs import turntable


def pair(scenario):
    """The scenario's plant in both implementations."""
    return {impl: build_plant(replace(scenario.plant, implementation=impl)) for impl in ("reference", "compiled")}


def disturbed(name: str, layers=(), scale: float = 1.0):
    """A shipped URDF scenario with the sinusoidal torque and the noise on every joint (times
    ``scale`` N m), its limits off (random torques would stop the arm), its payload picked up
    at 1 s."""
    scenario = load_scenario(SCENARIOS / f"{name}.yaml", layers=layers)
    m = len(scenario.plant.joint_names)
    return scenario.with_params("plant_node", {
        "joint_limits": False, "disturbance.payload.time": 1.0,
        "disturbance.torque.enabled": True, "disturbance.torque.bias": [0.5 * scale] * m,
        "disturbance.torque.amplitude": [scale] * m, "disturbance.torque.omega": 3.0,
        "disturbance.noise.enabled": True, "disturbance.noise.std": [0.3 * scale] * m})


def compare_periods(plants, x0, periods: int, spread: float, seed: int = 3) -> float:
    """Worst difference of the two plants' period from the same state (the reference's
    trajectory), under gravity's torque plus Gaussian torques of ``spread`` N m, relative to
    the state's size."""
    reference, compiled = plants["reference"], plants["compiled"]
    arm = reference.nominal_arm
    rng = np.random.default_rng(seed)
    x, worst = np.asarray(x0, dtype=float), 0.0
    for k in range(periods):
        u = arm.gravity(x[0::2]) + rng.normal(0.0, spread, arm.n_joints)
        a, b = reference.step(k * 1e-3, x, u), compiled.step(k * 1e-3, x, u)
        worst = max(worst, float(np.max(np.abs(a - b))) / max(1.0, float(np.max(np.abs(a)))))
        x = a
    return worst


@pytest.mark.parametrize("name, scale", [("ur5", 1.0), ("panda", 1.0), ("so101", 0.05)])
def test_each_period_is_the_reference_one(name, scale):
    """2 s of periods across the payload change: the UR5 (no joint friction), the Panda (its
    URDF's viscous damping, implicit), the SO-101 (a light arm: torques of 0.05 N m)."""
    scenario = disturbed(name, scale=scale)
    plants = pair(scenario)
    assert type(plants["compiled"]) is CompiledUrdfPlant and type(plants["reference"]) is Plant
    assert compare_periods(plants, scenario.plant.x0, 2000, scale) <= 1e-12


def test_coulomb_friction_is_the_reference_newton(tmp_path):
    """The UR5 with viscous and Coulomb friction on every joint (disturbance.friction, steep:
    smoothing 0.001 rad/s, a slope of 3000 N m s at rest): the Newton iterations of [P6] agree
    to 1e-10 of the state (each stops at 1e-12 of the velocity, four a period)."""
    scenario = disturbed("ur5").with_params("plant_node", {
        "disturbance.friction.enabled": True, "disturbance.friction.viscous": [2.0] * 6,
        "disturbance.friction.coulomb": [3.0] * 6, "disturbance.friction.smoothing": 0.001})
    plants = pair(scenario)
    assert len(plants["compiled"].nominal_arm.friction) == 1
    assert compare_periods(plants, scenario.plant.x0, 1500, 5.0) <= 1e-10


def test_behind_a_robot_interface_the_pieces_are_the_reference_ones():
    """ur5 behind the UR profile (2 ms latency: each period integrates in two pieces, the
    plant's advance at other step sizes), with the interface's own draws: equal states."""
    scenario = disturbed("ur5", layers=[CONFIG / "interfaces" / "ur_direct_torque.yaml"])
    robots = pair(scenario)
    assert type(robots["compiled"].plant) is CompiledUrdfPlant
    x = {impl: scenario.plant.x0.copy() for impl in robots}
    arm = robots["reference"].plant.nominal_arm
    for k in range(1500):
        for impl, robot in robots.items():
            seen = robot.sense(k * 1e-3, x[impl])
            x[impl] = robot.step(k * 1e-3, x[impl], arm.gravity(seen[0::2]) * 0.1)
    assert np.max(np.abs(x["reference"] - x["compiled"])) <= 1e-10 * max(1.0, np.max(np.abs(x["reference"])))


def test_one_joint_two_frictions_and_a_failed_solve():
    """A one-joint arm (every scratch array 1 × 1) with two friction models of different
    smoothing (its URDF's and a configured one, steep: 0.002 rad/s): the compiled periods are
    the reference's to 1e-10, as the UR5's with Coulomb friction; a body with no inertia about
    its joint makes both plants report divergence, not a number."""
    arm = turntable(0.02, damping=0.5, friction=0.3)
    arm = arm.with_friction([*arm.friction, Friction((0.2,), (1.0,), 0.002)])
    plants = {"reference": Plant(arm, 1e-3, 2), "compiled": CompiledUrdfPlant(arm, 1e-3, 2)}
    rng, x = np.random.default_rng(5), np.array([0.0, 2.0])
    for k in range(1000):
        u = [float(rng.normal(0.0, 2.0))]
        a, b = plants["reference"].step(k * 1e-3, x, u), plants["compiled"].step(k * 1e-3, x, u)
        assert np.max(np.abs(a - b)) <= 1e-10 * max(1.0, np.max(np.abs(a))), k
        x = a
    for massless in (turntable(0.0), turntable(0.0, damping=0.5)):
        for plant in (Plant(massless, 1e-3, 2), CompiledUrdfPlant(massless, 1e-3, 2)):
            with pytest.raises(SimulationDiverged):
                plant.step(0.0, np.array([0.0, 0.0]), [1.0])
