"""The compiled implementation: the reference classes with their per-tick work done by the
numba kernels of afc_ros.core.kernels.

Each class is a subclass of its reference (same constructor, same parameters and learned
state, same save/load), overriding only the per-tick method, so everything else is shared
and the two can be compared tick by tick (test/unit/test_compiled.py).  ``update(..., record=
False)`` leaves out the analysis-only internals (norms, σ_min): a node computes them only
for the ticks whose internals it publishes.
"""

from __future__ import annotations

import math
import time
from typing import Optional, Sequence

import numpy as np

from . import internals, kernels, tree
from .arm import TwoLinkArm
from .baselines import ComputedTorqueController, PdController
from .controller import AdaptiveFuzzyController, AfcParams, prediction_horizon, robust_delay
from .disturbance import Friction, RandomTorqueNoise, SinusoidalTorque, SumOfDisturbances
from .fuzzy import FuzzyBasis
from .interface import VELOCITY_SOURCES, RobotInterface
from .kernels import (afc as afc_kernel, arm as arm_kernel, baselines as baseline_kernels, loop as loop_kernel,
                      residual as residual_kernel, urdf_loop as urdf_loop_kernel, urdf_plant as urdf_kernel)
from .plant import Plant, not_finite
from .reference import ReferenceSample, SinusoidReference
from .residual import ResidualFuzzyController, ResidualParams
from .safety import rate_steps
from .simulate import EFFORT_BOUND, ERROR_BOUND, SimResult, check_lockstep_periods, divergence
from .timing import ns_to_seconds
from .tracking import ControlOutput
from .tree import KinematicTree
from .urdf import UrdfArm


def ready() -> kernels.Readiness:
    """The kernels compiled or loaded from numba's cache, once per process (kernels.ready)."""
    return kernels.ready(_warm_up)


def _warm_up() -> None:
    """One call of every kernel with the argument types the loop uses, its arguments built by
    this module's own layout functions from small real design objects."""
    m = 2
    basis = FuzzyBasis.uniform(2 * m, [-1.25, 0.0, 1.25], 0.5)
    design = afc_design(AfcParams(), basis, 1e-3, np.zeros(m), internals=True, rate=np.zeros(m))
    work = np.zeros(1 + afc_kernel.out_size(m) + basis.n_rules)
    work[0] = 0.01
    afc_kernel.afc_update(np.zeros(5 * m), design, np.zeros((m + m * m, basis.n_rules)), work)
    out, k2, lim = np.zeros(5), np.eye(2), np.zeros(2)
    baseline_kernels.pd_update(np.zeros(10), k2, k2, lim, lim, out)
    baseline_kernels.ct_update(np.zeros(10), np.ones(4), lim, lim, lim, out)
    n_sets = 3
    r_design = np.ones(residual_kernel.N_SCALARS + residual_kernel.N_BLOCKS * m + 4 * n_sets)
    small = tree.tiny()
    residual_kernel.residual_update(np.zeros(5 * m), small.parent, small.kind, small.frames, small.axes,
                                    small.inertia, small.gravity, small.work, r_design,
                                    np.zeros((m, n_sets * n_sets + 1)), np.zeros(residual_kernel.out_size(m)))
    tree.warm_up()
    model = model_arrays(small)
    scratch, out_m = np.zeros((4, m)), np.zeros(2 * m + 1)
    baseline_kernels.pd_tree_update(np.zeros(5 * m), k2, k2, lim, lim, model, scratch, out_m)
    baseline_kernels.ct_tree_update(np.zeros(5 * m), lim, lim, lim, model, scratch, out_m)
    two = np.zeros(2)
    urdf_kernel.urdf_plant_period(0.0, np.zeros(4), two, np.array([1e-3, 1.0, math.inf, 0, 0, 0, 0, 1.0]),
                                  np.zeros((urdf_kernel.J_SIZE, 2)), small.parent, small.kind, small.frames,
                                  small.axes, small.inertia, small.inertia, small.gravity, np.ones((1, 2, 2)),
                                  np.ones(1), False, np.zeros((2, 2)), small.work, small.composite, small.square,
                                  np.zeros((urdf_kernel.N_VECTORS, 2)), np.zeros(4))
    plant = (np.array([1e-3, 1.0, math.inf, 0, 0, 0, 0, 1.0]), np.zeros((urdf_kernel.J_SIZE, 2)), small.parent,
             small.kind, small.frames, small.axes, small.inertia, small.inertia, small.gravity, np.ones((1, 2, 2)),
             np.ones(1), np.zeros((2, 2)), small.work, small.composite, small.square,
             np.zeros((urdf_kernel.N_VECTORS, 2)))
    tree_laws = {loop_kernel.LAW_AFC: (r_design, np.zeros((m, n_sets * n_sets + 1)),
                                       np.zeros(residual_kernel.out_size(m))),
                 loop_kernel.LAW_PD: (np.zeros(2 * m), np.zeros((2 * m, m)), out_m),
                 loop_kernel.LAW_CT: (np.zeros(3 * m), np.zeros((1, 1)), out_m)}
    for law, (law_design, theta, law_out) in tree_laws.items():
        for on in (0.0, 1.0):  # the ideal interface and a robot's: both branches compile
            icfg = np.zeros(loop_kernel.i_size(m))
            icfg[loop_kernel.I_ON] = on
            urdf_loop_kernel.urdf_closed_loop(
                law, model, law_design, theta, law_out, scratch, np.zeros(4 * m), plant, False, lim, np.zeros(2 * m),
                1_000_000, np.ones(2), np.full((3, m), math.inf), True, icfg, np.zeros((2, loop_kernel.n_draws(m))),
                np.zeros((4, 1 + m)), model, on != 0.0, np.zeros((2, urdf_loop_kernel.log_size(m))),
                np.zeros(2 * m))
    cfg = plant_config(Plant(TwoLinkArm(), 1e-3, 1))
    arm_kernel.plant_period(0.0, np.zeros(4), 0.0, 0.0, cfg, np.zeros((2, 2)), np.zeros(4))
    arrays = {loop_kernel.LAW_AFC: (design, np.zeros((m + m * m, basis.n_rules)), work),
              loop_kernel.LAW_PD: (np.zeros(4), np.zeros((4, 2)), np.zeros(1)),
              loop_kernel.LAW_CT: (np.ones(10), np.zeros((1, 1)), np.zeros(1))}
    for law, (law_design, theta, law_work) in arrays.items():
        icfg, draws, pending = np.zeros(loop_kernel.i_size(m)), np.zeros((2, loop_kernel.n_draws(m))), \
            np.zeros((4, 1 + m))
        loop_kernel.closed_loop(law, law_design, theta, law_work, np.zeros(4 * m), cfg, np.zeros((2, 2)),
                                np.zeros(4), 1_000_000, np.ones(2), icfg, draws, pending,
                                np.zeros((2, loop_kernel.N_LOG)))
        icfg[loop_kernel.I_ON] = 1.0  # and behind an interface: its branches compile too
        loop_kernel.closed_loop(law, law_design, theta, law_work, np.zeros(4 * m), cfg, np.zeros((2, 2)),
                                np.zeros(4), 1_000_000, np.ones(2), icfg, draws, pending,
                                np.zeros((2, loop_kernel.N_LOG)))


def _limits(effort_limit: Optional[Sequence[float]], m: int) -> np.ndarray:
    return np.zeros(m) if effort_limit is None else np.array(effort_limit, dtype=np.float64)


def _pack(inp: np.ndarray, x: Sequence[float], ref: ReferenceSample) -> None:
    """inp = [x, q_d, q_d', q_d''] (the kernels' input layout); x a node's tuple or a plant's array."""
    if isinstance(x, np.ndarray):
        n = x.size
        inp[:n] = x
        inp[n:] = ref.q + ref.dq + ref.ddq
    else:
        inp[:] = (*x, *ref.q, *ref.dq, *ref.ddq)


def afc_design(params: AfcParams, basis: FuzzyBasis, dt: float, limit: np.ndarray, internals: bool,
               rate: np.ndarray) -> np.ndarray:
    """The afc kernel's ``design`` array (layout in afc_ros.core.kernels.afc)."""
    k = afc_kernel
    scalars = np.zeros(k.N_SCALARS)
    scalars[[k.C_EPS0, k.C_ETA_F, k.C_ETA_G, k.C_ETA_DELTA, k.C_SIGMA0, k.C_DELTA_MIN, k.C_DELTA_FLOOR, k.C_G_MIN,
             k.C_PROJECTION, k.C_THETA_F_MAX, k.C_THETA_G_MAX, k.C_ROBUST, k.C_DT, k.C_INTERNALS, k.C_LOOP_DELAY,
             k.C_DELAY_MARGIN, k.C_HORIZON]] = (
        params.eps0, params.eta_f, params.eta_g, params.eta_delta, params.sigma0, params.delta_min,
        params.delta_floor, params.g_min, params.projection, params.theta_f_max, params.theta_g_max, params.robust,
        dt, internals, robust_delay(params, dt), params.delay_margin, prediction_horizon(params, dt))
    sizes = [c.size for c in basis.centers]
    return np.concatenate((scalars, params.lam, params.k0, params.xi_f_bar, params.xi_g_bar, limit, rate, sizes,
                           *basis.centers, 1.0 / np.concatenate(basis.widths)))


class CompiledAdaptiveFuzzyController(AdaptiveFuzzyController):
    """AdaptiveFuzzyController whose update runs in one kernel call (afc_kernel.afc_update)."""

    def __init__(self, params: AfcParams, basis: FuzzyBasis, dt: float,
                 effort_limit: Optional[Sequence[float]] = None,
                 torque_rate_limit: Optional[Sequence[float]] = None) -> None:
        ready()
        m = params.n_joints
        self._limit = _limits(effort_limit, m)
        self._rate = np.array(rate_steps(torque_rate_limit, m, float(dt)) or (0.0,) * m)
        self._inp = np.empty(5 * m)
        self._internals = internals.Layout(internals.AFC, m)  # the kernel's output after u
        if afc_kernel.out_size(m) != m + self._internals.size:
            raise AssertionError("the afc kernel's output layout differs from core.internals.AFC")
        self._n_out = 1 + afc_kernel.out_size(m)  # [δ, u, internals]
        self._work = np.zeros(self._n_out + basis.n_rules)  # [δ, u, internals, ξ]
        super().__init__(params, basis, dt, effort_limit, torque_rate_limit)

    def forget_command(self) -> None:
        super().forget_command()
        self._work[1:1 + self.n_joints] = 0.0  # the kernel's last command

    @AdaptiveFuzzyController.params.setter
    def params(self, params: AfcParams) -> None:
        AdaptiveFuzzyController.params.fset(self, params)
        self._design = {record: afc_design(params, self.basis, self.dt, self._limit, record, self._rate)
                        for record in (False, True)}

    def update(self, t: float, x: Sequence[float], ref: ReferenceSample, record: bool = True) -> ControlOutput:
        m, work, state = self.n_joints, self._work, self.state
        _pack(self._inp, x, ref)
        work[0] = state.delta
        afc_kernel.afc_update(self._inp, self._design[record], state.theta, work)
        values = work[:self._n_out].tolist()
        state.delta = values[0]
        u, saturated = tuple(values[1:m + 1]), values[-1]  # "saturated" is the last internal
        if not record:
            return ControlOutput(u, {"saturated": saturated})
        return ControlOutput(u, self._internals.unpack(values[m + 1:]))

    def loop_arrays(self) -> tuple:
        """(law, design, θ, work) for the whole-loop kernel (loop_kernel.closed_loop), which
        updates θ in place and δ in work[0] (read back by :meth:`loop_done`)."""
        self._work[0] = self.state.delta
        return loop_kernel.LAW_AFC, self._design[False], self.state.theta, self._work

    def loop_done(self) -> None:
        self.state.delta = float(self._work[0])


class _CompiledBaseline:
    """What the compiled pd and ct share (the two-link arm's and a URDF arm's): the kernels'
    input and output buffers, the effort limit, and one kernel call per update (layout in
    afc_ros.core.kernels.baselines)."""

    def _buffers(self, effort_limit: Optional[Sequence[float]], m: int) -> None:
        ready()
        self._limit = _limits(effort_limit, m)
        self._inp, self._out = np.empty(5 * m), np.zeros(2 * m + 1)
        self._layout = internals.Layout(internals.BASELINE, m)  # the kernels' output after u

    def _run(self, kernel, x: Sequence[float], ref: ReferenceSample, *args) -> ControlOutput:
        """kernel(inp, *args, out) on the tick's input."""
        _pack(self._inp, x, ref)
        kernel(self._inp, *args, self._out)
        values = self._out.tolist()
        m = self._limit.size
        return ControlOutput(tuple(values[:m]), self._layout.unpack(values[m:]))


class CompiledPdController(_CompiledBaseline, PdController):
    """PdController in one kernel call (baseline_kernels.pd_update)."""

    def __init__(self, model: TwoLinkArm, lam: Sequence[float], k0: Sequence[float],
                 effort_limit: Optional[Sequence[float]] = None) -> None:
        self._buffers(effort_limit, 2)
        super().__init__(model, lam, k0, effort_limit)
        self._kp, self._kd = np.ascontiguousarray(self.kp), np.ascontiguousarray(self.kd)

    def update(self, t: float, x: Sequence[float], ref: ReferenceSample, record: bool = True) -> ControlOutput:
        return self._run(baseline_kernels.pd_update, x, ref, self._kp, self._kd, self._lam, self._limit)

    def loop_arrays(self) -> tuple:
        """(law, design, gains, work) for the whole-loop kernel (layout in loop_kernel)."""
        return loop_kernel.LAW_PD, np.concatenate((self._lam, self._limit)), np.vstack((self._kp, self._kd)), \
            np.zeros(1)


class CompiledComputedTorqueController(_CompiledBaseline, ComputedTorqueController):
    """ComputedTorqueController in one kernel call (baseline_kernels.ct_update)."""

    def __init__(self, model: TwoLinkArm, lam: Sequence[float], k0: Sequence[float],
                 effort_limit: Optional[Sequence[float]] = None) -> None:
        self._buffers(effort_limit, 2)
        super().__init__(model, lam, k0, effort_limit)
        self._a = np.array((model.a1, model.a2, model.a3, model.a4))

    def update(self, t: float, x: Sequence[float], ref: ReferenceSample, record: bool = True) -> ControlOutput:
        return self._run(baseline_kernels.ct_update, x, ref, self._a, self._lam, self._k0, self._limit)

    def loop_arrays(self) -> tuple:
        """(law, design, unused, work) for the whole-loop kernel (layout in loop_kernel)."""
        return loop_kernel.LAW_CT, np.concatenate((self._a, self._lam, self._k0, self._limit)), np.zeros((1, 1)), \
            np.zeros(1)


def _disturbance_parts(plant: Plant) -> tuple:
    """The disturbance models the plant sums (none, one, or a SumOfDisturbances' parts)."""
    d = plant.disturbance
    return () if d is None else tuple(d.parts) if isinstance(d, SumOfDisturbances) else (d,)


def plant_config(plant: Plant) -> np.ndarray:
    """The plant kernel's ``cfg`` (layout in afc_ros.core.kernels.arm) for ``plant``'s arm,
    payload and disturbance models; TypeError for a disturbance the kernel does not know.
    The kernel sums torque, friction and noise in that order, build_plant's order."""
    k = arm_kernel
    cfg = np.zeros(k.P_SIZE)
    arms = (plant.nominal_arm, plant.loaded_arm or plant.nominal_arm)
    for offset, arm in zip((k.P_A, k.P_A_LOADED), arms):
        cfg[offset:offset + 4] = arm.a1, arm.a2, arm.a3, arm.a4
    cfg[k.P_PAYLOAD_TIME] = plant.payload.time if plant.payload is not None else math.inf
    cfg[k.P_DT], cfg[k.P_SUBSTEPS] = plant.step_size, plant.substeps
    cfg[k.P_LIMIT:k.P_LIMIT + 2] = plant.effort_limit or (0.0, 0.0)
    parts = _disturbance_parts(plant)
    kinds = [type(part) for part in parts]
    if len(set(kinds)) != len(kinds):
        raise TypeError("the compiled plant takes at most one disturbance model of each kind")
    for part in parts:
        if isinstance(part, SinusoidalTorque):
            cfg[k.P_TORQUE] = 1.0
            cfg[k.P_BIAS:k.P_BIAS + 2], cfg[k.P_AMPLITUDE:k.P_AMPLITUDE + 2] = part.bias, part.amplitude
            cfg[k.P_OMEGA], cfg[k.P_PHASE] = part.omega, part.phase
        elif isinstance(part, Friction):
            cfg[k.P_FRICTION] = 1.0
            cfg[k.P_VISCOUS:k.P_VISCOUS + 2], cfg[k.P_COULOMB:k.P_COULOMB + 2] = part.viscous, part.coulomb
            cfg[k.P_SMOOTHING] = part.smoothing
        elif isinstance(part, RandomTorqueNoise):
            cfg[k.P_NOISE], cfg[k.P_NOISE_PERIOD] = 1.0, part.sample_period
        else:
            raise TypeError(f"the compiled plant has no kernel for the disturbance {type(part).__name__}")
    return cfg


class CompiledPlant(Plant):
    """Plant of the two-link arm whose period runs in one kernel call (arm_kernel.plant_period)."""

    def __init__(self, arm: TwoLinkArm, *args, **kwargs) -> None:
        if not isinstance(arm, TwoLinkArm):
            raise TypeError(f"the compiled plant is the two-link arm's, not a {type(arm).__name__}'s")
        ready()
        super().__init__(arm, *args, **kwargs)
        self._cfg = plant_config(self)
        self._noise = next((p for p in _disturbance_parts(self) if isinstance(p, RandomTorqueNoise)), None)
        self._no_noise = np.zeros((2, 2))

    @property
    def kernel_config(self) -> np.ndarray:
        """The plant kernel's cfg (plant_config) of this plant."""
        return self._cfg

    def noise_until(self, t: float) -> np.ndarray:
        """The noise samples the kernel reads for periods up to ``t`` (none: a 2 x 2 of zeros)."""
        # a stage time may round past t + dt: samples up to two periods ahead
        return self._no_noise if self._noise is None else self._noise.samples_until(t + 2.0 * self.step_size)

    def step(self, t: float, x: Sequence[float], u: Sequence[float], fresh: bool = True) -> np.ndarray:
        return self._period(t, x, u, self._cfg)

    def advance(self, t: float, x: Sequence[float], torque: Sequence[float], dt: float, substeps: int) -> np.ndarray:
        """Plant.advance by the plant kernel, its cfg's period and sub-steps replaced."""
        cfg = self._cfg.copy()
        cfg[arm_kernel.P_DT], cfg[arm_kernel.P_SUBSTEPS] = dt, substeps
        cfg[arm_kernel.P_LIMIT:arm_kernel.P_LIMIT + 2] = 0.0  # as given: the caller limited it
        return self._period(t, x, torque, cfg)

    def _period(self, t: float, x: Sequence[float], u: Sequence[float], cfg: np.ndarray) -> np.ndarray:
        noise = self.noise_until(t)
        x_next = np.empty(4)
        if not arm_kernel.plant_period(float(t), np.array(x, dtype=np.float64), float(u[0]), float(u[1]),
                                       cfg, noise, x_next):
            raise not_finite(t, self.actuate(u)[0])
        return x_next


class CompiledUrdfPlant(Plant):
    """Plant of a URDF arm whose period (or a robot interface's piece of one) runs in one
    kernel call (urdf_plant.urdf_plant_period) over the arm's tree (core.tree): RK4 with the
    friction implicit around each step as UrdfArm.step ([P6]), the torque and the noise, the
    payload's body from its time.  Everything else (the effort limit, the joints' limits, the
    divergence check) is Plant's."""

    def __init__(self, arm: UrdfArm, *args, **kwargs) -> None:
        if not isinstance(arm, UrdfArm):
            raise TypeError(f"the compiled URDF plant is a URDF arm's, not a {type(arm).__name__}'s")
        ready()
        super().__init__(arm, *args, **kwargs)
        m = self.n_joints
        self._tree = KinematicTree(arm.model)
        self._loaded = KinematicTree(self.loaded_arm.model).inertia if self.loaded_arm else self._tree.inertia
        self._cfg = np.zeros(urdf_kernel.U_SIZE)
        self._cfg[urdf_kernel.U_DT], self._cfg[urdf_kernel.U_SUBSTEPS] = self.step_size, self.substeps
        self._cfg[urdf_kernel.U_PAYLOAD_TIME] = self.payload.time if self.payload is not None else math.inf
        self._joint = np.zeros((urdf_kernel.J_SIZE, m))
        self._noise = None
        for part in _disturbance_parts(self):
            if isinstance(part, SinusoidalTorque) and not self._cfg[urdf_kernel.U_TORQUE]:
                self._cfg[urdf_kernel.U_TORQUE] = 1.0
                self._cfg[urdf_kernel.U_OMEGA], self._cfg[urdf_kernel.U_PHASE] = part.omega, part.phase
                self._joint[urdf_kernel.J_BIAS], self._joint[urdf_kernel.J_AMPLITUDE] = part.bias, part.amplitude
            elif isinstance(part, RandomTorqueNoise) and self._noise is None:
                self._cfg[urdf_kernel.U_NOISE], self._cfg[urdf_kernel.U_NOISE_PERIOD] = 1.0, part.sample_period
                self._noise = part
            else:
                raise TypeError(f"the compiled URDF plant has no kernel for the disturbance {type(part).__name__}"
                                " (or a second one of its kind)")
        frictions = arm.friction
        self._friction = np.array([(f.viscous, f.coulomb) for f in frictions], dtype=float).reshape(-1, 2, m)
        self._smoothing = np.array([f.smoothing for f in frictions], dtype=float)
        self._linear = all(f.linear for f in frictions)
        self._no_noise = np.zeros((2, m))
        self._vectors = np.zeros((urdf_kernel.N_VECTORS, m))

    def advance(self, t: float, x: Sequence[float], torque: Sequence[float], dt: float, substeps: int) -> np.ndarray:
        """Plant.advance by the URDF plant kernel (``torque`` as given); NaN where a solve
        failed (a mass matrix not positive definite), which Plant.step reports as diverged."""
        cfg = self._cfg
        if dt != cfg[urdf_kernel.U_DT] or substeps != cfg[urdf_kernel.U_SUBSTEPS]:  # a robot interface's piece
            cfg = cfg.copy()
            cfg[urdf_kernel.U_DT], cfg[urdf_kernel.U_SUBSTEPS] = dt, substeps
        # a stage time may round past t + dt: samples up to two periods ahead
        noise = self._no_noise if self._noise is None else self._noise.samples_until(t + 2.0 * self.step_size)
        arm, out = self._tree, np.empty(2 * self.n_joints)
        urdf_kernel.urdf_plant_period(
            float(t), np.ascontiguousarray(x, dtype=np.float64), np.ascontiguousarray(torque, dtype=np.float64), cfg,
            self._joint, arm.parent, arm.kind, arm.frames, arm.axes, arm.inertia, self._loaded, arm.gravity,
            self._friction, self._smoothing, self._linear, noise, arm.work, arm.composite, arm.square,
            self._vectors, out)
        return out

    def loop_arrays(self, until: float) -> tuple:
        """(plant, linear, limit, limits, check_limits) for the whole-loop kernel
        (urdf_loop_kernel.urdf_closed_loop) over a run to ``until`` s: urdf_plant_period's
        arrays, the effort limit, the joints' limits as a (3, m) array and whether to check them."""
        arm, m = self._tree, self.n_joints
        noise = self._no_noise if self._noise is None else self._noise.samples_until(until + 2.0 * self.step_size)
        plant = (self._cfg, self._joint, arm.parent, arm.kind, arm.frames, arm.axes, arm.inertia, self._loaded,
                 arm.gravity, self._friction, self._smoothing, noise, arm.work, arm.composite, arm.square,
                 self._vectors)
        limits = np.array((self.limits.lower, self.limits.upper, self.limits.velocity), dtype=float) \
            if self.limits is not None else np.zeros((3, m))
        return plant, self._linear, _limits(self.effort_limit, m), limits, self.limits is not None


class TreeGravity:
    """A URDF model's g(q) by RNEA over its tree (UrdfArm.gravity's compiled twin): the robot's
    own gravity compensation [I7] behind a compiled plant, the same numbers per tick as in the
    whole-loop kernel."""

    def __init__(self, arm: UrdfArm) -> None:
        ready()
        self.tree = KinematicTree(arm.model)

    def gravity(self, q: Sequence[float]) -> np.ndarray:
        return self.tree.gravity_torque(q)


def model_arrays(tree: KinematicTree) -> tuple:
    """(parent, kind, frames, axes, inertia, gravity, work): a model's tree as the laws'
    kernels take it (kernels/baselines.py, kernels/urdf_loop.py)."""
    return tree.parent, tree.kind, tree.frames, tree.axes, tree.inertia, tree.gravity, tree.work


class CompiledTreePdController(_CompiledBaseline, PdController):
    """PdController of a URDF arm in one kernel call (baseline_kernels.pd_tree_update): the
    model's gravity by RNEA over its tree (core.tree), no Pinocchio call in the tick."""

    def __init__(self, model: UrdfArm, lam: Sequence[float], k0: Sequence[float],
                 effort_limit: Optional[Sequence[float]] = None, coupled: bool = True) -> None:
        self._buffers(effort_limit, model.n_joints)
        super().__init__(model, lam, k0, effort_limit, coupled)
        m = self.n_joints
        self._model, self._scratch = model_arrays(KinematicTree(model.model)), np.zeros((4, m))
        self._gains = np.ascontiguousarray(np.vstack((self.kp, self.kd)))
        self._design = np.concatenate((self._lam, self._limit))

    def update(self, t: float, x: Sequence[float], ref: ReferenceSample, record: bool = True) -> ControlOutput:
        m, d = self.n_joints, self._design
        return self._run(baseline_kernels.pd_tree_update, x, ref, self._gains[:m], self._gains[m:], d[:m], d[m:],
                         self._model, self._scratch)

    def loop_arrays(self) -> tuple:
        """(law, model, design, theta, out, scratch) for urdf_loop_kernel.urdf_closed_loop."""
        return loop_kernel.LAW_PD, self._model, self._design, self._gains, self._out, self._scratch


class CompiledTreeComputedTorqueController(_CompiledBaseline, ComputedTorqueController):
    """ComputedTorqueController of a URDF arm in one kernel call (baseline_kernels.ct_tree_update):
    M v + C q' + g by RNEA over the model's tree."""

    def __init__(self, model: UrdfArm, lam: Sequence[float], k0: Sequence[float],
                 effort_limit: Optional[Sequence[float]] = None) -> None:
        self._buffers(effort_limit, model.n_joints)
        super().__init__(model, lam, k0, effort_limit)
        m = self.n_joints
        self._model, self._scratch = model_arrays(KinematicTree(model.model)), np.zeros((4, m))
        self._design = np.concatenate((self._lam, self._k0, self._limit))

    def update(self, t: float, x: Sequence[float], ref: ReferenceSample, record: bool = True) -> ControlOutput:
        m, d = self.n_joints, self._design
        return self._run(baseline_kernels.ct_tree_update, x, ref, d[:m], d[m:2 * m], d[2 * m:], self._model,
                         self._scratch)

    def loop_arrays(self) -> tuple:
        """(law, model, design, theta, out, scratch) for urdf_loop_kernel.urdf_closed_loop."""
        return loop_kernel.LAW_CT, self._model, self._design, np.zeros((1, 1)), self._out, self._scratch


def runs_whole(plant: Plant, controller: object, reference: object) -> bool:
    """Whether :func:`run_whole` takes this loop (behind a robot interface or not), with the
    sinusoid reference: the compiled two-link plant with a compiled two-link law (afc's full
    grid, pd, ct), or the compiled URDF plant with a compiled law of its tree (afc's per-joint
    rule base, pd, ct)."""
    arm = plant.plant if isinstance(plant, RobotInterface) else plant
    if not isinstance(reference, SinusoidReference) or reference.n_joints != plant.n_joints:
        return False
    if isinstance(arm, CompiledPlant):
        return isinstance(controller, (CompiledAdaptiveFuzzyController, CompiledPdController,
                                       CompiledComputedTorqueController)) and controller.n_joints == 2
    return isinstance(arm, CompiledUrdfPlant) and isinstance(controller, (
        CompiledResidualFuzzyController, CompiledTreePdController, CompiledTreeComputedTorqueController))


def interface_arrays(plant: Plant, n: int) -> tuple:
    """(icfg, draws, pending) of the whole-loop kernels (layout in loop_kernel) for ``plant``:
    a fresh RobotInterface's parameters and the numbers its streams will draw over ``n``
    cycles, or the ideal interface's (icfg[I_ON] = 0)."""
    k, m = loop_kernel, plant.n_joints
    icfg = np.zeros(k.i_size(m))
    if not isinstance(plant, RobotInterface):
        return icfg, np.zeros((1, k.n_draws(m))), np.zeros((1, 1 + m))
    if plant.cycles:
        raise ValueError("the whole-loop kernel runs a fresh robot interface: this one has stepped already")
    p = plant.params
    icfg[[k.I_ON, k.I_RES, k.I_PNOISE, k.I_VEL, k.I_VNOISE, k.I_ALPHA, k.I_LATENCY, k.I_JITTER, k.I_LAG,
          k.I_FRICTION, k.I_LOSS, k.I_WATCHDOG]] = (
        1.0, p.position_resolution, p.position_noise, VELOCITY_SOURCES.index(p.velocity), p.velocity_noise,
        plant.alpha, p.latency, p.latency_jitter, p.actuator_lag, p.friction_compensation if plant.friction else 0.0,
        p.command_loss, p.watchdog_cycles)
    icfg[k.I_RATE:k.I_RATE + m] = plant.max_change or (0.0,) * m
    rows = int(math.ceil((p.latency + p.latency_jitter) / plant.step_size)) + 3
    return icfg, plant.draws_ahead(n), np.zeros((rows, 1 + m))


def run_whole(
    plant: Plant,
    controller: object,
    reference: SinusoidReference,
    x0: np.ndarray,
    duration: float,
    control_period: float,
    error_bound: float = ERROR_BOUND,
    effort_bound: float = EFFORT_BOUND,
) -> SimResult:
    """simulate(...) in one kernel call (loop_kernel.closed_loop for the two-link arm,
    urdf_loop_kernel.urdf_closed_loop for a URDF arm): the same samples, stops and messages,
    without the internals (the studies read the tracking only).  The controller's learned
    state is left as simulate leaves it, and a plant stopped at a joint's limit says why
    (``stopped``)."""
    if not runs_whole(plant, controller, reference):
        raise TypeError("the whole-loop kernels run a compiled plant (two-link or URDF) with a compiled law of the "
                        "same arm and the sinusoid reference; use core.simulate.simulate")
    period_ns = check_lockstep_periods(control_period, plant.step_size)
    n, m = int(round(duration / control_period)), plant.n_joints
    icfg, draws, pending = interface_arrays(plant, n)
    arm = plant.plant if isinstance(plant, RobotInterface) else plant
    ref = np.array((*reference.amplitude, *reference.omega, *reference.phase, *reference.offset))
    x0 = np.ascontiguousarray(x0, dtype=np.float64)
    bounds = np.array((error_bound, effort_bound))
    log, last = np.empty((n, urdf_loop_kernel.log_size(m))), np.empty(2 * m)
    start = time.perf_counter()
    if isinstance(arm, CompiledPlant):
        law, design, theta, work = controller.loop_arrays()
        recorded, status = loop_kernel.closed_loop(law, design, theta, work, ref, arm.kernel_config,
                                                   arm.noise_until(ns_to_seconds(n * period_ns)), x0, period_ns,
                                                   bounds, icfg, draws, pending, log)
        if law == loop_kernel.LAW_AFC:
            controller.loop_done()
    else:
        law, model, design, theta, out, scratch = controller.loop_arrays()
        arrays, linear, limit, limits, check_limits = arm.loop_arrays(ns_to_seconds(n * period_ns))
        compensation = plant.compensation if isinstance(plant, RobotInterface) else None
        robot_model = model if compensation is None else model_arrays(
            compensation.tree if isinstance(compensation, TreeGravity) else KinematicTree(compensation.model))
        recorded, status = urdf_loop_kernel.urdf_closed_loop(
            law, model, design, theta, out, scratch, ref, arrays, linear, limit, x0, period_ns, bounds, limits,
            check_limits, icfg, draws, pending, robot_model, compensation is not None, log, last)
    wall = time.perf_counter() - start
    message, stopped_at = "", None
    if status != loop_kernel.OK:
        k = recorded - 1 if status >= loop_kernel.STOP_EFFORT_BOUND else recorded  # the tick that stopped it
        t, row = ns_to_seconds(k * period_ns), log[k]
        if status == loop_kernel.STOP_STEP:
            message = f"diverged: {not_finite(t, tuple(row[4 * m:5 * m]))}"
        elif status == loop_kernel.STOP_ROBOT:
            message = f"robot stopped: {plant.watchdog_stop(t)}"
        elif status == loop_kernel.STOP_LIMIT:
            _, plant.stopped = arm.limit_stop(t + arm.step_size, last)
            message = f"robot stopped: {plant.stopped}"
        else:
            reason, _ = divergence(row[0:2 * m], row[4 * m:5 * m], row[2 * m:3 * m], error_bound, effort_bound)
            message = f"diverged at t = {t:.3f} s: {reason}"
        stopped_at = t
    log = log[:recorded]
    # ns_to_seconds of each tick: an exact double divided by 1e9, as Python divides the ints
    ts = np.arange(recorded, dtype=np.int64) * period_ns / 1e9
    seen = log[:, 5 * m:7 * m].copy() if isinstance(plant, RobotInterface) else None
    return SimResult(t=ts, x=log[:, 0:2 * m].copy(), qd=log[:, 2 * m:3 * m].copy(), dqd=log[:, 3 * m:4 * m].copy(),
                     u=log[:, 4 * m:5 * m].copy(), seen=seen, diverged=status != loop_kernel.OK, message=message,
                     stopped_at=stopped_at, wall_time_s=wall)


class CompiledResidualFuzzyController(ResidualFuzzyController):
    """ResidualFuzzyController whose update is one kernel call (residual_kernel.residual_update),
    the nominal model's terms from its tree (core.tree) inside it."""

    def __init__(self, model, lam: Sequence[float], k0: Sequence[float], params: ResidualParams,
                 centers: Sequence[float], width: float, dt: float,
                 effort_limit: Optional[Sequence[float]] = None, loop_delay: float = 0.0,
                 delay_margin: float = 0.5, torque_rate_limit: Optional[Sequence[float]] = None) -> None:
        ready()
        super().__init__(model, lam, k0, params, centers, width, dt, effort_limit, loop_delay, delay_margin,
                         torque_rate_limit)
        m = self.n_joints
        self._tree = KinematicTree(model.model)  # the nominal model's (its masses scaled, gravity as configured)
        self._inp = np.empty(5 * m)
        self._out = np.zeros(residual_kernel.out_size(m))  # [u, internals]
        self._internals = internals.Layout(internals.RESIDUAL, m)
        if residual_kernel.out_size(m) != m + self._internals.size:
            raise AssertionError("the residual kernel's output layout differs from core.internals.RESIDUAL")
        k = residual_kernel
        scalars = np.zeros(k.N_SCALARS)
        friction = self.friction or Friction((0.0,) * m, (0.0,) * m)
        scalars[[k.R_DT, k.R_ETA, k.R_ETA_RHO, k.R_BOUNDARY, k.R_DELAY, k.R_SMOOTHING]] = (
            self.dt, params.eta, params.eta_rho, params.boundary, self.delay, friction.smoothing)
        blocks = (self._lam, self.gain, self.inertia, self.bound, self.center, 1.0 / self.span,
                  1.0 / self.velocity_span, _limits(effort_limit, m), np.array(self.max_change or (0.0,) * m),
                  np.asarray(friction.viscous, dtype=float), np.asarray(friction.coulomb, dtype=float))
        design = np.concatenate((scalars, *blocks, *self.basis.centers, 1.0 / np.concatenate(self.basis.widths)))
        self._design = {}
        for record in (False, True):
            design = design.copy()
            design[k.R_INTERNALS] = float(record)
            self._design[record] = design

    def forget_command(self) -> None:
        super().forget_command()
        self._out[:self.n_joints] = 0.0  # the kernel's last command

    def loop_arrays(self) -> tuple:
        """(law, model, design, theta, out, scratch) for urdf_loop_kernel.urdf_closed_loop, which
        updates the learned state (θ, ρ) and the last command (out) in place."""
        return (loop_kernel.LAW_AFC, model_arrays(self._tree), self._design[False], self.state, self._out,
                np.zeros((4, self.n_joints)))

    def update(self, t: float, x: Sequence[float], ref: ReferenceSample, record: bool = True) -> ControlOutput:
        m, arm = self.n_joints, self._tree
        _pack(self._inp, x, ref)
        residual_kernel.residual_update(self._inp, arm.parent, arm.kind, arm.frames, arm.axes, arm.inertia,
                                        arm.gravity, arm.work, self._design[record], self.state, self._out)
        values = self._out.tolist()
        u, saturated = tuple(values[:m]), values[-1]
        if not record:
            return ControlOutput(u, {"saturated": saturated})
        return ControlOutput(u, self._internals.unpack(values[m:]))
