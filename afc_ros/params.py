"""Every tunable of the three nodes, declared once: type, default, range, description.

The same table drives the ROS parameter declarations (with ``ParameterDescriptor``s) and
the offline simulation's reading of a scenario file, so a value means the same thing in
both and is checked by the same rules.  Types follow ROS 2 parameter types strictly, as
``--params-file`` does: ``3`` is an integer and is refused where a double is declared.

No rclpy import here: the offline tools and the unit tests run without ROS.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Tuple

from .core.arm import ArmParams
from .core.controller import AfcParams
from .laws import IMPLEMENTATIONS, LAW_NAMES, LAWS

DOUBLE, INTEGER, BOOL, STRING = "double", "integer", "bool", "string"
DOUBLE_ARRAY, STRING_ARRAY = "double_array", "string_array"

ARM_JOINTS = 2  # the package's plant is the two-link arm; the controller and the reference are general in m


class ParameterError(ValueError):
    """A parameter value that breaks its declared rule; the message names source, key and rule."""


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter.  Ranges apply to each element of an array."""

    name: str
    type: str
    default: Any
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    low_open: bool = False  # range excludes ``low`` (e.g. a mass must be > 0)
    length: Optional[int] = None  # required array length
    choices: Optional[Tuple[str, ...]] = None
    unique: bool = False  # array elements must differ (names)
    empty: bool = False  # a string may be '' (meaning none)
    per_joint: int = 0  # an array of m (1) or m² (2) entries, m = len(joint_names) (check_joint_sizes)
    read_only: bool = True

    def rule(self) -> str:
        """Human-readable statement of what values are allowed, e.g. 'a double in (0, 0.1]'."""
        article = "an " if self.type == INTEGER else "a "
        return " ".join(filter(None, (article + self.type, self.allowed())))

    def allowed(self) -> str:
        """The constraint beyond the type: length, range, choices ('' if none)."""
        parts = []
        if self.length is not None:
            parts.append(f"of {self.length} elements")
        if self.per_joint:
            parts.append("one per joint" if self.per_joint == 1 else "of m x m elements (m joints)")
        if self.low is not None or self.high is not None:
            lo = "(-inf" if self.low is None else ("(" if self.low_open else "[") + f"{self.low:g}"
            hi = "inf)" if self.high is None else f"{self.high:g}]"
            each = "each " if self.type.endswith("_array") else ""
            parts.append(f"{each}in {lo}, {hi}")
        if self.choices:
            parts.append("one of " + ", ".join(self.choices))
        if self.unique:
            parts.append("all different")
        if self.empty:
            parts.append("or ''")
        return " ".join(parts)

    def check(self, value: Any) -> Any:
        """Return ``value`` normalised (arrays as tuples), or raise ParameterError(rule)."""
        if self.type in (DOUBLE_ARRAY, STRING_ARRAY):
            if not isinstance(value, (list, tuple)):
                raise ParameterError(self._bad(value))
            scalar = DOUBLE if self.type == DOUBLE_ARRAY else STRING
            items = tuple(_check_scalar(scalar, v) for v in value)
            if any(v is None for v in items) or not items:
                raise ParameterError(self._bad(value))
            if self.length is not None and len(items) != self.length:
                raise ParameterError(self._bad(value))
            if scalar == DOUBLE and not all(self._in_range(v) for v in items):
                raise ParameterError(self._bad(value))
            if self.unique and len(set(items)) != len(items):
                raise ParameterError(self._bad(value))
            return items
        if self.empty and value == "":
            return value
        checked = _check_scalar(self.type, value)
        if checked is None:
            raise ParameterError(self._bad(value))
        if self.type in (DOUBLE, INTEGER) and not self._in_range(checked):
            raise ParameterError(self._bad(value))
        if self.choices and checked not in self.choices:
            raise ParameterError(self._bad(value))
        return checked

    def _in_range(self, v: float) -> bool:
        if not math.isfinite(v):
            return False
        if self.low is not None and (v < self.low or (self.low_open and v == self.low)):
            return False
        return self.high is None or v <= self.high

    def _bad(self, value: Any) -> str:
        return f"must be {self.rule()}, got {value!r} ({_yaml_type(value)})"


def _check_scalar(kind: str, v: Any) -> Any:
    """The value if it has ROS type ``kind`` exactly (bool is not an integer), else None."""
    if kind == DOUBLE:
        return float(v) if isinstance(v, float) else None
    if kind == INTEGER:
        return v if isinstance(v, int) and not isinstance(v, bool) else None
    if kind == BOOL:
        return v if isinstance(v, bool) else None
    if kind == STRING:
        return v if isinstance(v, str) and v else None
    raise AssertionError(kind)


def _yaml_type(v: Any) -> str:
    for t, name in ((bool, BOOL), (int, INTEGER), (float, DOUBLE), (str, STRING), (list, "array"), (dict, "mapping")):
        if isinstance(v, t):
            return name
    return type(v).__name__


def _positive(name: str, default: float, desc: str, high: Optional[float] = None) -> ParamSpec:
    return ParamSpec(name, DOUBLE, default, desc, low=0.0, high=high, low_open=True)


def _arm_specs(prefix: str, whose: str) -> Tuple[ParamSpec, ...]:
    """[P2] parameters of the arm, under ``prefix`` (plant: the truth; controller: its model)."""
    d = ArmParams()
    return (
        _positive(f"{prefix}.m1", d.m1, f"{whose}: mass of link 1 [kg]"),
        _positive(f"{prefix}.me", d.me, f"{whose}: mass of link 2 with end effector [kg]"),
        _positive(f"{prefix}.l1", d.l1, f"{whose}: length of link 1 [m]"),
        _positive(f"{prefix}.lc1", d.lc1, f"{whose}: distance joint 1 to the centre of mass of link 1 [m]"),
        _positive(f"{prefix}.lce", d.lce, f"{whose}: distance joint 2 to the centre of mass of link 2 [m]"),
        _positive(f"{prefix}.i1", d.i1, f"{whose}: inertia of link 1 about its centre of mass [kg m^2]"),
        _positive(f"{prefix}.ie", d.ie, f"{whose}: inertia of link 2 about its centre of mass [kg m^2]"),
        ParamSpec(f"{prefix}.de", DOUBLE, d.de, f"{whose}: angle of link 2's centre of mass from its axis [rad]",
                  low=-math.pi, high=math.pi),
    )


def _joint_names(arm: bool = False) -> ParamSpec:
    if arm:
        return ParamSpec("joint_names", STRING_ARRAY, ("joint1", "joint2"),
                         "Names of the two-link arm's joints, in the order of every per-joint array",
                         length=ARM_JOINTS, unique=True)
    return ParamSpec("joint_names", STRING_ARRAY, ("joint1", "joint2"), "Joint names (m of them), in the order of "
                     "every per-joint array", unique=True)


def _pair(name: str, default: Sequence[float], desc: str, **kw: Any) -> ParamSpec:
    """A per-joint array of the two-link arm (the plant's)."""
    return ParamSpec(name, DOUBLE_ARRAY, tuple(default), desc, length=ARM_JOINTS, **kw)


def _per_joint(name: str, default: Sequence[float], desc: str, **kw: Any) -> ParamSpec:
    """A per-joint array of the controller or the reference: one entry per joint_names."""
    return ParamSpec(name, DOUBLE_ARRAY, tuple(default), desc, per_joint=1, **kw)


def check_joint_sizes(specs: Sequence[ParamSpec], values: Mapping[str, Any], where: str) -> None:
    """Every per-joint array among ``specs`` has one entry per joint_names (m² for a matrix);
    ParameterError ``<where>.<name>: needs ...`` otherwise."""
    m = len(values["joint_names"])
    for spec in specs:
        if spec.per_joint:
            want, got = m ** spec.per_joint, len(values[spec.name])
            if got != want:
                raise ParameterError(f"{where}.{spec.name}: needs {want} entries for the {m} joint_names "
                                     f"({', '.join(values['joint_names'])}), got {got}")


_AFC = AfcParams()

MODES = ("lockstep", "realtime")


def _mode(what: str) -> ParamSpec:
    return ParamSpec("mode", STRING, "lockstep", f"lockstep: {what}; realtime: paced by the clock", choices=MODES)


def _wait_for_node(topics: str) -> ParamSpec:
    return ParamSpec("wait_for_node", STRING, "", f"A node (e.g. recorder_node; /ns/name for one namespace) that "
                     f"must subscribe to {topics}, matched, before this node sends its first message there, so "
                     "that a recorder started as its own process records the run from t = 0 (config/record.yaml); "
                     "settable until then ('' to go on without it); '' = none", read_only=False, empty=True)


def _scheduling(loop: bool = True) -> Tuple[ParamSpec, ...]:
    """Real-time scheduling of the node's process (afc_ros.scheduling), as ros2_control's
    controller_manager offers it: thread_priority, lock_memory, cpu_affinity.  ``loop``: a
    node with a mode, which applies them in realtime only."""
    when = ("config/realtime.yaml sets 50 (ros2_control's default). Applied in realtime mode only: lockstep runs "
            "as fast as it can and would take the CPU" if loop else
            "config/realtime.yaml sets 40, below the loop's 50, for recording a realtime run; a recorder at "
            "SCHED_FIFO behind a lockstep loop would take a CPU")
    return (
        ParamSpec("thread_priority", INTEGER, 0, "SCHED_FIFO priority of every thread of the process (the "
                  "executor and the DDS threads); 0 = normal scheduling. Where the OS refuses, one warning says how "
                  "to allow it and the node runs on. " + when, low=0, high=99),
        ParamSpec("lock_memory", BOOL, False, "mlockall: keep the process's memory resident (no page faults in "
                  "the loop)" + ("; realtime mode only" if loop else "")),
        ParamSpec("cpu_affinity", STRING, "", "CPUs the process's threads may run on, as taskset -c writes them "
                  "('1', '0,2', '0-3'); '' = any", empty=True),
    )


PLANT: Tuple[ParamSpec, ...] = (
    _joint_names(arm=True),
    _mode("advance one step per received command (deterministic)"),
    ParamSpec("real_time_factor", DOUBLE, 1.0,
              "realtime mode: simulated seconds per wall second; 0 = as fast as possible",
              low=0.0, high=1000.0, read_only=False),
    ParamSpec("wait_for_controller", BOOL, True, "Do not start the clock before a controller is connected and "
              "every known subscriber of the states and /clock is matched; in realtime, then start it with the "
              "first command"),
    _wait_for_node("/joint_states and /clock"),
    _positive("command_timeout", 1.0, "Wall time without a command after which the plant warns (lockstep: it "
              "waits) or applies on_command_timeout (realtime) [s]", high=3600.0),
    ParamSpec("command_grace", DOUBLE, 0.5, "realtime: fraction of a step period the plant waits past its tick "
              "for the command answering its latest state before it steps with the previous command (a held "
              "command); 0 = never waits", low=0.0, high=0.9),
    ParamSpec("on_command_timeout", STRING, "zero", "realtime: the torque once commands stopped for command_timeout: "
              "zero (safe) or hold the last command", choices=("zero", "hold")),
    *_arm_specs("arm", "plant"),
    _pair("initial_positions", (0.5, 0.25), "Joint positions at t = 0 [rad] (THEORY §7: x0 = [0.5, 0, 0.25, 0])",
          low=-100.0, high=100.0),
    _pair("initial_velocities", (0.0, 0.0), "Joint velocities at t = 0 [rad/s]", low=-100.0, high=100.0),
    _positive("step_size", 0.001, "Plant step: time advanced per step with the torque held [s]", high=0.1),
    ParamSpec("clock_publish_rate", DOUBLE, 100.0, "Rate of /clock on simulated time, at most one per step "
              "[Hz]. The loop runs on the states' stamps; /clock paces the sim-time nodes' timers and stamps, "
              "and every /clock message costs each sim-time node a callback. In lockstep keep 1/rate below the "
              "reference horizon (reference_node: horizon_points x sample_period, 20 ms by default), or the "
              "loop waits for the reference at every gap until the plant's 0.5 s re-send moves the clock",
              low=1.0, high=100000.0),
    _pair("effort_limit", (0.0, 0.0), "What the actuators deliver: |u_j| <= limit_j, whatever is commanded; "
          "0 = unlimited (the paper) [N m]", low=0.0, high=1e6),
    ParamSpec("substeps", INTEGER, 10, "RK4 sub-steps per plant step (THEORY §7: 10)", low=1, high=1000),
    ParamSpec("implementation", STRING, "compiled", "Numerics: compiled (numba kernels, loaded or compiled at "
              "start-up) or reference (the readable numpy code; same results to ~1e-12, 10-20x slower)",
              choices=IMPLEMENTATIONS),
    *_scheduling(),
    ParamSpec("disturbance.torque.enabled", BOOL, False, "Add d(t) = bias + amplitude sin(omega t + phase) (case b)"),
    _pair("disturbance.torque.bias", (2.0, 1.0), "Constant part of d(t) [N m]", low=-1e4, high=1e4),
    _pair("disturbance.torque.amplitude", (5.0, 2.5), "Amplitude of the sinusoid of d(t) [N m]", low=-1e4, high=1e4),
    ParamSpec("disturbance.torque.omega", DOUBLE, 2.0, "Angular frequency of d(t) [rad/s]", low=0.0, high=1e4),
    ParamSpec("disturbance.torque.phase", DOUBLE, 0.0, "Phase of d(t) [rad]", low=-math.pi, high=math.pi),
    ParamSpec("disturbance.friction.enabled", BOOL, False, "Add viscous + Coulomb joint friction"),
    _pair("disturbance.friction.viscous", (0.5, 0.5), "Viscous friction coefficients [N m s/rad]", low=0.0, high=1e3),
    _pair("disturbance.friction.coulomb", (0.3, 0.3), "Coulomb friction torques [N m]", low=0.0, high=1e3),
    _positive("disturbance.friction.smoothing", 0.01, "Velocity scale of the tanh that smooths sign(q') [rad/s]",
              high=10.0),
    ParamSpec("disturbance.noise.enabled", BOOL, False, "Add seeded Gaussian torque noise"),
    _pair("disturbance.noise.std", (0.5, 0.5), "Standard deviation of the noise [N m]", low=0.0, high=1e3),
    _positive("disturbance.noise.sample_period", 0.01, "Noise sample period; linear in between [s]", high=10.0),
    ParamSpec("disturbance.noise.seed", INTEGER, 0, "Seed of the noise generator", low=0, high=2**31 - 1),
    ParamSpec("disturbance.payload.enabled", BOOL, False, "Change link 2's mass and inertia at a given time"),
    ParamSpec("disturbance.payload.time", DOUBLE, 10.0, "Time of the payload change [s]", low=0.0, high=1e6),
    _positive("disturbance.payload.mass", 4.0, "Mass of link 2 with its payload after the change [kg]"),
    _positive("disturbance.payload.inertia", 0.3, "Inertia of link 2 with its payload after the change [kg m^2]"),
)

CONTROLLER: Tuple[ParamSpec, ...] = (
    _joint_names(),
    _mode("one update per received joint state"),
    ParamSpec("autostart", BOOL, True, "Configure and activate at start-up, so that ros2 run alone runs the loop; "
              "false: start unconfigured and wait for the lifecycle services (ros2 lifecycle set "
              "/controller_node configure, then activate), as a manager drives a ros2_control controller"),
    ParamSpec("controller_type", STRING, "afc", "Control law: " + ", ".join(f"{law.name} ({law.title})"
                                                                            for law in LAWS.values()),
              choices=LAW_NAMES),
    ParamSpec("control_rate", DOUBLE, 1000.0, "Control rate [Hz] (THEORY §7: 1 kHz, zero-order hold)",
              low=1.0, high=10000.0),
    _per_joint("lambda_gains", _AFC.lam, "Λ of κ = e' + Λ e, [C2] (THEORY §7: 30)", low=0.0, high=1e4, low_open=True),
    _per_joint("k0_gains", _AFC.k0, "K0 of the error dynamics κ' = −K0 κ, [C5] (THEORY §7: 5)",
               low=0.0, high=1e4, low_open=True),
    ParamSpec("trip.max_error", DOUBLE, 0.0, "Divergence trip: when max_j |e_j| exceeds this the controller stops "
              "commanding the arm (trip.action), keeps its parameters and waits for ~/reset_trip; 0 = off [rad]",
              low=0.0, high=1e3, read_only=False),
    ParamSpec("trip.max_kappa", DOUBLE, 0.0, "Divergence trip on the filtered error ‖κ‖ [C2]; 0 = off [rad/s]",
              low=0.0, high=1e6, read_only=False),
    ParamSpec("trip.action", STRING, "zero", "What a tripped controller commands: zero torque or hold the last one",
              choices=("zero", "hold")),
    ParamSpec("implementation", STRING, "compiled", "Numerics: compiled (numba kernels, loaded or compiled at "
              "start-up) or reference (the readable numpy code; same results to ~1e-12, 10-20x slower)",
              choices=IMPLEMENTATIONS),
    ParamSpec("state_publish_rate", DOUBLE, 1000.0, "Rate of ~/state (the law's internals), on the states' "
              "time; at or above control_rate every update, 0 = never.  Every update by default: the analysis "
              "plots per-tick internals [Hz]", low=0.0, high=10000.0),
    _wait_for_node("the commands and ~/state"),
    *_scheduling(),
    ParamSpec("state_timeout", DOUBLE, 0.1, "realtime: wall time without a new joint state after which the "
              "controller commands zero torque once (the plant holds it) and updates nothing until states "
              "return; 0 = never [s]", low=0.0, high=3600.0),
    _per_joint("effort_limit", (0.0, 0.0), "Saturation of the commanded torque, |u_j| <= limit_j; while clamped the "
               "adaptive law does not adapt (no wind-up); 0 = unlimited (the paper) [N m]", low=0.0, high=1e6),
    _positive("afc.eps0", _AFC.eps0, "ε0 of the regularised inverse, [C6] (fix 4; paper: 0.1)", high=10.0),
    ParamSpec("afc.eta_f", DOUBLE, _AFC.eta_f, "η_f, adaptation gain of θ_f, [C12]", low=0.0, high=1e3,
              read_only=False),
    ParamSpec("afc.eta_g", DOUBLE, _AFC.eta_g, "η_g, adaptation gain of θ_g, [C13]", low=0.0, high=1e3,
              read_only=False),
    ParamSpec("afc.eta_delta", DOUBLE, _AFC.eta_delta, "η0, adaptation gain of δ, [C14]", low=0.0, high=1e3,
              read_only=False),
    _per_joint("afc.xi_f_bar", _AFC.xi_f_bar, "ξ̄_f, bound of F's approximation error, [C9]", low=0.0, high=1e3),
    ParamSpec("afc.xi_g_bar", DOUBLE_ARRAY, _AFC.xi_g_bar,
              "Ξ̄_g row-major (m×m), bound of G's approximation error, [C9]", low=0.0, high=1e3, per_joint=2),
    _positive("afc.sigma0", _AFC.sigma0, "σ0 of Assumption 1, G ≥ σ0 I, [C10] (fix 5)", high=1e3),
    ParamSpec("afc.delta0", DOUBLE, _AFC.delta0, "δ(0), [C14] (fix 2; paper: 0)", low=0.0, high=1e3),
    _positive("afc.delta_min", _AFC.delta_min, "Floor of δ: δ' = 0 at δ ≤ δ_min (fix 2)", high=1e3),
    ParamSpec("afc.delta_floor", BOOL, _AFC.delta_floor, "Enforce the δ floor (fix 2; paper: no)"),
    ParamSpec("afc.g0", DOUBLE, _AFC.g0, "Ĝ(x, 0) = g0 I (fix 1; paper: 0)", low=0.0, high=1e3),
    _positive("afc.g_min", _AFC.g_min, "Projection bound sym(Ĝ) ≥ g_min I (fix 3)", high=1e3),
    ParamSpec("afc.projection", BOOL, _AFC.projection, "Project Ĝ's rule consequents (fix 3; paper: no)"),
    ParamSpec("afc.theta_f_max", DOUBLE, _AFC.theta_f_max, "Bound on ‖θ_f‖ (projection onto the ball, fix 6); "
              "0 = none (paper)", low=0.0, high=1e9),
    ParamSpec("afc.theta_g_max", DOUBLE, _AFC.theta_g_max, "Bound on ‖θ_g‖ (projection onto the ball, fix 6); "
              "0 = none (paper)", low=0.0, high=1e9),
    ParamSpec("afc.robust", BOOL, _AFC.robust, "Add the robust term u_r, [C11] (case a: off, case b: on)"),
    ParamSpec("fuzzy.centers", DOUBLE_ARRAY, (-1.25, 0.0, 1.25), "Gaussian membership centres, every input (eq. 55)",
              low=-1e3, high=1e3),
    _positive("fuzzy.width", 0.5, "Gaussian membership standard deviation σ, every input (eq. 55)", high=1e3),
    *_arm_specs("model", "controller's model (ct, pd)"),
)

REFERENCE: Tuple[ParamSpec, ...] = (
    _joint_names(),
    _per_joint("amplitude", (1.0, 1.0), "A of q_d = A sin(omega t + phase) + offset [rad]", low=-100.0, high=100.0,
               read_only=False),
    _per_joint("omega", (1.0, 1.0), "Angular frequency of the reference [rad/s]", low=0.0, high=1e3, read_only=False),
    _per_joint("phase", (0.0, 0.0), "Phase of the reference [rad]", low=-math.pi, high=math.pi, read_only=False),
    _per_joint("offset", (0.0, 0.0), "Offset of the reference [rad]", low=-100.0, high=100.0, read_only=False),
    ParamSpec("publish_rate", DOUBLE, 100.0, "Rate of /reference messages, on the node's clock [Hz]",
              low=0.1, high=10000.0),
    ParamSpec("horizon_points", INTEGER, 20, "How far ahead of now /reference reaches, in points",
              low=2, high=100000),
    _positive("sample_period", 0.001, "Time between points: the control period, so lockstep samples are exact [s]",
              high=10.0),
    _wait_for_node("/reference"),
)

#: What the recorder records unless told otherwise (names relative: -r __ns:=/arm1 moves them).
RECORDED_TOPICS = ("joint_states", "reference", "effort_controller/commands", "controller_node/state",
                   "/clock", "/diagnostics")
COMPRESSIONS = ("zstd", "lz4", "none")

RECORDER: Tuple[ParamSpec, ...] = (
    ParamSpec("output", STRING, "rosbag2_{stamp}",
              "Bag directory to create; {stamp} becomes the start time (YYYY_MM_DD-HH_MM_SS), as rosbag2 names it"),
    ParamSpec("topics", STRING_ARRAY, RECORDED_TOPICS,
              "Topics to record; known ones are subscribed at once, others when first discovered", unique=True),
    ParamSpec("storage.compression", STRING, "zstd", "Compression of each MCAP chunk", choices=COMPRESSIONS),
    ParamSpec("storage.chunk_size", INTEGER, 768 * 1024, "MCAP chunk size before compression [bytes]",
              low=4096, high=2**30),
    ParamSpec("flush_interval", DOUBLE, 1.0,
              "Close the open chunk after this many wall seconds, bounding what a SIGKILL can lose; 0 = never [s]",
              low=0.0, high=3600.0),
    *_scheduling(loop=False),
)

REPLAY: Tuple[ParamSpec, ...] = (
    ParamSpec("rate", DOUBLE, 1.0, "Playback speed: recorded seconds per wall second", low=0.01, high=1000.0),
    ParamSpec("start_offset", DOUBLE, 0.0, "Skip this much of the bag's beginning [s]", low=0.0, high=1e9),
    ParamSpec("topics", STRING_ARRAY, ("*",), "Topics to play: names or fnmatch patterns of the recorded names"),
    ParamSpec("loop", BOOL, False, "Start over at the end (time jumps back; /clock too)"),
    ParamSpec("clock", BOOL, False,
              "Publish /clock from the recorded times, as ros2 bag play --clock (recorded /clock is then not played)"),
    ParamSpec("clock_rate", DOUBLE, 100.0, "Rate of the published /clock [Hz, wall]", low=1.0, high=10000.0),
    ParamSpec("delay", DOUBLE, 0.0, "Wall seconds to wait before playing, for subscribers to connect [s]",
              low=0.0, high=3600.0),
    ParamSpec("wait_for_subscribers", INTEGER, 0,
              "Before playing, wait (at most 30 s, then play anyway with a warning) until every played "
              "topic has this many matched subscribers", low=0, high=1000),
)

#: Parameters every rclpy node declares itself; accepted in a file, never declared by us.
ROS_BUILTIN = {"use_sim_time": ParamSpec("use_sim_time", BOOL, False, "Use /clock as the time source")}

SCHEMAS: Dict[str, Tuple[ParamSpec, ...]] = {
    "plant_node": PLANT,
    "controller_node": CONTROLLER,
    "reference_node": REFERENCE,
}

#: The bag tools' nodes: not part of a scenario file, documented and declared the same way.
TOOLS: Dict[str, Tuple[ParamSpec, ...]] = {
    "recorder_node": RECORDER,
    "replay_node": REPLAY,
}


#: Every node of the package, by name.
ALL_NODES: Dict[str, Tuple[ParamSpec, ...]] = {**SCHEMAS, **TOOLS}


QOS_OVERRIDES = "qos_overrides."  # rclpy's own (e.g. of /parameter_events): accepted, not ours to check


def check_known(node: str, keys: Iterable[str], source: Optional[str] = None, *, any_node: bool = False,
                name: Optional[str] = None) -> None:
    """Every key is a parameter ``node`` declares or, with ``any_node``, one that some node of
    the package declares (the rule for a /** section, which reaches every node); rclpy's own
    are always allowed.  Otherwise ParameterError "[source: ]name: unknown parameter 'key'"
    (``name`` defaults to ``node``) with the closest of ``node``'s names (and rclpy's) as a hint.

    The one check of unknown keys: of scenario files offline (scenario.py), of a node's own
    sections of its --params-file and of whatever else reached rclpy (nodes/ros_params.py).
    """
    own = [s.name for s in ALL_NODES[node]]
    known = {s.name for specs in ALL_NODES.values() for s in specs} if any_node else set(own)
    for key in keys:
        if key not in known and key not in ROS_BUILTIN and not key.startswith(QOS_OVERRIDES):
            close = difflib.get_close_matches(key, own + list(ROS_BUILTIN), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            prefix = f"{source}: " if source else ""
            raise ParameterError(f"{prefix}{name or node}: unknown parameter '{key}'{hint}")


def validate(node: str, values: Mapping[str, Any], source: str, sizes: bool = True) -> Dict[str, Any]:
    """Defaults overlaid with ``values``, every key known and every value within its rule,
    and (``sizes``) every per-joint array one entry per joint_names: false for one of several
    files, whose arrays fit only the joint_names of the merged files.

    Raises ParameterError naming ``source``, the node, the key and the rule.
    """
    check_known(node, values, source)
    specs = {s.name: s for s in ALL_NODES[node]}
    out = {name: spec.default for name, spec in specs.items()}
    for key, value in values.items():
        spec = specs.get(key) or ROS_BUILTIN.get(key)
        if spec is None:
            continue  # qos_overrides.*
        try:
            out[key] = spec.check(value)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {node}.{key}: {exc}") from None
    if sizes and "joint_names" in out:
        check_joint_sizes(ALL_NODES[node], out, f"{source}: {node}")
    return out


def markdown() -> str:
    """doc/parameters.md, generated from the tables above (a test keeps the file in sync)."""
    lines = [
        "# Parameters",
        "",
        "Generated by `python -m afc_ros.params` from `afc_ros/params.py`; do not edit by hand.",
        "Parameters are read-only at run time except those marked *runtime*. Types are ROS 2",
        "parameter types and are checked strictly: write `3.0`, not `3`, for a double.",
    ]
    for node, specs in {**SCHEMAS, **TOOLS}.items():
        lines += ["", f"## {node}", "", "| name | type | default | allowed | description |", "|---|---|---|---|---|"]
        for s in specs:
            default = list(s.default) if isinstance(s.default, tuple) else s.default
            runtime = " *runtime*" if not s.read_only else ""
            lines.append(f"| `{s.name}`{runtime} | {s.type} | `{default}` | {s.allowed()} | {s.description} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(markdown(), end="")
