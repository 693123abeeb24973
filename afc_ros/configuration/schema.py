"""Every parameter of the package's nodes, declared once, as the typed configuration itself.

One frozen dataclass per node (PlantConfig, ControllerConfig, ReferenceConfig,
RecorderConfig, ReplayConfig).  Each field is a parameter (``param``) or a group of them
(``group``; afc_ros.configuration.spec explains both); what a node needs beyond its
parameters (the loop protocol's config, x(0), the scheduling) is a property computed from
them.  From these classes come, by :func:`afc_ros.configuration.spec.specs`, the ROS
declarations and descriptors (nodes/ros_params.py), the offline checks (checks.py, files.py)
and doc/parameters.md (``python -m afc_ros.configuration``, kept current by a test); by
:func:`afc_ros.configuration.spec.build`, the configuration a node or the offline simulation
runs on.  A rule between several parameters is the class's ``__post_init__``: it holds
offline, at a node's start and for every runtime change alike.

Why dataclasses rather than a YAML file as generate_parameter_library has: the declaration and
the type a node reads are then the same object, with no generated code to keep in step, and
the core's own dataclasses (ArmParams, AfcParams, the disturbances, the reference) are groups
as they are, with their fields' rules here (doc/decisions/0036-one-declaration-per-parameter.md).

No rclpy import: the offline tools and the unit tests run without ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any, ClassVar, Dict, Mapping, Optional, Tuple

import numpy as np

from ..core.arm import ArmParams
from ..core.controller import AfcParams
from ..core.disturbance import Friction, SinusoidalTorque
from ..core.interface import VELOCITY_SOURCES, InterfaceParams
from ..core.laws import IMPLEMENTATIONS, LAWS, LAW_NAMES
from ..core.plant import PayloadChange
from ..core.reference import SinusoidReference
from ..core.residual import ResidualParams
from ..protocol.controller import ControllerLoopConfig
from ..protocol.plant import PlantLoopConfig
from ..system.scheduling import Scheduling, parse_cpus
from .spec import BOOL, ParamSpec, group, param, positive, rule, specs

TWO_LINK_JOINTS = 2  # the paper's closed-form arm; a URDF arm has as many as its joint_names
MODES = ("lockstep", "realtime")
Floats = Tuple[float, ...]
Names = Tuple[str, ...]

_config = dataclass(frozen=True, kw_only=True)

#: [P2] the two-link arm's parameters, for the plant's truth and the controller's model.
ARM_RULES = {
    "m1": positive("Mass of link 1 [kg]"),
    "me": positive("Mass of link 2 with end effector [kg]"),
    "l1": positive("Length of link 1 [m]"),
    "lc1": positive("Distance joint 1 to the centre of mass of link 1 [m]"),
    "lce": positive("Distance joint 2 to the centre of mass of link 2 [m]"),
    "i1": positive("Inertia of link 1 about its centre of mass [kg m^2]"),
    "ie": positive("Inertia of link 2 about its centre of mass [kg m^2]"),
    "de": rule("Angle of link 2's centre of mass from its axis [rad]", low=-math.pi, high=math.pi),
}


def _mode(what: str) -> Any:
    return param("lockstep", f"lockstep: {what}; realtime: paced by the clock", choices=MODES)


def _wait_for_node(topics: str) -> Any:
    return param("", f"A node (e.g. recorder_node; /ns/name for one namespace) that must subscribe to {topics}, "
                 "matched, before this node sends its first message there, so that a recorder started as its own "
                 "process records the run from t = 0 (config/record.yaml); settable until then ('' to go on "
                 "without it); '' = none", read_only=False, empty=True)


def _implementation() -> Any:
    return param("compiled", "Numerics: compiled (numba kernels, loaded or compiled at start-up) or reference (the "
                 "readable numpy code; same results to ~1e-12, 10-20x slower)", choices=IMPLEMENTATIONS)


def _per_joint(default: Floats, description: str, **rule_: Any) -> Any:
    """A per-joint array of the controller or the reference: one entry per joint_names."""
    return param(default, description, per_joint=1, **rule_)


@_config
class SchedulingParams:
    """Real-time scheduling of the node's process (afc_ros.system.scheduling), as ros2_control's
    controller_manager offers it; the loop nodes apply it in realtime mode only."""

    thread_priority: int = param(
        0, "SCHED_FIFO priority of every thread of the process (the executor and the DDS threads); 0 = normal "
        "scheduling. Where the OS refuses, one warning says how to allow it and the node runs on. "
        "config/realtime.yaml sets 50 for the loop nodes (ros2_control's default), applied in realtime mode only: "
        "lockstep runs as fast as it can and would take the CPU; 45 for reference_node (the loop's input: a starved "
        "one lets the controller run out of samples) and 40 for recorder_node, below the loop's",
        low=0, high=99)
    lock_memory: bool = param(False, "mlockall: keep the process's memory resident (no page faults in the loop); "
                              "the loop nodes apply it in realtime mode only")
    cpu_affinity: str = param("", "CPUs the process's threads may run on, as taskset -c writes them ('1', '0,2', "
                              "'0-3'); '' = any", empty=True)

    def __post_init__(self) -> None:
        parse_cpus(self.cpu_affinity)  # its ParameterError names cpu_affinity

    @cached_property
    def scheduling(self) -> Scheduling:
        return Scheduling(self.thread_priority, self.lock_memory, parse_cpus(self.cpu_affinity))


@_config
class NoiseConfig:
    """Seeded Gaussian torque noise (core.disturbance.RandomTorqueNoise, which holds its draws:
    each plant gets its own, built from this)."""

    std: Floats = _per_joint((0.5, 0.5), "Standard deviation of the noise [N m]", low=0.0, high=1e3)
    sample_period: float = param(0.01, "Noise sample period; linear in between [s]", low=0.0, high=10.0,
                                 low_open=True)
    seed: int = param(0, "Seed of the noise generator", low=0, high=2**31 - 1)


def parse_held_joints(text: str) -> Dict[str, float]:
    """``'name=position, name=position'`` -> {name: position}; ValueError naming held_joints.
    One string, because a ROS array parameter cannot be empty (an empty YAML list leaves it
    unset), and no joints held is the common case."""
    held: Dict[str, float] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        name, sep, value = item.partition("=")
        try:
            position = float(value) if sep and name.strip() else math.nan
        except ValueError:
            position = math.nan
        if not math.isfinite(position) or name.strip() in held:
            raise ValueError(f"held_joints: {item!r} is not 'name=position' with a finite position and a name not "
                             f"given before (in {text!r})")
        held[name.strip()] = position
    return held


@_config
class RobotDescriptionParams:
    """The arm, as ROS describes a robot: its URDF (text or file), the joints held still, and
    gravity; none of them given, the paper's closed-form two-link arm.  The plant simulates
    this arm; the controller's model-based laws (pd, ct) take it as their model.  One group
    for both nodes: a scenario's ``/**`` section gives it to both."""

    robot_description: str = param(
        "", "The arm as URDF text, as ROS passes a robot's description (robot_description:=\"$(xacro arm.xacro)\"); "
        "'' = urdf_file, or the paper's closed-form two-link arm if that is '' too (plant_node: arm.*, "
        "controller_node: model.*)", empty=True)
    urdf_file: str = param(
        "", "The arm's URDF file: a path, or package://<package>/<path> (found in the share directories of the ROS "
        "install and of this Python's packages); '' = robot_description, or the two-link arm", empty=True)
    held_joints: str = param(
        "", "URDF arm: movable joints that do not move, each locked at a position, as 'name=position, ...' [rad or m] "
        "(a Panda's fingers: 'panda_finger_joint1=0.02, panda_finger_joint2=0.02'); '' = none", empty=True)
    gravity: Floats = param((0.0, 0.0, -9.81), "URDF arm: gravity in the URDF's base frame [m/s^2] (the two-link "
                            "arm moves in a horizontal plane: none)", length=3, low=-100.0, high=100.0)

    def __post_init__(self) -> None:
        if self.robot_description and self.urdf_file:
            raise ValueError("robot_description: give the URDF as text or as urdf_file, not both")
        if parse_held_joints(self.held_joints) and not self.urdf:  # its ValueError names held_joints
            raise ValueError("held_joints: only a URDF arm holds joints")

    @property
    def urdf(self) -> bool:
        """Whether the arm comes from a URDF (robot_description or urdf_file)."""
        return bool(self.robot_description or self.urdf_file)

    @property
    def held(self) -> Dict[str, float]:
        """held_joints as {name: position}."""
        return parse_held_joints(self.held_joints)


def check_arm_joints(robot: RobotDescriptionParams, joint_names: Names) -> None:
    """The two-link arm has two joints (a URDF's are checked against its file when it is read)."""
    if not robot.urdf and len(joint_names) != TWO_LINK_JOINTS:
        raise ValueError(f"joint_names: the two-link arm (no robot_description, no urdf_file) has {TWO_LINK_JOINTS} "
                         f"joints, got {len(joint_names)}")


@_config
class PlantConfig:
    """plant_node: the two-link arm [P1], integrated in lockstep with the controller or in real time."""

    NODE: ClassVar[str] = "plant_node"

    joint_names: Names = param(
        ("joint1", "joint2"), "Names of the arm's joints, in the order of every per-joint array: the two-link arm's "
        "two, or the URDF's movable joints that are not held, in the URDF's order", unique=True)
    robot: RobotDescriptionParams = group(RobotDescriptionParams, prefix="")
    mode: str = _mode("advance one step per received command (deterministic)")
    real_time_factor: float = param(1.0, "realtime mode: simulated seconds per wall second; 0 = as fast as possible",
                                    low=0.0, high=1000.0, read_only=False)
    wait_for_controller: bool = param(
        True, "Do not start the clock before a controller is connected and every known subscriber of the states and "
        "/clock is matched; in realtime, then start it with the first command")
    wait_for_node: str = _wait_for_node("/joint_states and /clock")
    command_timeout: float = param(
        1.0, "Wall time without a command after which the plant warns (lockstep: it waits) or applies "
        "on_command_timeout (realtime) [s]", low=0.0, high=3600.0, low_open=True)
    command_grace: float = param(
        0.5, "realtime: fraction of a step period the plant waits past its tick for the command answering its "
        "latest state before it steps with the previous command (a held command); 0 = never waits",
        low=0.0, high=0.9)
    on_command_timeout: str = param("zero", "realtime: the torque once commands stopped for command_timeout: zero "
                                    "(safe) or hold the last command", choices=("zero", "hold"))
    command_source: str = param(
        "any", "Whose commands the plant applies: any publisher's (the ros2_control convention), or first: only the "
        "publisher the graph showed alone when the loop started (again after it leaves), the others' refused, "
        "counted and named on /diagnostics; an accident guard, not security (doc/security.md)",
        choices=("any", "first"))
    arm: ArmParams = group(ArmParams, rules=ARM_RULES, whose="plant (the two-link arm: without a URDF)")
    initial_positions: Floats = _per_joint((0.5, 0.25), "Joint positions at t = 0 [rad] (THEORY §7: x0 = [0.5, 0, "
                                           "0.25, 0])", low=-100.0, high=100.0)
    initial_velocities: Floats = _per_joint((0.0, 0.0), "Joint velocities at t = 0 [rad/s]", low=-100.0, high=100.0)
    step_size: float = param(0.001, "Plant step: time advanced per step with the torque held [s]",
                             low=0.0, high=0.1, low_open=True)
    clock_publish_rate: float = param(
        100.0, "Rate of /clock on simulated time, at most one per step [Hz]. The loop runs on the states' stamps; "
        "/clock paces the sim-time nodes' timers and stamps, and every /clock message costs each sim-time node a "
        "callback. In lockstep keep 1/rate below the reference horizon (reference_node: horizon_points x "
        "sample_period, 20 ms by default), or the loop waits for the reference at every gap until the plant's "
        "0.5 s re-send moves the clock", low=1.0, high=100000.0)
    effort_limit: Floats = _per_joint(
        (0.0, 0.0), "What the actuators deliver: |u_j| <= limit_j, whatever is commanded; 0 = the URDF's <limit "
        "effort> (none for the two-link arm: the paper); with a URDF the smaller of the two; one value: the same for "
        "every joint [N m or N]", low=0.0, high=1e6, broadcast=True)
    substeps: int = param(10, "RK4 sub-steps per plant step (THEORY §7: 10)", low=1, high=1000)
    joint_limits: bool = param(
        True, "A URDF arm stops at its joints' limits, as a real arm's protective stop: past a position or velocity "
        "<limit> the arm is braked there (a position at the limit), the stop named on /diagnostics, and the run "
        "ends; false: it moves through them (none for the two-link arm: the paper's has none)")
    implementation: str = _implementation()
    threads: SchedulingParams = group(SchedulingParams, prefix="")
    torque: Optional[SinusoidalTorque] = group(
        SinusoidalTorque, prefix="disturbance.torque", enabled="Add d(t) = bias + amplitude sin(omega t + phase) "
        "(case b)", rules={
            "bias": rule("Constant part of d(t) [N m]", low=-1e4, high=1e4, per_joint=1, default=(2.0, 1.0)),
            "amplitude": rule("Amplitude of the sinusoid of d(t) [N m]", low=-1e4, high=1e4, per_joint=1,
                              default=(5.0, 2.5)),
            "omega": rule("Angular frequency of d(t) [rad/s]", low=0.0, high=1e4, default=2.0),
            "phase": rule("Phase of d(t) [rad]", low=-math.pi, high=math.pi)})
    friction: Optional[Friction] = group(
        Friction, prefix="disturbance.friction", enabled="Add viscous + Coulomb joint friction", rules={
            "viscous": rule("Viscous friction coefficients [N m s/rad]", low=0.0, high=1e3, per_joint=1,
                            default=(0.5, 0.5)),
            "coulomb": rule("Coulomb friction torques [N m]", low=0.0, high=1e3, per_joint=1,
                            default=(0.3, 0.3)),
            "smoothing": positive("Velocity scale of the tanh that smooths sign(q') [rad/s]", high=10.0)})
    noise: Optional[NoiseConfig] = group(NoiseConfig, prefix="disturbance.noise",
                                         enabled="Add seeded Gaussian torque noise")
    payload: Optional[PayloadChange] = group(
        PayloadChange, prefix="disturbance.payload", enabled="Pick up a payload at a given time (two-link arm: link "
        "2's mass and inertia change; URDF arm: a body is fixed at a frame)",
        rules={"time": rule("Time of the payload change [s]", low=0.0, high=1e6, default=10.0),
               "mass": positive("Two-link arm: mass of link 2 with its payload after the change; URDF arm: the "
                                "payload's mass [kg]", default=4.0),
               "inertia": positive("Two-link arm: inertia of link 2 with its payload after the change; URDF arm: the "
                                   "payload's inertia about each axis through its centre [kg m^2]", default=0.3),
               "frame": rule("URDF arm: the link (or frame) whose origin carries the payload; '' for the two-link arm",
                             empty=True)})

    interface: Optional[InterfaceParams] = group(
        InterfaceParams, prefix="interface", enabled="Put the arm behind a robot's interface (doc/theory.md §9; "
        "the profiles of config/interfaces/): what the controller sees is measured, its commands act late, "
        "rate-limited, lagged, on top of the robot's own compensation; off: the ideal interface (the paper's)",
        rules={
            "name": rule("The profile's name, for the reports", empty=True),
            "position_resolution": rule("[I1] encoder resolution: rad (or m) per count, 2 pi / 2^bits; 0 = exact",
                                        low=0.0, high=1.0),
            "position_noise": rule("[I1] standard deviation of the measured position [rad or m]", low=0.0,
                                   high=1.0),
            "velocity": rule("[I2] the velocity the robot reports: true, difference (backward difference of the "
                             "measured positions) or filtered (that, low-passed at velocity_cutoff)",
                             choices=VELOCITY_SOURCES),
            "velocity_noise": rule("[I2] standard deviation added to a true velocity [rad/s]", low=0.0, high=100.0),
            "velocity_cutoff": rule("[I3] cutoff of the robot's first-order low-pass on the velocity (filtered) "
                                    "[Hz]", low=0.0, high=1e5),
            "latency": rule("[I4] time from a state's sample to the action of the command answering it, any value "
                            "(1 ms: the controller's command acts one 1 kHz cycle late) [s]", low=0.0, high=1.0),
            "latency_jitter": rule("[I4] the latency varies uniformly by +- this, never below 0, a command never "
                                   "overtaking the one before [s]", low=0.0, high=1.0),
            "torque_rate_limit": rule("[I5] the robot accepts a command at most this rate away from the previous "
                                      "one (Franka: 1000); one value: every joint; 0 = none [N m/s]", low=0.0,
                                      high=1e9, per_joint=1, broadcast=True, default=(0.0,)),
            "actuator_lag": rule("[I6] time constant of the actuators' first-order lag; 0 = none [s]", low=0.0,
                                 high=1.0),
            "gravity_compensation": rule("[I7] the robot adds its own model's gravity torque to the command (UR, "
                                         "Franka); the controller's laws then leave gravity out (its "
                                         "interface.gravity_compensation: give both in /**)"),
            "friction_compensation": rule("[I7] the robot adds this share of the arm's friction model (UR: about "
                                          "0.8); 0 = none", low=0.0, high=2.0),
            "compensation_mass_scale": positive("[I7] the robot's model: the arm's masses and inertias times "
                                                "this (1 = exact); a payload is not in it", high=100.0),
            "command_loss": rule("[I8] probability that a cycle's command never arrives (seeded)", low=0.0,
                                 high=0.99),
            "watchdog_cycles": rule("[I8] the robot stops the arm after this many consecutive cycles without a "
                                    "command (Panda: 20); 0 = never", low=0, high=1000000),
            "watchdog_reason": rule("[I8] how the robot reports that stop"),
            "seed": rule("Seed of the interface's draws (noise, jitter, loss)", low=0, high=2**31 - 1)})

    def __post_init__(self) -> None:
        """The rules between the arm's description and the other parameters."""
        check_arm_joints(self.robot, self.joint_names)
        if self.payload is not None and bool(self.payload.frame) != self.robot.urdf:
            raise ValueError("disturbance.payload.frame: " + ("a URDF arm carries its payload at a frame: name one"
                             if self.robot.urdf else "the two-link arm carries its payload in link 2: leave it ''"))

    @cached_property
    def loop(self) -> PlantLoopConfig:
        return PlantLoopConfig(
            lockstep=self.mode == "lockstep", step_size=self.step_size, clock_publish_rate=self.clock_publish_rate,
            real_time_factor=self.real_time_factor, wait_for_controller=self.wait_for_controller,
            command_timeout=self.command_timeout, on_command_timeout=self.on_command_timeout,
            command_grace=self.command_grace)

    @property
    def scheduling(self) -> Scheduling:
        return self.threads.scheduling

    @property
    def x0(self) -> np.ndarray:
        """x(0) = [q1, q1', q2, q2', …] (THEORY §7: [0.5, 0, 0.25, 0])."""
        x0 = np.empty(2 * len(self.initial_positions))
        x0[0::2], x0[1::2] = self.initial_positions, self.initial_velocities
        return x0


@_config
class FuzzyConfig:
    """The same Gaussian memberships on every input (eq. 55)."""

    centers: Floats = param((-1.25, 0.0, 1.25), "Gaussian membership centres, every input (eq. 55)",
                            low=-1e3, high=1e3)
    width: float = param(0.5, "Gaussian membership standard deviation σ, every input (eq. 55)", low=0.0, high=1e3,
                         low_open=True)


@_config
class TripConfig:
    """The trip (protocol.controller): what stops the controller commanding the arm, on divergence or
    before a joint's limit."""

    max_error: float = param(0.0, "Divergence trip: when max_j |e_j| exceeds this the controller stops commanding "
                             "the arm (trip.action), keeps its parameters and waits for ~/reset_trip; 0 = off [rad]",
                             low=0.0, high=1e3, read_only=False)
    max_kappa: float = param(0.0, "Divergence trip on the filtered error ‖κ‖ [C2]; 0 = off [rad/s]", low=0.0,
                             high=1e6, read_only=False)
    position_margin: float = param(
        0.05, "Limit trip: when a joint comes within this of its URDF position limit the controller trips "
        "(trip.action), before the arm's own stop at the limit (the URDF's limits, whether or not "
        "plant_node.joint_limits stops the simulated arm); a joint whose range is no wider than twice this has no "
        "position check; 0 = off [rad or m]",
        low=0.0, high=10.0, read_only=False)
    velocity_margin: float = param(
        0.05, "Limit trip on speed: when a joint is faster than (1 - this) of its URDF velocity limit; 0 = off",
        low=0.0, high=0.99, read_only=False)
    action: str = param("zero", "What a tripped controller commands: zero torque or hold the last one",
                        choices=("zero", "hold"))


_AFC = AfcParams()

#: [C5]-[C14] and the §6 fixes; Λ and K0 are the controller's lambda_gains and k0_gains.
AFC_RULES = {
    "eps0": positive("ε0 of the regularised inverse, [C6] (fix 4; paper: 0.1)", high=10.0),
    "eta_f": rule("η_f, adaptation gain of θ_f, [C12]", low=0.0, high=1e3, read_only=False),
    "eta_g": rule("η_g, adaptation gain of θ_g, [C13]", low=0.0, high=1e3, read_only=False),
    "eta_delta": rule("η0, adaptation gain of δ, [C14]", low=0.0, high=1e3, read_only=False),
    "xi_f_bar": rule("ξ̄_f, bound of F's approximation error, [C9]", low=0.0, high=1e3, per_joint=1,
                     broadcast=True, default=(0.2,)),
    "xi_g_bar": rule("Ξ̄_g row-major (m×m), bound of G's approximation error, [C9]", low=0.0, high=1e3,
                     per_joint=2, broadcast=True, default=(0.2,)),
    "sigma0": positive("σ0 of Assumption 1, G ≥ σ0 I, [C10] (fix 5)", high=1e3),
    "delta0": rule("δ(0), [C14] (fix 2; paper: 0)", low=0.0, high=1e3),
    "delta_min": positive("Floor of δ: δ' = 0 at δ ≤ δ_min (fix 2)", high=1e3),
    "delta_floor": rule("Enforce the δ floor (fix 2; paper: no)"),
    "g0": rule("Ĝ(x, 0) = g0 I (fix 1; paper: 0)", low=0.0, high=1e3),
    "g_min": positive("Projection bound sym(Ĝ) ≥ g_min I (fix 3)", high=1e3),
    "projection": rule("Project Ĝ's rule consequents (fix 3; paper: no)"),
    "theta_f_max": rule("Bound on ‖θ_f‖ (projection onto the ball, fix 6); 0 = none (paper)", low=0.0, high=1e9),
    "theta_g_max": rule("Bound on ‖θ_g‖ (projection onto the ball, fix 6); 0 = none (paper)", low=0.0, high=1e9),
    "robust": rule("Add the robust term u_r, [C11] (case a: off, case b: on)"),
    "loop_delay": rule("[C15] the delay from a state's sample to its torque's action the robust term allows for: "
                       "the interface's latency + half a cycle (the held command) + the velocity's own delay (half a "
                       "cycle for encoder differences); the profiles of config/interfaces/ set it; 0 = none (the "
                       "paper's law) [s]", low=0.0, high=1.0),
    "delay_margin": rule("[C15] the robust term's gain times loop_delay is held at this fraction of the stability "
                         "limit pi/2 of a delayed first-order loop", low=0.0, high=1.0, low_open=True),
    "predict": rule("[C16] the robust term acts on kappa predicted by the learned model over loop_delay less half a "
                    "cycle, and [C15] then allows only for min(loop_delay, one cycle); the full rule base only (the "
                    "per-joint one, residual.*, allows for the whole loop_delay); false = none (the paper's law)"),
}


@_config
class ControllerConfig:
    """controller_node: one of the control laws of afc_ros.core.laws, at control_rate.

    ``afc`` holds Λ and K0 as well (given from lambda_gains and k0_gains): every law reads them there."""

    NODE: ClassVar[str] = "controller_node"

    joint_names: Names = param(("joint1", "joint2"), "Joint names (m of them), in the order of every per-joint "
                               "array", unique=True)
    mode: str = _mode("one update per received joint state")
    autostart: bool = param(
        True, "Configure and activate at start-up, so that ros2 run alone runs the loop; false: start unconfigured "
        "and wait for the lifecycle services (ros2 lifecycle set /controller_node configure, then activate), as a "
        "manager drives a ros2_control controller")
    controller_type: str = param("afc", "Control law: " + ", ".join(f"{law.name} ({law.title})"
                                                                    for law in LAWS.values()), choices=LAW_NAMES)
    control_rate: float = param(1000.0, "Control rate [Hz] (THEORY §7: 1 kHz, zero-order hold)", low=1.0,
                                high=10000.0)
    lambda_gains: Floats = _per_joint(_AFC.lam, "Λ of κ = e' + Λ e, [C2] (THEORY §7: 30) [1/s]; one value: every "
                                      "joint", low=0.0, high=1e4, low_open=True, broadcast=True)
    k0_gains: Floats = _per_joint(_AFC.k0, "K0 of the error dynamics κ' = −K0 κ, [C5] (THEORY §7: 5) [1/s] (afc's "
                                  "per-joint rule base: per unit of each joint's design inertia, R2); one value: every "
                                  "joint", low=0.0, high=1e4, low_open=True, broadcast=True)
    trip: TripConfig = group(TripConfig)
    implementation: str = _implementation()
    state_publish_rate: float = param(
        1000.0, "Rate of ~/state (the law's internals), on the states' time; at or above control_rate every update, "
        "0 = never.  Every update by default: the analysis plots per-tick internals [Hz]", low=0.0, high=10000.0)
    wait_for_node: str = _wait_for_node("the commands and ~/state")
    threads: SchedulingParams = group(SchedulingParams, prefix="")
    state_timeout: float = param(
        0.1, "realtime: wall time without a new joint state after which the controller commands zero torque once "
        "(the plant holds it) and updates nothing until states return; 0 = never [s]", low=0.0, high=3600.0)
    effort_limit: Floats = _per_joint(
        (0.0, 0.0), "Saturation of the commanded torque, |u_j| <= limit_j; while clamped the adaptive law does not "
        "adapt (no wind-up); 0 = the URDF's <limit effort> (none for the two-link arm: the paper); with a URDF the "
        "smaller of the two; one value: the same for every joint [N m or N]", low=0.0, high=1e6, broadcast=True)
    afc: AfcParams = group(AfcParams, rules=AFC_RULES, given={"lam": "lambda_gains", "k0": "k0_gains"})
    fuzzy: FuzzyConfig = group(FuzzyConfig)
    model: ArmParams = group(ArmParams, rules=ARM_RULES, whose="controller's model (ct, pd; the two-link arm: "
                             "without a URDF)")
    robot: RobotDescriptionParams = group(RobotDescriptionParams, prefix="")
    residual: Optional[ResidualParams] = group(
        ResidualParams, prefix="residual", enabled="afc: the rule base linear in the joints (doc/theory.md §8): the "
        "URDF's nominal model, one fuzzy system per joint on its own (q_i, q_i') learning the torque the model misses, "
        "and a robust term per joint; off: the paper's full grid over the whole state (3^(2m) rules, m <= 3)", rules={
            "eta": rule("[R5] rate of the per-joint consequents θ_i, per unit of the joint's nominal inertia [1/s^2]",
                        low=0.0, high=1e6),
            "eta_rho": rule("[R6] rate of the robust gains ρ_i, per unit of nominal inertia [1/s]", low=0.0, high=1e4),
            "rho0": rule("ρ_i(0) per unit of nominal inertia [rad/s^2]", low=0.0, high=1e4),
            "boundary": positive("φ, the velocity scale of the robust term's tanh(κ_i / φ) [R4] [rad/s]", high=100.0),
            "position_center": rule("c_i: the position the joint's memberships are centred on (where position_span "
                                    "> 0) [rad or m]", low=-100.0, high=100.0, per_joint=1),
            "position_span": rule("s_i: position memberships span c_i ± s_i (fuzzy.centers on the normalised "
                                  "(q_i − c_i) / s_i); 0 = half the URDF's position range, centred on its middle "
                                  "(a continuous joint: ±π about 0) [rad or m]; one value: every joint", low=0.0,
                                  high=100.0, per_joint=1, broadcast=True),
            "velocity_span": rule("v_i: velocity memberships on q_i' / v_i; 0 = the URDF's velocity limit [rad/s]; "
                                  "one value: every joint", low=0.0, high=1e3, per_joint=1, broadcast=True),
            "payload_rating": rule("[R9] the load the arm is rated for (its datasheet's payload) [kg]: each joint's "
                                   "design inertia, which the gain K, eta, eta_rho and rho0 are per unit of, is M0_ii "
                                   "at the home pose with this mass at payload_frame, so that one set of values "
                                   "carries over to arms whose load dominates a light joint; 0 = the arm's own",
                                   low=0.0, high=1e4),
            "payload_frame": rule("[R9] the frame the rated load sits at; '' = the arm's tip (the last link the "
                                  "last joint carries)", empty=True)})
    gravity_compensation: bool = param(
        False, "The robot compensates gravity itself (a UR's or a Franka's torque interface; plant_node's "
        "interface.gravity_compensation: give both in /**): the model-based laws (pd, ct, afc's nominal model) "
        "leave gravity out of their torque", name="interface.gravity_compensation")
    torque_rate_limit: Floats = param(
        (0.0,), "The robot's torque-rate limit (a Franka's 1000; plant_node's interface.torque_rate_limit: give both "
        "in /**): afc commands within it from its previous command and does not adapt on a change it could not make "
        "(no wind-up, as at the effort limit); pd and ct need no copy (the robot's clamp is theirs); one value: every "
        "joint; 0 = none [N m/s]", low=0.0, high=1e9, name="interface.torque_rate_limit", per_joint=1, broadcast=True)
    model_mass_scale: float = param(
        1.0, "A declared model error of ct and pd: their model's link masses and inertias times this (1 = the exact "
        "arm, 0.8 = a model 20 % light); a payload the plant picks up is never in the model", low=0.0, high=100.0,
        low_open=True)

    def __post_init__(self) -> None:
        if self.residual is not None and not self.robot.urdf:
            raise ValueError("residual.enabled: the per-joint rule base learns around the URDF's model: give "
                             "robot_description or urdf_file")

    @cached_property
    def loop(self) -> ControllerLoopConfig:
        return ControllerLoopConfig(
            lockstep=self.mode == "lockstep", control_rate=self.control_rate, lambda_gains=self.afc.lam,
            trip_max_error=self.trip.max_error, trip_max_kappa=self.trip.max_kappa, trip_action=self.trip.action,
            trip_position_margin=self.trip.position_margin, trip_velocity_margin=self.trip.velocity_margin,
            state_timeout=self.state_timeout, state_publish_rate=self.state_publish_rate)

    @property
    def scheduling(self) -> Scheduling:
        return self.threads.scheduling

    @property
    def control_period(self) -> float:
        return 1.0 / self.control_rate


@_config
class ReferenceConfig:
    """reference_node: the sinusoids of the paper's scenarios, published ahead of time."""

    NODE: ClassVar[str] = "reference_node"

    joint_names: Names = param(("joint1", "joint2"), "Joint names (m of them), in the order of every per-joint "
                               "array", unique=True)
    shape: SinusoidReference = group(SinusoidReference, prefix="", rules={
        "amplitude": rule("A of q_d = A sin(omega t + phase) + offset [rad]", low=-100.0, high=100.0, read_only=False,
                          per_joint=1, default=(1.0, 1.0)),
        "omega": rule("Angular frequency of the reference [rad/s]", low=0.0, high=1e3, read_only=False, per_joint=1,
                      default=(1.0, 1.0)),
        "phase": rule("Phase of the reference [rad]", low=-math.pi, high=math.pi, read_only=False, per_joint=1,
                      default=(0.0, 0.0)),
        "offset": rule("Offset of the reference [rad]", low=-100.0, high=100.0, read_only=False, per_joint=1,
                       default=(0.0, 0.0))})
    publish_rate: float = param(100.0, "Rate of /reference messages, on the node's clock [Hz]", low=0.1,
                                high=10000.0)
    horizon_points: int = param(20, "How far ahead of now /reference reaches, in points", low=2, high=100000)
    sample_period: float = param(0.001, "Time between points: the control period, so lockstep samples are exact [s]",
                                 low=0.0, high=10.0, low_open=True)
    wait_for_node: str = _wait_for_node("/reference")
    threads: SchedulingParams = group(SchedulingParams, prefix="")

    def __post_init__(self) -> None:
        """The horizon covers two publish periods, or the controller runs out of samples between two messages."""
        if self.horizon_s < 2.0 / self.publish_rate:
            raise ValueError(f"horizon_points * sample_period ({self.horizon_s:g} s) must cover at least two publish "
                             f"periods ({2.0 / self.publish_rate:g} s), or the controller starves")

    @property
    def horizon_s(self) -> float:
        return self.horizon_points * self.sample_period

    @property
    def scheduling(self) -> Scheduling:
        return self.threads.scheduling


#: What the recorder records unless told otherwise (names relative: -r __ns:=/arm1 moves them).
RECORDED_TOPICS = ("joint_states", "reference", "effort_controller/commands", "controller_node/state",
                   "plant_node/ground_truth", "/clock", "/diagnostics", "robot_description")
COMPRESSIONS = ("zstd", "lz4", "none")


@_config
class RecorderConfig:
    """recorder_node: topics to MCAP, nothing lost silently."""

    NODE: ClassVar[str] = "recorder_node"

    output: str = param("rosbag2_{stamp}", "Bag directory to create; {stamp} becomes the start time "
                        "(YYYY_MM_DD-HH_MM_SS), as rosbag2 names it")
    topics: Names = param(RECORDED_TOPICS, "Topics to record; known ones are subscribed at once, others when first "
                          "discovered", unique=True)
    compression: str = param("zstd", "Compression of each MCAP chunk", choices=COMPRESSIONS,
                             name="storage.compression")
    chunk_size: int = param(768 * 1024, "MCAP chunk size before compression [bytes]", low=4096, high=2**30,
                            name="storage.chunk_size")
    flush_interval: float = param(1.0, "Close the open chunk after this many wall seconds, bounding what a SIGKILL "
                                  "can lose; 0 = never [s]", low=0.0, high=3600.0)
    threads: SchedulingParams = group(SchedulingParams, prefix="")

    @property
    def scheduling(self) -> Scheduling:
        return self.threads.scheduling


@_config
class ReplayConfig:
    """replay_node: a bag played back on its topics, as ros2 bag play."""

    NODE: ClassVar[str] = "replay_node"

    rate: float = param(1.0, "Playback speed: recorded seconds per wall second", low=0.01, high=1000.0)
    start_offset: float = param(0.0, "Skip this much of the bag's beginning [s]", low=0.0, high=1e9)
    topics: Names = param(("*",), "Topics to play: names or fnmatch patterns of the recorded names")
    loop: bool = param(False, "Start over at the end (time jumps back; /clock too)")
    clock: bool = param(False, "Publish /clock from the recorded times, as ros2 bag play --clock (recorded /clock "
                        "is then not played)")
    clock_rate: float = param(100.0, "Rate of the published /clock [Hz, wall]", low=1.0, high=10000.0)
    delay: float = param(0.0, "Wall seconds to wait before playing, for subscribers to connect [s]", low=0.0,
                         high=3600.0)
    wait_for_subscribers: int = param(0, "Before playing, wait (at most 30 s, then play anyway with a warning) "
                                      "until every played topic has this many matched subscribers", low=0,
                                      high=1000)


#: The configuration of each node of a scenario file, by node name.
LOOP_CONFIGS: Dict[str, type] = {c.NODE: c for c in (PlantConfig, ControllerConfig, ReferenceConfig)}
#: The bag tools' nodes: not part of a scenario file, declared and documented the same way.
TOOL_CONFIGS: Dict[str, type] = {c.NODE: c for c in (RecorderConfig, ReplayConfig)}
CONFIGS: Dict[str, type] = {**LOOP_CONFIGS, **TOOL_CONFIGS}

#: Every node's parameters, by node name.
ALL_NODES: Mapping[str, Tuple[ParamSpec, ...]] = {node: specs(cls) for node, cls in CONFIGS.items()}
SCHEMAS = {node: ALL_NODES[node] for node in LOOP_CONFIGS}
TOOLS = {node: ALL_NODES[node] for node in TOOL_CONFIGS}

#: Parameters every rclpy node declares itself; accepted in a file, never declared by us.
ROS_BUILTIN = {"use_sim_time": ParamSpec("use_sim_time", BOOL, False, "Use /clock as the time source")}
