"""The core objects a configuration describes, for the offline simulation and the nodes alike."""

from __future__ import annotations

from typing import Optional

from ..core.arm import TwoLinkArm
from ..core.disturbance import RandomTorqueNoise, SumOfDisturbances
from ..core.fuzzy import FuzzyBasis
from ..core.plant import Plant
from ..core.tracking import Controller
from ..laws import LAW_NAMES, LAWS, PLANT
from .schema import ControllerConfig, PlantConfig
from .spec import ParameterError


def build_plant(c: PlantConfig) -> Plant:
    """The plant of [P1] with the disturbances the configuration enables (in the compiled
    kernel's order: torque, friction, noise)."""
    parts = [d for d in (c.torque, c.friction) if d is not None]
    if c.noise is not None:
        parts.append(RandomTorqueNoise(c.noise.std, c.noise.sample_period, c.noise.seed))
    disturbance = parts[0] if len(parts) == 1 else (SumOfDisturbances(tuple(parts)) if parts else None)
    return PLANT.cls(c.implementation)(c.arm, c.step_size, c.substeps, disturbance, c.payload, c.effort_limit)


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
