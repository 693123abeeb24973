"""[P6]: the joints' friction of a URDF arm, stepped by backward Euler around RK4.

A URDF's <dynamics damping friction> on a light link has time constants far below the plant's
sub-step (the UFactory xArm7's wrist: microseconds); explicit RK4 blows up there.  The plant
must stay stable at any step, come to rest rather than overshoot, keep a joint that Coulomb
friction holds still, and stay accurate where the friction is mild.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from afc_ros.configuration.build import build_plant
from afc_ros.configuration.checks import make_config, validate
from afc_ros.core.disturbance import Friction
from afc_ros.core.plant import Plant
from afc_ros.core.urdf import UrdfArm
from afc_ros.errors import ParameterError

from support.urdfs import robots, turntable

XARM7 = "xarm_description/urdf/xarm7.urdf"


def spin_down(arm: UrdfArm, v0: float, periods: int, substeps: int = 2, torque: float = 0.0) -> np.ndarray:
    """q' at each 1 ms period from q' = v0 under a constant torque."""
    x, out = np.array([0.0, v0]), []
    for k in range(periods):
        x = arm.step(k * 1e-3, x, [torque], 1e-3, substeps)
        out.append(x[1])
    return np.array(out)


def test_mild_damping_decays_as_the_exact_exponential_at_first_order():
    """b / I = 0.5 /s: after 2 s, q' is v0 e^(−bt/I) to 1e-4 (relative), the error halving with
    twice the sub-steps: backward Euler is first order in the friction's share."""
    arm, exact = turntable(1.0, damping=0.5), math.exp(-1.0)
    coarse, fine = (abs(spin_down(arm, 1.0, 2000, substeps)[-1] / exact - 1.0) for substeps in (2, 4))
    assert coarse < 1e-4 and fine == pytest.approx(coarse / 2.0, rel=0.01)


def test_a_stiff_damped_joint_comes_to_rest_without_overshoot():
    """b / I = 1e4 /s, 5 times RK4's limit at the 0.5 ms sub-step: q' falls monotonically
    towards 0 and never changes sign; the same friction explicit in RK4 grows without bound."""
    arm = turntable(1e-3, damping=10.0)
    v = spin_down(arm, 2.0, 20)
    assert np.all(v >= 0.0) and np.all(np.diff(v) <= 0.0) and v[0] < 0.1 * 2.0 and v[-1] < 1e-12
    explicit = arm.with_friction([])  # the friction as a disturbance inside RK4, as before [P6]
    x = np.array([0.0, 2.0])
    for k in range(20):
        x = explicit.step(k * 1e-3, x, [0.0], 1e-3, 2, arm.friction[0])
    assert abs(x[1]) > 1e3


def test_coulomb_friction_holds_a_joint_that_torque_does_not_break_loose():
    """Coulomb 1 N m, viscous 2 N m s on 1.3e-4 kg m² (the xArm7's last joint): under 0.5 N m,
    below the breakaway torque, a spinning joint stops at the smoothed model's creep (0.5 =
    2 q' + tanh(q' / 0.01), q' = 5.3e-3 rad/s) and stays there, no chatter; under 3 N m it
    turns at (3 − 1) / 2 = 1 rad/s."""
    arm = turntable(1.3e-4, damping=2.0, friction=1.0)
    held = spin_down(arm, 3.0, 200, torque=0.5)
    creep = held[-1]
    assert 0.5 == pytest.approx(2.0 * creep + math.tanh(creep / 0.01), rel=1e-9)
    assert np.all(np.abs(held[20:] - creep) < 1e-9)
    loose = spin_down(arm, 0.0, 200, torque=3.0)
    assert loose[-1] == pytest.approx(1.0, rel=1e-3)


def test_the_xarm7_with_its_urdf_friction_is_stable_at_two_substeps():
    """The xArm7 (its URDF's damping 2-10 N m s and friction 1 N m on links down to 1e-4
    kg m²) held by its gravity torque from a fast start: every joint comes to rest, the state
    finite, its kinetic energy never above the start's."""
    bare = UrdfArm.from_file(robots() / XARM7)
    viscous, coulomb = bare.joint_friction
    assert min(viscous) >= 2.0 and min(coulomb) == 1.0
    arm = bare.with_friction([Friction(viscous, coulomb)])
    q = np.array([0.0, -0.5, 0.0, 1.0, 0.0, 1.0, 0.0])
    x = np.empty(14)
    x[0::2], x[1::2] = q, 1.0
    energy0 = 0.5 * x[1::2] @ arm.mass_matrix(x[0::2]) @ x[1::2]
    for k in range(500):
        x = arm.step(k * 1e-3, x, arm.gravity(x[0::2]), 1e-3, 2)
        assert np.all(np.isfinite(x))
        assert 0.5 * x[1::2] @ arm.mass_matrix(x[0::2]) @ x[1::2] <= energy0 * (1.0 + 1e-9)
    assert np.max(np.abs(x[1::2])) < 0.01


def test_the_two_link_arm_refuses_a_sub_step_its_explicit_friction_cannot_take():
    """The two-link arm keeps its friction explicit in RK4 (as its compiled kernel does):
    viscous 1000 N m s on link 2 (1.9 kg m²) decays at 0.25 ms, beyond RK4's reach at one
    1 ms sub-step.  That is refused at start, naming plant_node.substeps and the count that is
    stable; at that count the released arm stays bounded, at one sub-step it grows past 1e3."""
    values = {"substeps": 1, "disturbance.friction.enabled": True, "disturbance.friction.viscous": [1000.0] * 2,
              "disturbance.friction.coulomb": [0.0] * 2}
    with pytest.raises(ParameterError, match=r"plant_node\.substeps: 1 RK4 sub-steps per 1 ms are unstable .* "
                                             r"take substeps ≥ 2, or a larger disturbance\.friction\.smoothing"):
        build_plant(make_config("plant_node", validate("plant_node", values, "test")))
    plant = build_plant(make_config("plant_node", validate("plant_node", {**values, "substeps": 2}, "test")))

    def largest(plant: Plant) -> float:
        x, top = np.array([0.3, 1.0, 0.2, -1.0]), 0.0
        for k in range(500):
            x = plant.step(k * 1e-3, x, [0.0, 0.0])
            top = max(top, float(np.max(np.abs(x))))
        return top

    assert largest(plant) < 1.0
    assert largest(Plant(plant.nominal_arm, 1e-3, 1, plant.disturbance)) > 1e3
