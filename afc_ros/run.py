"""``python -m afc_ros.run SCENARIO.yaml --out DIR``: the ROS pipeline, all nodes in one process.

Starts plant_node, controller_node and reference_node (rclpy, real DDS) in one
EventsExecutor with the scenario as their ``--params-file`` and ``use_sim_time``, runs for
``--duration`` seconds of simulated time, and writes the same ``metrics.json`` and figures as
``python -m afc_ros.sim``, computed from what the nodes published.  A monitor node records
/joint_states, /reference and the controller's ~/state; the torque of tick k is the effort
the plant reports with the state of tick k+1 (the torque it applied over [t_k, t_k+1)).

Exit status: 0 tracked, 1 diverged or stalled (reported), 2 bad arguments or scenario.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from .core.reference import ReferenceSample
from .core.simulate import SimResult, check_lockstep_periods, divergence
from .core.timing import ns_to_seconds, seconds_to_ns
from .params import MODES, ParameterError
from .report import run_metrics, write_runs
from .scenario import Scenario, load_scenario
from .sim import CONTROLLERS, DEFAULT_DURATION, controllers_to_run

STALL_S = 10.0  # wall seconds without a new state before a run is declared stalled


def _ros():
    """rclpy and the nodes, imported late so that --help and argument errors need no ROS."""
    import rclpy
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from .nodes.common import events_executor as EventsExecutor
    from .nodes.controller_node import ControllerNode
    from .nodes.plant_node import PlantNode
    from .nodes.reference_node import ReferenceNode

    return rclpy, EventsExecutor, Node, Parameter, PlantNode, ControllerNode, ReferenceNode


class Recording:
    """What the monitor saw, indexed by tick (t = k * step)."""

    def __init__(self, step_ns: int, n: int) -> None:
        self.step_ns, self.n = step_ns, n
        self.states: Dict[int, tuple] = {}
        self.efforts: Dict[int, tuple] = {}
        self.internals: Dict[int, Dict[str, float]] = {}
        self.references: Dict[int, ReferenceSample] = {}  # by t_ns; a newer message overrides
        self.last_progress = time.monotonic()
        self.stop_reason: Optional[str] = None

    def done(self) -> bool:
        return self.stop_reason is not None or self.n in self.states

    def result(self, wall_s: float) -> SimResult:
        ticks = sorted(k for k in self.states if k < self.n and k + 1 in self.states)
        t = np.array([ns_to_seconds(k * self.step_ns) for k in ticks])
        refs = [self.references.get(k * self.step_ns) for k in ticks]
        m = len(self.states[0][0]) // 2 if self.states else 0
        nan = (float("nan"),) * m
        internals: Dict[str, List] = {}
        for i, k in enumerate(ticks):
            for name, value in self.internals.get(k, {}).items():
                internals.setdefault(name, [float("nan")] * len(ticks))[i] = value
        return SimResult(
            t=t,
            x=np.array([self.states[k][0] for k in ticks]).reshape(len(ticks), 2 * m),
            qd=np.array([r.q if r else nan for r in refs]).reshape(len(ticks), m),
            dqd=np.array([r.dq if r else nan for r in refs]).reshape(len(ticks), m),
            u=np.array([self.states[k + 1][1] for k in ticks]).reshape(len(ticks), m),
            internals=_group(internals),
            diverged=self.stop_reason is not None,
            message=self.stop_reason or "",
            wall_time_s=wall_s,
        )


def _group(flat: Dict[str, List[float]]) -> Dict[str, np.ndarray]:
    """``{"kappa.0": [...], "kappa.1": [...]}`` -> ``{"kappa": (N, 2) array}``; drops the stamp."""
    out: Dict[str, np.ndarray] = {}
    names = sorted({k.split(".")[0] for k in flat} - {"t"})
    for name in names:
        parts = sorted((k for k in flat if k.split(".")[0] == name), key=lambda k: int(k.split(".")[1]) if "." in k else 0)
        cols = [flat[k] for k in parts]
        out[name] = np.array(cols[0]) if parts == [name] else np.array(cols).T
    return out


def make_monitor(node_cls, scenario: Scenario, rec: Recording, controller_state_topic: str, **kwargs):
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory

    from .nodes import qos
    from .nodes.messages import LabelledArray, Rejected, joint_state_to_x, trajectory_to_sampled

    joints = list(scenario.plant["joint_names"])
    node = node_cls("run_monitor", **kwargs)

    def on_state(msg: JointState) -> None:
        try:
            t_ns, x = joint_state_to_x(msg, joints)
        except Rejected:
            return  # the controller counts and reports malformed states
        k = t_ns // rec.step_ns
        if k > max(rec.states, default=-1):
            rec.last_progress = time.monotonic()  # a new tick, not a re-sent copy
        rec.states[k] = (x, tuple(msg.effort))
        ref = rec.references.get(t_ns)
        if ref is not None and k <= rec.n:
            reason, _ = divergence(x, msg.effort, ref.q)
            if reason and rec.stop_reason is None:
                rec.stop_reason = f"diverged at t = {ns_to_seconds(t_ns):.3f} s: {reason}"

    def on_reference(msg: JointTrajectory) -> None:
        try:
            traj = trajectory_to_sampled(msg, joints)
        except Rejected:
            return
        rec.references.update((t, traj.sample(t)) for t in traj.times_ns)

    def on_internals(msg: Float64MultiArray) -> None:
        try:
            values = LabelledArray.parse(msg)
        except Rejected:
            return
        rec.internals[seconds_to_ns(values["t"]) // rec.step_ns] = values

    node.create_subscription(JointState, qos.JOINT_STATES, on_state, qos.STATE)
    node.create_subscription(JointTrajectory, qos.REFERENCE_TOPIC, on_reference, qos.REFERENCE)
    node.create_subscription(Float64MultiArray, controller_state_topic, on_internals, qos.STATE)
    return node


def run_pipeline(scenario: Scenario, duration: float, mode: str = "lockstep", real_time_factor: float = 1.0,
                 controller: Optional[str] = None, progress: bool = False,
                 ros_args: Sequence[str] = ()) -> SimResult:
    """Run the three nodes in one process for ``duration`` s of sim time; samples per tick.

    ``ros_args`` are extra ``--ros-args`` for every node (remappings, ``-r __ns:=/arm1``).
    """
    rclpy, EventsExecutor, Node, Parameter, PlantNode, ControllerNode, ReferenceNode = _ros()
    step_ns = seconds_to_ns(scenario.plant["step_size"])
    if mode == "lockstep":
        check_lockstep_periods(scenario.control_period, scenario.plant["step_size"])
    rec = Recording(step_ns, int(round(duration / ns_to_seconds(step_ns))))
    context = rclpy.Context()
    rclpy.init(args=["--ros-args", "--params-file", scenario.source, *ros_args], context=context)
    sim_time = Parameter("use_sim_time", value=True)
    common = dict(context=context)
    nodes, executor = [], None
    try:
        # The plant is the clock's source: its own time is the simulation's, it needs no /clock.
        plant_overrides = [Parameter("mode", value=mode), Parameter("real_time_factor", value=real_time_factor)]
        ctrl_overrides = [sim_time, Parameter("mode", value=mode)]
        if controller:
            ctrl_overrides.append(Parameter("controller_type", value=controller))
        nodes.append(make_monitor(Node, scenario, rec, "controller_node/state", **common))
        nodes.append(ReferenceNode(parameter_overrides=[sim_time], **common))
        nodes.append(ControllerNode(parameter_overrides=ctrl_overrides, **common))
        nodes.append(PlantNode(parameter_overrides=plant_overrides, **common))
        executor = EventsExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        start = time.perf_counter()
        shown = start
        rec.last_progress = time.monotonic()
        while not rec.done():
            executor.spin_once(timeout_sec=0.1)
            now = time.monotonic()
            if now - rec.last_progress > STALL_S and rec.stop_reason is None:
                last = max(rec.states, default=0) * ns_to_seconds(step_ns)
                rec.stop_reason = f"stalled at t = {last:.3f} s: no new state for {STALL_S:g} s"
            if progress and time.perf_counter() - shown > 2.0:
                shown = time.perf_counter()
                t = max(rec.states, default=0) * ns_to_seconds(step_ns)
                print(f"  t = {t:7.2f} / {duration:g} s  ({t / (shown - start):.1f}x real time)", file=sys.stderr)
        wall = time.perf_counter() - start
    finally:
        if executor is not None:
            executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    return rec.result(wall)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m afc_ros.run", description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", type=Path, help="scenario file (config/scenarios/*.yaml)")
    p.add_argument("--out", type=Path, required=True, help="run directory for metrics.json and figures")
    p.add_argument("--mode", choices=MODES, default="lockstep", help="time mode of plant and controller")
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION, help="simulated time [s] (default 20)")
    p.add_argument("--real-time-factor", type=float, default=1.0, help="realtime mode: sim s per wall s (0 = max)")
    p.add_argument("--controller", nargs="+", choices=CONTROLLERS + ("all",),
                   help="control law(s), one pipeline run each (default: the file's controller_type)")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = _parser().parse_args(argv)
    if not 0.0 < args.duration <= 1e6 or args.real_time_factor < 0.0:
        print("error: --duration must be in (0, 1e6] s and --real-time-factor >= 0", file=sys.stderr)
        return 2
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    runs = []
    try:
        scenario = load_scenario(args.scenario)
        joints = scenario.plant["joint_names"]
        for kind in controllers_to_run(args.controller, scenario.controller["controller_type"]):
            print(f"{scenario.name} / {kind}: ROS pipeline, {args.mode}, {args.duration:g} s", file=sys.stderr)
            result = run_pipeline(scenario, args.duration, args.mode, args.real_time_factor, kind, progress=True)
            doc = run_metrics(result, controller=kind, scenario=scenario.name, duration=args.duration, joint_names=joints)
            doc["mode"] = args.mode
            runs.append((kind, result, doc))
    except (ParameterError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: the runs finished so far are written", file=sys.stderr)
        if not runs:
            return 130
    write_runs(args.out, scenario.name, joints, runs, f" (ROS, {args.mode})")
    return 1 if any(r.diverged for _, r, _ in runs) else 0


if __name__ == "__main__":
    sys.exit(main())
