"""The core objects a configuration describes, for the offline simulation and the nodes alike."""

from __future__ import annotations

from typing import Any, Optional, Union

from ..core.arm import TwoLinkArm
from ..core.disturbance import Friction, RandomTorqueNoise, SumOfDisturbances
from ..core.fuzzy import FuzzyBasis
from ..core.plant import Plant
from ..core.tracking import Controller
from ..core.urdf import UrdfArm, UrdfError, read_urdf
from ..laws import LAW_NAMES, LAWS, PLANT
from ..share import NotFound, resolve
from .schema import ControllerConfig, PlantConfig
from .spec import ParameterError

Arm = Union[TwoLinkArm, UrdfArm]


def robot_description(c: PlantConfig) -> str:
    """The arm's URDF text: robot_description, the file urdf_file names, or the two-link arm's
    own (TwoLinkArm.to_urdf), which plant_node publishes as /robot_description."""
    if c.robot_description:
        return c.robot_description
    if c.urdf_file:
        try:
            return read_urdf(resolve(c.urdf_file))
        except (NotFound, UrdfError) as exc:
            raise ParameterError(f"{c.NODE}.urdf_file: {exc}") from None
    return TwoLinkArm(c.arm).to_urdf()


def build_arm(c: PlantConfig) -> Arm:
    """The arm the configuration describes: the closed-form two-link arm (arm.*), or the URDF's
    joints named by joint_names, the held ones locked; ParameterError naming the parameter if
    the URDF cannot be used or its joints are not joint_names."""
    if not c.urdf:
        return TwoLinkArm(c.arm)
    where = f"{c.NODE}.{'urdf_file' if c.urdf_file else 'robot_description'}"
    try:
        arm = UrdfArm(robot_description(c), c.gravity, c.urdf_file or "robot_description", c.held)
    except UrdfError as exc:
        raise ParameterError(f"{where}: {exc}") from None
    if arm.joint_names != c.joint_names:
        raise ParameterError(f"{c.NODE}.joint_names: must be the URDF's movable joints that are not held, in its "
                             f"order: {list(arm.joint_names)}, got {list(c.joint_names)}")
    return arm


def build_plant(c: PlantConfig) -> Plant:
    """The plant of [P1] with the disturbances the configuration enables (in the compiled
    kernel's order: torque, friction, noise), then a URDF's own joint friction (its
    ``<dynamics damping friction>``, which Pinocchio's ABA leaves out).  The two-link arm runs
    on the chosen implementation; a URDF arm on Pinocchio (compiled C++) either way."""
    arm = build_arm(c)
    parts: list[Any] = [d for d in (c.torque, c.friction) if d is not None]
    if c.noise is not None:
        parts.append(RandomTorqueNoise(c.noise.std, c.noise.sample_period, c.noise.seed))
    limit = c.effort_limit
    if isinstance(arm, UrdfArm):
        viscous, coulomb = arm.joint_friction
        if any(viscous) or any(coulomb):
            parts.append(Friction(viscous, coulomb))
        limit = tuple(own or urdf for own, urdf in zip(c.effort_limit, arm.effort_limit))
    disturbance = parts[0] if len(parts) == 1 else (SumOfDisturbances(tuple(parts)) if parts else None)
    cls = PLANT.cls(c.implementation) if isinstance(arm, TwoLinkArm) else Plant
    try:
        return cls(arm, c.step_size, c.substeps, disturbance, c.payload, limit)
    except UrdfError as exc:  # the payload's frame
        raise ParameterError(f"{c.NODE}.disturbance.payload.frame: {exc}") from None


def build_controller(c: ControllerConfig, kind: Optional[str] = None) -> Controller:
    """The control law ``kind`` (default: ``controller_type``) at the period 1/control_rate."""
    kind = kind or c.controller_type
    if kind not in LAWS:
        raise ParameterError(f"controller_type must be one of {', '.join(LAW_NAMES)}, got {kind!r}")
    law, m = LAWS[kind], len(c.joint_names)  # every per-joint array has m entries (spec.check_joint_sizes)
    cls = law.numerics.cls(c.implementation)
    if not law.model_based:  # afc: the rule base from fuzzy.*, for any number of joints
        basis = FuzzyBasis.uniform(2 * m, c.fuzzy.centers, c.fuzzy.width)
        return cls(c.afc, basis, c.control_period, c.effort_limit)
    if m != 2:
        raise ParameterError(f"controller_node.controller_type: {kind} uses the two-link arm's model (model.*), so "
                             f"joint_names must name 2 joints, not {m}; afc works for any number")
    return cls(TwoLinkArm(c.model), c.afc.lam, c.afc.k0, c.effort_limit)
