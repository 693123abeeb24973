"""The control laws and the two numerics, registered once.

The parameter declarations (``controller_type`` and ``implementation`` choices,
configuration/schema.py), the builders (configuration/build.py) and the command-line tools
(``--controller`` of afc_ros.sim and afc_ros.run) read this table, so a law is added in one
place.  Each law has its readable numpy class (core) and its numba twin (core.compiled; a
model-based law has one for the two-link arm's closed form and one for a URDF arm's tree),
which must agree to ~1e-12 (test/unit/test_compiled.py), and the internals it reports
(core.internals).

No rclpy and no numba at import: core.compiled, which loads the kernels, is imported only
when a compiled class is asked for, and a missing numba is then a configuration error
naming the parameter.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from . import internals
from .baselines import ComputedTorqueController, PdController
from .controller import AdaptiveFuzzyController
from .plant import Plant
from .residual import ResidualFuzzyController

IMPLEMENTATIONS: Tuple[str, ...] = ("compiled", "reference")


@dataclass(frozen=True)
class Numerics:
    """One component in both implementations: the reference class, and how to find its
    compiled twin in core.compiled."""

    reference: type
    compiled: Callable[[ModuleType], type]

    def cls(self, implementation: str) -> type:
        return self.compiled(compiled_module()) if implementation == "compiled" else self.reference


@dataclass(frozen=True)
class Structure:
    """Another structure of a law (afc's per-joint rule base): its numerics and internals."""

    numerics: Numerics
    internals: Tuple[str, ...]


@dataclass(frozen=True)
class Law:
    name: str  # the controller_type value
    title: str  # for parameter descriptions and help texts
    numerics: Numerics
    model_based: bool  # uses a model of the arm (the URDF, or the two-link arm of model.*)
    internals: Tuple[str, ...]  # what update() reports beside the torque (core.internals)
    per_joint: Optional[Structure] = None  # afc with residual.enabled: the rule base linear in m
    tree: Optional[Numerics] = None  # a model-based law on a URDF arm: the compiled twin runs the model's tree


LAWS: Dict[str, Law] = {law.name: law for law in (
    Law("afc", "robust adaptive fuzzy",
        Numerics(AdaptiveFuzzyController, lambda m: m.CompiledAdaptiveFuzzyController), model_based=False,
        internals=internals.AFC, per_joint=Structure(
            Numerics(ResidualFuzzyController, lambda m: m.CompiledResidualFuzzyController), internals.RESIDUAL)),
    Law("pd", "PD + gravity, gains matched on the model at its home pose",
        Numerics(PdController, lambda m: m.CompiledPdController),
        model_based=True, internals=internals.BASELINE,
        tree=Numerics(PdController, lambda m: m.CompiledTreePdController)),
    Law("ct", "computed torque", Numerics(ComputedTorqueController, lambda m: m.CompiledComputedTorqueController),
        model_based=True, internals=internals.BASELINE,
        tree=Numerics(ComputedTorqueController, lambda m: m.CompiledTreeComputedTorqueController)),
)}
LAW_NAMES: Tuple[str, ...] = tuple(LAWS)

PLANT = Numerics(Plant, lambda m: m.CompiledPlant)
URDF_PLANT = Numerics(Plant, lambda m: m.CompiledUrdfPlant)  # a URDF arm's: the reference is Pinocchio's


def compiled_module() -> ModuleType:
    """core.compiled, imported on first use (it imports numba and prepares the kernels)."""
    try:
        from . import compiled
    except ImportError as exc:
        from ..errors import ParameterError
        raise ParameterError(f"implementation: compiled: {exc}") from None
    return compiled


def controllers_to_run(requested: Optional[Sequence[str]], default: str) -> List[str]:
    """--controller values ('all' = every law), or the scenario's controller_type."""
    if not requested:
        return [default]
    return list(LAW_NAMES) if "all" in requested else list(dict.fromkeys(requested))
