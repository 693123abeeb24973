"""The core objects a configuration describes, for the offline simulation and the nodes alike,
and one offline closed-loop run of a scenario built from them (``run_offline``)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Optional, Sequence, Tuple, Union

from ..core.arm import ArmParams, TwoLinkArm
from ..core.disturbance import Friction, RandomTorqueNoise, SumOfDisturbances
from ..core.fuzzy import FuzzyBasis
from ..core.interface import RobotInterface
from ..core.laws import LAWS, LAW_NAMES, PLANT, URDF_PLANT, compiled_module
from ..core.plant import Plant, stable_substeps
from ..core.safety import JointLimits
from ..core.simulate import SimResult, simulate
from ..core.tracking import Controller
from ..core.urdf import UrdfArm, read_urdf
from ..errors import NotFound, ParameterError, UrdfError
from ..system.share import resolve
from .files import Scenario
from .schema import ControllerConfig, PlantConfig, RobotDescriptionParams, check_arm_joints

Arm = Union[TwoLinkArm, UrdfArm]


def robot_description(robot: RobotDescriptionParams, arm: ArmParams, node: str) -> str:
    """The arm's URDF text: robot_description, the file urdf_file names, or the two-link arm's
    own (TwoLinkArm.to_urdf of ``arm``), which plant_node publishes as /robot_description."""
    if robot.robot_description:
        return robot.robot_description
    if robot.urdf_file:
        try:
            return read_urdf(resolve(robot.urdf_file))
        except (NotFound, UrdfError) as exc:
            raise ParameterError(f"{node}.urdf_file: {exc}") from None
    return TwoLinkArm(arm).to_urdf()


def build_arm(robot: RobotDescriptionParams, arm: ArmParams, joint_names: Sequence[str], node: str) -> Arm:
    """The arm ``robot`` describes: the closed-form two-link arm of ``arm`` without a URDF, or
    the URDF's joints named by joint_names, the held ones locked; ParameterError naming the
    parameter if the URDF cannot be used or its joints are not joint_names."""
    if not robot.urdf:
        return TwoLinkArm(arm)
    where = f"{node}.{'urdf_file' if robot.urdf_file else 'robot_description'}"
    try:
        model = UrdfArm(robot_description(robot, arm, node), robot.gravity, robot.urdf_file or "robot_description",
                        robot.held)
    except UrdfError as exc:
        raise ParameterError(f"{where}: {exc}") from None
    if model.joint_names != tuple(joint_names):
        raise ParameterError(f"{node}.joint_names: must be the URDF's movable joints that are not held, in its "
                             f"order: {list(model.joint_names)}, got {list(joint_names)}")
    return model


def effort_limits(given: Sequence[float], m: int, urdf: Optional[Sequence[float]] = None) -> Tuple[float, ...]:
    """Per joint: the smaller of effort_limit's (one value: for every joint) and the URDF's
    ``<limit effort>`` (``urdf``); 0 (unlimited) where neither limits, the two-link arm's default."""
    own = tuple(given) * m if len(given) == 1 else tuple(given)
    urdf = tuple(urdf) if urdf is not None else (0.0,) * m
    return tuple(min(v for v in (a, b) if v > 0.0) if a > 0.0 or b > 0.0 else 0.0 for a, b in zip(own, urdf))


def build_plant(c: PlantConfig) -> Plant:
    """The plant of [P1] with the disturbances the configuration enables, in the chosen
    implementation, and the joints' limits a URDF gives (``plant_node.joint_limits``).  The
    two-link arm's friction is one of its disturbances (the compiled kernel's order: torque,
    friction, noise), explicit in RK4, its time constants checked against the sub-step
    (``check_explicit_friction``).  A URDF arm's joint friction (the configured one and the
    URDF's ``<dynamics damping friction>``, which Pinocchio's ABA leaves out) belongs to the arm
    and is integrated implicitly, [P6], since a URDF's light links make it stiff; its
    disturbances are the torque and the noise; compiled, its period is one kernel call over its
    tree (CompiledUrdfPlant), else Pinocchio's calls (the reference)."""
    arm = build_arm(c.robot, c.arm, c.joint_names, c.NODE)
    frictions: list[Friction] = [c.friction] if c.friction is not None else []
    if isinstance(arm, UrdfArm):
        viscous, coulomb = arm.joint_friction
        if any(viscous) or any(coulomb):
            frictions.append(Friction(viscous, coulomb))
        arm = arm.with_friction(frictions)
        parts: list[Any] = [d for d in (c.torque,) if d is not None]
    else:
        check_explicit_friction(arm, c.friction, c)
        parts = [d for d in (c.torque, c.friction) if d is not None]
    if c.noise is not None:
        parts.append(RandomTorqueNoise(c.noise.std, c.noise.sample_period, c.noise.seed))
    limit = effort_limits(c.effort_limit, arm.n_joints, arm.effort_limit if isinstance(arm, UrdfArm) else None)
    disturbance = parts[0] if len(parts) == 1 else (SumOfDisturbances(tuple(parts)) if parts else None)
    cls = (PLANT if isinstance(arm, TwoLinkArm) else URDF_PLANT).cls(c.implementation)
    limits = arm.joint_limits if isinstance(arm, UrdfArm) and c.joint_limits else None
    start = None if limits is None else limits.violation(0.0, c.x0)
    if start is not None:  # a run that would stop before its first step
        raise ParameterError(f"{c.NODE}.initial_positions / initial_velocities: {start.split(';')[0]}; start inside "
                             "the limits (or set joint_limits false)")
    try:
        plant = cls(arm, c.step_size, c.substeps, disturbance, c.payload, limit, limits)
    except UrdfError as exc:  # the payload's frame
        raise ParameterError(f"{c.NODE}.disturbance.payload.frame: {exc}") from None
    return plant if c.interface is None else behind_interface(c, plant, frictions)


def behind_interface(c: PlantConfig, plant: Plant, frictions: Sequence[Friction]) -> RobotInterface:
    """``plant`` behind the robot interface c.interface describes; the robot's compensation
    model [I7] is the arm with its masses and inertias times compensation_mass_scale (no
    payload; compiled, its gravity by the kernels over its tree), and the friction it compensates
    a share of is the plant's own friction models."""
    p = c.interface
    s = p.compensation_mass_scale
    model = plant.nominal_arm if s == 1.0 else _scaled(plant.nominal_arm, s)
    if isinstance(model, UrdfArm) and c.implementation == "compiled":  # g(q) by the kernels, as the whole loop's
        model = compiled_module().TreeGravity(model)
    friction = frictions[0] if len(frictions) == 1 else (SumOfDisturbances(tuple(frictions)) if frictions else None)
    try:
        return RobotInterface(plant, p, model, friction)
    except ValueError as exc:  # the per-joint sizes
        raise ParameterError(f"{c.NODE}.interface.{exc}") from None


def check_explicit_friction(arm: TwoLinkArm, friction: Optional[Friction], c: PlantConfig) -> None:
    """Refuse sub-steps that RK4 cannot take with ``friction`` explicit, naming the count that
    it can (core.plant.stable_substeps)."""
    if friction is None:
        return
    need, tau = stable_substeps(arm, friction, c.step_size)
    if c.substeps < need:
        raise ParameterError(
            f"{c.NODE}.substeps: {c.substeps} RK4 sub-steps per {c.step_size * 1e3:g} ms are unstable with this "
            f"friction (time constant {tau * 1e3:.3g} ms: its slope at rest, viscous + coulomb / smoothing, over "
            f"the arm's inertia); take substeps ≥ {need}, or a larger disturbance.friction.smoothing")


def _scaled(arm: Arm, s: float) -> Arm:
    """``arm`` with its masses and inertias times ``s`` (a model error as declared)."""
    if isinstance(arm, UrdfArm):
        return arm.scaled(s)
    return TwoLinkArm(replace(arm.params, m1=arm.params.m1 * s, me=arm.params.me * s, i1=arm.params.i1 * s,
                              ie=arm.params.ie * s))


def build_controller(c: ControllerConfig, kind: Optional[str] = None) -> Controller:
    """The control law ``kind`` (default: ``controller_type``) at the period 1/control_rate."""
    kind = kind or c.controller_type
    if kind not in LAWS:
        raise ParameterError(f"controller_type must be one of {', '.join(LAW_NAMES)}, got {kind!r}")
    law, m = LAWS[kind], len(c.joint_names)  # every per-joint array has m entries (spec.check_joint_sizes)
    cls = law.numerics.cls(c.implementation)
    if law.model_based or c.residual is not None:
        try:
            check_arm_joints(c.robot, c.joint_names)
        except ValueError as exc:
            raise ParameterError(f"{c.NODE}: {kind} uses a model of the arm (robot_description, urdf_file or "
                                 f"model.*): {exc}; afc works for any number without one") from None
        model = model_of_the_arm(c)
    else:  # the full grid needs no model; a URDF, if given, still says the effort limits
        model = build_arm(c.robot, c.model, c.joint_names, c.NODE) if c.robot.urdf else None
    limit = effort_limits(c.effort_limit, m, model.effort_limit if isinstance(model, UrdfArm) else None)
    if not law.model_based and c.residual is not None:  # afc, per joint: linear in m around the URDF model
        cls = law.per_joint.numerics.cls(c.implementation)
        try:
            return cls(model, c.afc.lam, c.afc.k0, c.residual, c.fuzzy.centers, c.fuzzy.width, c.control_period,
                       limit, c.afc.loop_delay, c.afc.delay_margin, c.torque_rate_limit)
        except UrdfError as exc:  # the rated payload's frame [R9]
            raise ParameterError(f"{c.NODE}.residual.payload_frame: {exc}") from None
    if not law.model_based:  # afc: the paper's full grid from fuzzy.*, for any number of joints
        basis = FuzzyBasis.uniform(2 * m, c.fuzzy.centers, c.fuzzy.width)
        return cls(c.afc, basis, c.control_period, limit, c.torque_rate_limit)
    if isinstance(model, TwoLinkArm):
        return cls(model, c.afc.lam, c.afc.k0, limit)
    # a URDF arm: Pinocchio's model (reference) or its tree in the kernels (compiled); pd per joint
    extra = {"coupled": False} if kind == "pd" else {}
    return law.tree.cls(c.implementation)(model, c.afc.lam, c.afc.k0, limit, **extra)


def controller_limits(c: ControllerConfig) -> Optional[JointLimits]:
    """The joints' limits the controller trips before (trip.position_margin,
    trip.velocity_margin): the URDF's; None for the two-link arm, which has none."""
    if not c.robot.urdf:
        return None
    return build_arm(c.robot, c.model, c.joint_names, c.NODE).joint_limits


def model_of_the_arm(c: ControllerConfig) -> Arm:
    """The model-based laws' (and the per-joint afc's) model: the arm ``c.robot`` describes, its masses and inertias
    times model_mass_scale (the declared model error)."""
    s = c.model_mass_scale
    if not c.robot.urdf:
        return _scaled(TwoLinkArm(c.model), s)
    robot = replace(c.robot, gravity=(0.0, 0.0, 0.0)) if c.gravity_compensation else c.robot
    arm = build_arm(robot, c.model, c.joint_names, c.NODE)
    return arm.scaled(s) if s != 1.0 else arm


def run_offline(scenario: Scenario, kind: str, duration: float, implementation: Optional[str] = None) -> SimResult:
    """One closed-loop run of ``scenario`` with control law ``kind``; ``implementation``
    (compiled, reference) overrides the scenario's for plant and controller."""
    plant, controller = scenario.plant, scenario.controller
    if implementation is not None:
        plant, controller = (replace(plant, implementation=implementation),
                             replace(controller, implementation=implementation))
    return simulate(build_plant(plant), build_controller(controller, kind), scenario.reference.shape, plant.x0,
                    duration, scenario.control_period)
