"""The URDF arms' whole-loop kernel (core.compiled.run_whole over kernels/urdf_loop.py)
against afc_ros.sim's per-tick loop and against the reference numerics (Pinocchio's model,
the numpy laws), stepped by core.simulate.simulate.

Whole 20 s runs of every law on the shipped arms (the payload change included), every
disturbance and joint friction on, behind the robots' interfaces, and runs that end at a
joint's limit: the same samples (to 1e-9 of their range; behind an encoder, whose rounding
turns any difference into a count, the per-tick loop's exactly), the same stop and message.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from afc_ros.configuration.build import build_controller, build_plant
from afc_ros.configuration.files import load_scenario
from afc_ros.core.compiled import run_whole, runs_whole
from afc_ros.core.simulate import simulate

from support import CONFIG, SCENARIOS

TOL = 1e-9  # of the range over the run

#: Every disturbance the URDF plant takes, over ur5.yaml's payload: a sinusoidal torque, noise,
#: and Coulomb + viscous joint friction (implicit, [P6]) that afc's nominal model does not know.
HARSH = {"disturbance.torque.enabled": True, "disturbance.torque.bias": [1.0] * 6,
         "disturbance.torque.amplitude": [2.0] * 6, "disturbance.torque.omega": 2.0,
         "disturbance.friction.enabled": True, "disturbance.friction.viscous": [0.5] * 6,
         "disturbance.friction.coulomb": [0.3] * 6, "disturbance.noise.enabled": True,
         "disturbance.noise.std": [0.2] * 6, "disturbance.noise.seed": 3}


def _scenario(name: str):
    """``arm`` or ``arm+profile`` (an interface file of config/interfaces) or ``ur5+harsh``."""
    arm, _, extra = name.partition("+")
    if extra == "harsh":
        return load_scenario(SCENARIOS / f"{arm}.yaml").with_params("plant_node", HARSH)
    layers = [CONFIG / "interfaces" / f"{extra}.yaml"] if extra else []
    return load_scenario(SCENARIOS / f"{arm}.yaml", layers=layers)


def _runs(scenario, kind: str, against: str, duration: float = 20.0) -> dict:
    """{"per_tick": simulate's run with the ``against`` numerics, "whole": run_whole's}, each
    with its plant and law."""
    out = {}
    for name, impl, run in (("per_tick", against, simulate), ("whole", "compiled", run_whole)):
        plant = build_plant(replace(scenario.plant, implementation=impl))
        law = build_controller(replace(scenario.controller, implementation=impl), kind)
        out[name] = (run(plant, law, scenario.reference.shape, scenario.plant.x0, duration, scenario.control_period),
                     plant, law)
    return out


def _assert_same(runs: dict, what, exact: bool = False) -> None:
    slow, fast = runs["per_tick"][0], runs["whole"][0]
    assert (fast.diverged, fast.message, fast.stopped_at) == (slow.diverged, slow.message, slow.stopped_at), what
    assert len(fast.t) == len(slow.t), what
    np.testing.assert_array_equal(fast.t, slow.t)
    for key in ("x", "qd", "dqd", "u") + (("seen",) if slow.seen is not None else ()):
        a, b = getattr(slow, key), getattr(fast, key)
        if exact:
            np.testing.assert_array_equal(a, b, err_msg=f"{what} {key}")
            continue
        gap, span = float(np.abs(a - b).max()), max(float(np.ptp(a)), 1e-12)
        assert gap <= TOL * span, (what, key, gap, span)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "panda"])
@pytest.mark.parametrize("kind", ["afc", "pd", "ct"])
def test_a_whole_run_equals_the_reference(name, kind):
    """Pinocchio's model and the numpy laws tick by tick, and the kernel over the trees."""
    scenario = _scenario(name)
    runs = _runs(scenario, kind, against="reference")
    _assert_same(runs, (name, kind))
    fast, _, law = runs["whole"]
    assert not fast.diverged, fast.message
    assert len(fast.t) == 20000 and np.ptp(fast.q) > 0.5  # a real run, not an arm at rest
    if kind == "afc":  # the learned state is left as simulate leaves it
        theta = runs["per_tick"][2].state
        assert np.abs(law.state - theta).max() <= TOL * np.ptp(theta) and np.ptp(theta) > 0.0


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["afc", "pd", "ct"])
def test_every_disturbance_and_joint_friction_as_the_per_tick_loop(kind):
    """The torque, the noise and Coulomb friction (its Newton solves, [P6]) with the payload: the
    per-tick compiled loop's samples.  (Against the reference numerics each period agrees,
    test_compiled_urdf_plant.py; over a whole run of this case the wrist's loop, a 0.2 N m
    noise on its small inertia under afc's boundary layer, multiplies a rounding difference
    of 1e-13 into 0.1 rad within a few seconds: a sensitive loop, not a different one.)"""
    runs = _runs(_scenario("ur5+harsh"), kind, against="compiled")
    _assert_same(runs, ("harsh", kind))
    fast = runs["whole"][0]
    assert not fast.diverged and len(fast.t) == 20000, fast.message


@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda+franka", "ur5+ur_direct_torque", "ur5+encoder_500hz"])
@pytest.mark.parametrize("kind", ["afc", "ct"])
def test_a_whole_run_behind_a_robot_interface_is_the_per_tick_loop(name, kind):
    """The interface ([I1]-[I8]) of kernels/loop.py on m joints, the robot's gravity
    compensation [I7] by the tree: afc_ros.sim's per-tick loop, count for count."""
    runs = _runs(_scenario(name), kind, against="compiled")
    _assert_same(runs, (name, kind), exact=True)
    fast = runs["whole"][0]
    assert fast.seen is not None and len(fast.t) > 5000


def test_a_joints_limit_ends_both_alike():
    """ur5's shoulder with a velocity limit below what the run needs: the robot's protective
    stop at the same tick, with the same words, the plant left stopped."""
    scenario = _scenario("ur5")
    urdf = build_plant(scenario.plant).nominal_arm
    assert "shoulder_pan_joint" in urdf.joint_limits.names
    runs = _runs(scenario, "ct", against="compiled", duration=3.0)
    slow_base = runs["per_tick"][0]
    need = float(np.abs(slow_base.dq).max(axis=0)[1])  # shoulder_lift's fastest
    assert need > 0.1
    limited = {}
    for impl in ("per_tick", "whole"):
        plant = build_plant(scenario.plant)
        limits = plant.limits
        plant.limits = replace(limits, velocity=(limits.velocity[0], 0.8 * need, *limits.velocity[2:]))
        law = build_controller(scenario.controller, "ct")
        run = simulate if impl == "per_tick" else run_whole
        limited[impl] = (run(plant, law, scenario.reference.shape, scenario.plant.x0, 3.0, scenario.control_period),
                         plant, law)
    _assert_same(limited, "velocity limit")
    fast, plant, _ = limited["whole"]
    assert fast.message.startswith("robot stopped: shoulder_lift_joint at ")
    assert "past its velocity limit" in fast.message
    assert plant.stopped is not None and plant.stopped in fast.message and 0.0 < fast.stopped_at < 3.0


def test_what_the_urdf_kernel_does_not_take():
    """The reference numerics, or afc's full grid on a URDF arm, stay with simulate."""
    scenario = _scenario("ur5")
    ref = scenario.reference.shape
    fast_plant = build_plant(scenario.plant)
    for kind in ("afc", "pd", "ct"):
        assert runs_whole(fast_plant, build_controller(scenario.controller, kind), ref), kind
    slow_plant = build_plant(replace(scenario.plant, implementation="reference"))
    slow_law = build_controller(replace(scenario.controller, implementation="reference"), "pd")
    assert not runs_whole(slow_plant, build_controller(scenario.controller, "pd"), ref)
    assert not runs_whole(fast_plant, slow_law, ref)
    planar = _scenario("planar3")  # afc on the paper's full grid (3^6 rules), no model
    assert planar.controller.residual is None
    grid = build_controller(planar.controller, "afc")
    assert not runs_whole(build_plant(planar.plant), grid, planar.reference.shape)
    with pytest.raises(TypeError, match="simulate"):
        run_whole(build_plant(planar.plant), grid, planar.reference.shape, planar.plant.x0, 1.0,
                  planar.control_period)
