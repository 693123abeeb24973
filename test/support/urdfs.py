"""Real arms' URDFs, and the form MuJoCo (the independent check of Pinocchio) reads them in."""

from __future__ import annotations

import re
from importlib.metadata import distribution
from pathlib import Path

from afc_ros.core.disturbance import Friction
from afc_ros.core.urdf import UrdfArm


def robots() -> Path:
    """The URDFs of the example-robot-data wheel (a cmeel package: files, no Python module)."""
    return Path(str(distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots")))


def inertial_only(urdf: str) -> str:
    """The URDF without its visual and collision elements (their meshes are not MuJoCo's formats
    and do not enter the dynamics), with MuJoCo's compiler told to keep every body and the
    URDF's inertias as they are."""
    urdf = re.sub(r"<(visual|collision)\b.*?</\1>", "", urdf, flags=re.S)
    keep = ('<mujoco><compiler fusestatic="false" discardvisual="true" balanceinertia="false" '
            'inertiafromgeom="false" angle="radian"/></mujoco>')
    return re.sub(r"(<robot\b[^>]*>)", r"\1" + keep, urdf, count=1)


def assert_same_dynamics(arm, reference, rng, samples: int, rtol: float, reach: float = 3.0) -> None:
    """``arm`` and ``reference`` give the same M(q) and q'' at ``samples`` random states
    (|q| <= reach rad, |dq| <= 5 rad/s, |tau| <= 50 N m), to ``rtol`` (M(q): 1e-12)."""
    import numpy as np

    m = arm.n_joints
    for _ in range(samples):
        q, dq, tau = rng.uniform(-reach, reach, m), rng.uniform(-5.0, 5.0, m), rng.uniform(-50.0, 50.0, m)
        np.testing.assert_allclose(arm.mass_matrix(q), reference.mass_matrix(q), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(arm.forward_dynamics(q, dq, tau), reference.forward_dynamics(q, dq, tau),
                                   rtol=rtol, atol=rtol)


def turntable(inertia: float, damping: float = 0.0, friction: float = 0.0, lower: float = -100.0,
              upper: float = 100.0, velocity: float = 10.0) -> UrdfArm:
    """One link turning about the vertical (gravity does no work on it), q'' = (u + d) / inertia,
    its <dynamics> friction attached to the arm as the plant attaches a URDF's ([P6])."""
    urdf = f"""<robot name="turntable">
      <link name="base"/>
      <link name="disc"><inertial><mass value="1"/><origin xyz="0 0 0"/>
        <inertia ixx="1" iyy="1" izz="{inertia}" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="spin" type="revolute"><parent link="base"/><child link="disc"/><axis xyz="0 0 1"/>
        <limit lower="{lower}" upper="{upper}" effort="10" velocity="{velocity}"/>
        <dynamics damping="{damping}" friction="{friction}"/></joint>
    </robot>"""
    arm = UrdfArm(urdf, source="turntable")
    viscous, coulomb = arm.joint_friction
    return arm.with_friction([Friction(viscous, coulomb)] if damping or friction else [])
