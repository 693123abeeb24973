"""Typed configuration: each node's validated parameters as one frozen object.

``afc_ros.params`` declares every parameter and checks each value on its own; here the
checked values (a flat ``{dotted_name: value}`` mapping, from a scenario file or from ROS)
become one frozen object per node, built once, nesting the core's parameter dataclasses
(ArmParams, AfcParams, SinusoidReference, the disturbances) and the loop protocols' configs.
This module is the only reader of parameter names: the nodes, the offline tools and the
builders in afc_ros.scenario read attributes.  The rules that span several parameters live
here too, so they hold offline, at a node's start and for every runtime change alike.

No rclpy import: the offline tools and the unit tests run without ROS.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Mapping, Optional, Tuple

import numpy as np

from .core.arm import ArmParams
from .core.controller import AfcParams
from .core.disturbance import Friction, SinusoidalTorque
from .core.plant import PayloadChange
from .core.reference import SinusoidReference
from .loop.controller import ControllerLoopConfig
from .loop.plant import PlantLoopConfig
from .params import ParameterError
from .scheduling import Scheduling, parse_cpus

Values = Mapping[str, Any]  # validated parameter values by dotted name (afc_ros.params.validate)


def _arm(p: Values, prefix: str) -> ArmParams:
    """[P2] from ``<prefix>.m1`` … ``<prefix>.de`` (``arm``: the plant's truth; ``model``: the CT/PD model)."""
    return ArmParams(**{f.name: p[f"{prefix}.{f.name}"] for f in fields(ArmParams)})


def _scheduling(p: Values, node: str) -> Scheduling:
    """thread_priority, lock_memory, cpu_affinity (afc_ros.scheduling)."""
    return Scheduling(p["thread_priority"], p["lock_memory"], parse_cpus(p["cpu_affinity"], f"{node}.cpu_affinity"))


@dataclass(frozen=True)
class NoiseConfig:
    """Seeded Gaussian torque noise (core.disturbance.RandomTorqueNoise, which holds its draws:
    each plant gets its own, built from this)."""

    std: Tuple[float, ...]
    sample_period: float
    seed: int


@dataclass(frozen=True)
class PlantConfig:
    """plant_node (afc_ros.params: PLANT)."""

    joint_names: Tuple[str, ...]
    mode: str
    arm: ArmParams
    initial_positions: Tuple[float, ...]
    initial_velocities: Tuple[float, ...]
    step_size: float
    substeps: int
    effort_limit: Tuple[float, ...]
    implementation: str
    torque: Optional[SinusoidalTorque]  # None: disabled
    friction: Optional[Friction]
    noise: Optional[NoiseConfig]
    payload: Optional[PayloadChange]
    loop: PlantLoopConfig
    wait_for_node: str
    scheduling: Scheduling

    @classmethod
    def from_params(cls, p: Values) -> "PlantConfig":
        d = "disturbance."
        return cls(
            joint_names=tuple(p["joint_names"]), mode=p["mode"], arm=_arm(p, "arm"),
            initial_positions=tuple(p["initial_positions"]), initial_velocities=tuple(p["initial_velocities"]),
            step_size=p["step_size"], substeps=p["substeps"], effort_limit=tuple(p["effort_limit"]),
            implementation=p["implementation"],
            torque=SinusoidalTorque(p[d + "torque.bias"], p[d + "torque.amplitude"], p[d + "torque.omega"],
                                    p[d + "torque.phase"]) if p[d + "torque.enabled"] else None,
            friction=Friction(p[d + "friction.viscous"], p[d + "friction.coulomb"],
                              p[d + "friction.smoothing"]) if p[d + "friction.enabled"] else None,
            noise=NoiseConfig(tuple(p[d + "noise.std"]), p[d + "noise.sample_period"],
                              p[d + "noise.seed"]) if p[d + "noise.enabled"] else None,
            payload=PayloadChange(p[d + "payload.time"], p[d + "payload.mass"],
                                  p[d + "payload.inertia"]) if p[d + "payload.enabled"] else None,
            loop=PlantLoopConfig(
                lockstep=p["mode"] == "lockstep", step_size=p["step_size"],
                clock_publish_rate=p["clock_publish_rate"], real_time_factor=p["real_time_factor"],
                wait_for_controller=p["wait_for_controller"], command_timeout=p["command_timeout"],
                on_command_timeout=p["on_command_timeout"], command_grace=p["command_grace"]),
            wait_for_node=p["wait_for_node"], scheduling=_scheduling(p, "plant_node"),
        )

    @property
    def x0(self) -> np.ndarray:
        """x(0) = [q1, q1', q2, q2', …] (THEORY §7: [0.5, 0, 0.25, 0])."""
        x0 = np.empty(2 * len(self.initial_positions))
        x0[0::2], x0[1::2] = self.initial_positions, self.initial_velocities
        return x0


@dataclass(frozen=True)
class FuzzyConfig:
    """The same Gaussian memberships on every input (eq. 55)."""

    centers: Tuple[float, ...]
    width: float


@dataclass(frozen=True)
class ControllerConfig:
    """controller_node (afc_ros.params: CONTROLLER).  ``afc`` holds Λ and K0 as well: every law
    reads them from there."""

    joint_names: Tuple[str, ...]
    mode: str
    controller_type: str
    control_rate: float
    implementation: str
    effort_limit: Tuple[float, ...]
    afc: AfcParams
    fuzzy: FuzzyConfig
    model: ArmParams  # ct and pd
    loop: ControllerLoopConfig
    wait_for_node: str
    autostart: bool  # configure and activate at start-up (lifecycle)
    scheduling: Scheduling

    @classmethod
    def from_params(cls, p: Values) -> "ControllerConfig":
        """Raises ParameterError for a rule between afc.* parameters (e.g. delta0 < delta_min)."""
        names = {f.name for f in fields(AfcParams)} - {"lam", "k0"}
        try:
            afc = AfcParams(lam=p["lambda_gains"], k0=p["k0_gains"], **{n: p[f"afc.{n}"] for n in names})
        except ValueError as exc:
            raise ParameterError(f"controller_node: afc.{exc}") from None
        return cls(
            joint_names=tuple(p["joint_names"]), mode=p["mode"], controller_type=p["controller_type"],
            control_rate=p["control_rate"], implementation=p["implementation"],
            effort_limit=tuple(p["effort_limit"]), afc=afc,
            fuzzy=FuzzyConfig(tuple(p["fuzzy.centers"]), p["fuzzy.width"]), model=_arm(p, "model"),
            loop=ControllerLoopConfig(
                lockstep=p["mode"] == "lockstep", control_rate=p["control_rate"], lambda_gains=afc.lam,
                trip_max_error=p["trip.max_error"], trip_max_kappa=p["trip.max_kappa"],
                trip_action=p["trip.action"], state_timeout=p["state_timeout"],
                state_publish_rate=p["state_publish_rate"]),
            wait_for_node=p["wait_for_node"], autostart=p["autostart"],
            scheduling=_scheduling(p, "controller_node"),
        )

    @property
    def control_period(self) -> float:
        return 1.0 / self.control_rate


@dataclass(frozen=True)
class ReferenceConfig:
    """reference_node (afc_ros.params: REFERENCE)."""

    joint_names: Tuple[str, ...]
    shape: SinusoidReference
    publish_rate: float
    horizon_points: int
    sample_period: float
    wait_for_node: str

    @classmethod
    def from_params(cls, p: Values) -> "ReferenceConfig":
        """Raises ParameterError when the horizon is shorter than two publish periods: the
        controller would run out of samples between two messages."""
        span = p["horizon_points"] * p["sample_period"]
        if span < 2.0 / p["publish_rate"]:
            raise ParameterError(f"reference_node: horizon_points * sample_period ({span:g} s) must cover at least "
                                 f"two publish periods ({2.0 / p['publish_rate']:g} s), or the controller starves")
        return cls(joint_names=tuple(p["joint_names"]),
                   shape=SinusoidReference(p["amplitude"], p["omega"], p["phase"], p["offset"]),
                   publish_rate=p["publish_rate"], horizon_points=p["horizon_points"],
                   sample_period=p["sample_period"], wait_for_node=p["wait_for_node"])

    @property
    def horizon_s(self) -> float:
        return self.horizon_points * self.sample_period


@dataclass(frozen=True)
class RecorderConfig:
    """recorder_node (afc_ros.params: RECORDER)."""

    output: str
    topics: Tuple[str, ...]
    compression: str
    chunk_size: int
    flush_interval: float
    scheduling: Scheduling

    @classmethod
    def from_params(cls, p: Values) -> "RecorderConfig":
        return cls(p["output"], tuple(p["topics"]), p["storage.compression"], p["storage.chunk_size"],
                   p["flush_interval"], _scheduling(p, "recorder_node"))


@dataclass(frozen=True)
class ReplayConfig:
    """replay_node (afc_ros.params: REPLAY)."""

    rate: float
    start_offset: float
    topics: Tuple[str, ...]
    loop: bool
    clock: bool
    clock_rate: float
    delay: float
    wait_for_subscribers: int

    @classmethod
    def from_params(cls, p: Values) -> "ReplayConfig":
        return cls(p["rate"], p["start_offset"], tuple(p["topics"]), p["loop"], p["clock"], p["clock_rate"],
                   p["delay"], p["wait_for_subscribers"])


#: The config type of each node, by node name.
CONFIGS = {"plant_node": PlantConfig, "controller_node": ControllerConfig, "reference_node": ReferenceConfig,
           "recorder_node": RecorderConfig, "replay_node": ReplayConfig}
