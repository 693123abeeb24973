"""``python -m afc_ros.run SCENARIO.yaml --out DIR``: the ROS pipeline, all nodes in one process, recorded.

Starts recorder_node, reference_node, controller_node and plant_node (rclpy, real DDS) in
one EventsExecutor with the scenario as their ``--params-file`` and ``use_sim_time``, runs
for ``--duration`` seconds of simulated time, closes the bag, and analyses it exactly as
``python -m afc_ros.analyze`` does: ``metrics.json`` and figures next to the bag; and writes the
arm's link frames into ``<bag>/frames.mcap`` (afc_ros.bag.frames).  With
several controllers each run gets ``DIR/<controller>/`` (bag ``<scenario>_<controller>/``),
and ``DIR`` the overlaid figures and ``summary.json``.

Between spins the tool reads the plant node's tick and state (the nodes are its own objects,
so nothing is subscribed or deserialised for it) to stop the run: at the end, when the loop
diverges (``core.simulate.divergence`` against the reference node's q_d) or when the plant
made no step for 10 s.

Exit status: 0 tracked; 1 diverged, stalled, a node reported ERROR, a partial record or a run that
failed (the runs that finished are written); 2 bad arguments or files (nothing run); 130 interrupted
before any run finished.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
import traceback
from dataclasses import replace
from pathlib import Path
from typing import Optional, Sequence

from .system import scheduling
from .analyze import Analysis, BagRun, RunFacts
from .bag.frames import write_frames
from .configuration.files import Scenario, load_scenario
from .configuration.schema import MODES
from .core.simulate import check_lockstep_periods, divergence
from .core.timing import ns_to_seconds, seconds_to_ns
from .errors import BagError, ParameterError
from .core.laws import LAW_NAMES
from .results.report import write_runs
from .sim import DEFAULT_DURATION, controllers_to_run

STALL_S = 10.0  # wall seconds without a new state before a run is declared stalled


class Watch:
    """Progress of a run, read off the plant node between spins: done, diverged, stalled?"""

    def __init__(self, step_ns: int, n: int) -> None:
        self.step_ns, self.n = step_ns, n
        self.last_tick = -1
        self.last_progress = time.monotonic()
        self.stop_reason: Optional[str] = None

    def done(self) -> bool:
        return self.stop_reason is not None or self.last_tick >= self.n

    def state(self, k: int, x: Sequence[float], effort: Sequence[float], qd: Sequence[float]) -> None:
        """The plant's tick ``k`` with its state, the torque that led to it and q_d(t_k)."""
        if k > self.last_tick:
            self.last_tick, self.last_progress = k, time.monotonic()
        if self.stop_reason is None:
            reason, _ = divergence(x, effort, qd)
            if reason:
                self.stop_reason = f"diverged at t = {ns_to_seconds(k * self.step_ns):.3f} s: {reason}"

    def check_stall(self) -> None:
        if time.monotonic() - self.last_progress > STALL_S and self.stop_reason is None:
            last = max(self.last_tick, 0) * ns_to_seconds(self.step_ns)
            self.stop_reason = f"stalled at t = {last:.3f} s: no new state for {STALL_S:g} s"


def run_pipeline(scenario: Scenario, duration: float, bag: Path, mode: str = "lockstep",
                 real_time_factor: float = 1.0, controller: Optional[str] = None, progress: bool = False,
                 ros_args: Sequence[str] = ()) -> Analysis:
    """Run and record the nodes in one process for ``duration`` s of sim time into ``bag``;
    returns the bag's analysis (a stalled run is reported as stopped).

    ``ros_args`` are extra ``--ros-args`` for every node (remappings, ``-r __ns:=/arm1``).
    """
    # rclpy and the nodes imported here, so that --help and argument errors need no ROS
    import rclpy
    from rclpy.parameter import Parameter

    from .system import dds
    from .nodes.common import release_heap, settle_heap
    from .nodes.controller_node import ControllerNode
    from .nodes.plant_node import PlantNode
    from .nodes.recorder_node import RecorderNode
    from .nodes.reference_node import ReferenceNode

    dds.configure()  # before rclpy.init: the package's Fast DDS profile, as the executables have it
    step_ns = seconds_to_ns(scenario.plant.step_size)
    if mode == "lockstep":
        check_lockstep_periods(scenario.control_period, scenario.plant.step_size)
    watch = Watch(step_ns, int(round(duration / ns_to_seconds(step_ns))))
    kind = controller or scenario.controller.controller_type
    facts = RunFacts(scenario=scenario.name, controller=kind, mode=mode, duration=duration,
                     step_size=scenario.plant.step_size, joint_names=tuple(scenario.plant.joint_names),
                     scenario_file=str(scenario.source), params_files=tuple(scenario.params_files))
    context = rclpy.Context()
    files = [arg for f in scenario.params_files for arg in ("--params-file", f)]
    rclpy.init(args=["--ros-args", *files, *ros_args], context=context)
    sim_time = Parameter("use_sim_time", value=True)
    # the recorder is in this process, subscribed before anything publishes: nothing to wait for
    # (and a lockstep back-pressure wait would block the one thread that drains the recorder)
    no_wait = Parameter("wait_for_node", value="")
    common = dict(context=context, params_files=scenario.params_files)  # checked as the executables check theirs
    nodes, executor, recorder = [], None, None
    wall = 0.0
    realtime = contextlib.ExitStack()  # the process's real-time scheduling while the loop runs
    try:
        # The recorder first: subscribed before anything publishes.  The plant is the clock's
        # source: its own time is the simulation's, it needs no /clock.
        recorder = RecorderNode(custom_data=facts.to_custom_data(),
                                parameter_overrides=[sim_time, Parameter("output", value=str(bag))],
                                **common)
        nodes.append(recorder)
        plant_overrides = [Parameter("mode", value=mode), Parameter("real_time_factor", value=real_time_factor),
                           no_wait]
        ctrl_overrides = [sim_time, Parameter("mode", value=mode), no_wait]
        if controller:
            ctrl_overrides.append(Parameter("controller_type", value=controller))
        loop = [ReferenceNode(parameter_overrides=[sim_time, no_wait], **common),
                ControllerNode(parameter_overrides=ctrl_overrides, **common),
                PlantNode(parameter_overrides=plant_overrides, **common)]
        reference, plant = loop[0], loop[-1]
        nodes += loop
        # the plant decides (command_source: first needs the message info): one executor for all
        executor = plant.executor_class()(context=context)
        for node in nodes:
            executor.add_node(node)
        settle_heap()
        # The plant's thread_priority & co. for the whole process in real time (config/realtime.yaml),
        # normal again once the loop stops
        _, warnings = realtime.enter_context(scheduling.scheduled(plant.scheduling()))
        for warning in warnings:
            plant.get_logger().warning(warning)
        start = time.perf_counter()
        shown = start
        watch.last_progress = time.monotonic()
        while not watch.done():
            executor.spin_once(timeout_sec=0.1)
            arm = plant.loop
            if arm.k != watch.last_tick:
                watch.state(arm.k, arm.x, arm.applied, reference.reference.sample(ns_to_seconds(arm.k * step_ns)).q)
            if arm.ended is not None and watch.stop_reason is None:
                watch.stop_reason = arm.ended
            watch.check_stall()
            if progress and time.perf_counter() - shown > 2.0:
                shown = time.perf_counter()
                t = max(watch.last_tick, 0) * ns_to_seconds(step_ns)
                print(f"  t = {t:7.2f} / {duration:g} s  ({t / (shown - start):.1f}x real time)", file=sys.stderr)
        wall = time.perf_counter() - start
        realtime.close()
        # Stop the loop where it is: the plant leaves the executor (it steps no more), every other
        # node keeps running while the recorder takes what is still in flight.
        executor.remove_node(plant)
        for node in loop:  # their final counters into the bag
            node.publish_diagnostics()
        recorder.drain(executor.spin_once)
        recorder.writer.custom_data.update(replace(facts, wall_time_s=wall).to_custom_data())
    finally:
        realtime.close()
        if executor is not None:
            executor.shutdown()
        for node in nodes:
            node.destroy_node()  # the recorder closes its bag
        rclpy.try_shutdown(context=context)
        release_heap()  # the frozen nodes become collectable (a process may run several pipelines)
    analysis = BagRun(bag).analysis(watch.stop_reason)
    try:
        write_frames(bag, scenario.plant.robot.held)  # frames.mcap: the arm for Foxglove's 3D panel
    except BagError as exc:  # a recorder told to leave robot_description out: the run stands, undrawn
        print(f"no frames.mcap: {exc}", file=sys.stderr)
    return analysis


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m afc_ros.run", description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", type=Path, help="scenario file (config/scenarios/*.yaml)")
    p.add_argument("--out", type=Path, required=True, help="run directory for metrics.json and figures")
    p.add_argument("--params-file", action="append", default=[], metavar="FILE", dest="layers",
                   help="a parameter file read over the scenario, as a second --params-file in ROS "
                        "(e.g. config/realtime.yaml); repeatable, later files win")
    p.add_argument("--mode", choices=MODES, help="time mode of plant and controller (default: the files' plant mode)")
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION, help="simulated time [s] (default 20)")
    p.add_argument("--real-time-factor", type=float, default=1.0, help="realtime mode: sim s per wall s (0 = max)")
    p.add_argument("--controller", nargs="+", choices=LAW_NAMES + ("all",),
                   help="control law(s), one pipeline run each (default: the file's controller_type)")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = _parser().parse_args(argv)
    if not 0.0 < args.duration <= 1e6 or args.real_time_factor < 0.0:
        print("error: --duration must be in (0, 1e6] s and --real-time-factor >= 0", file=sys.stderr)
        return 2
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    try:  # the set-up: a bad file, argument or output directory is exit status 2, nothing run
        scenario = load_scenario(args.scenario, layers=args.layers)
        mode = args.mode or scenario.plant.mode
        joints = scenario.plant.joint_names
        kinds = controllers_to_run(args.controller, scenario.controller.controller_type)
        plan = [(kind, (args.out / kind if len(kinds) > 1 else args.out) / f"{scenario.name}_{kind}") for kind in kinds]
        taken = [str(bag) for _, bag in plan if bag.exists()]
        if taken:
            raise ValueError(f"{taken[0]} exists already: choose another --out")
    except (ParameterError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    runs, failed = [], False
    for kind, bag in plan:
        print(f"{scenario.name} / {kind}: ROS pipeline, {mode}, {args.duration:g} s -> {bag}", file=sys.stderr)
        try:
            analysis = run_pipeline(scenario, args.duration, bag, mode, args.real_time_factor, kind, progress=True)
        except ParameterError as exc:  # a node refused its parameters: the files are wrong
            print(f"error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("interrupted: the runs finished so far are written", file=sys.stderr)
            break
        except Exception:  # a failure of the run itself: say so, keep the runs that finished
            print(f"error: {scenario.name} / {kind}: the run failed", file=sys.stderr)
            traceback.print_exc()
            failed = True
            continue
        if not analysis.completeness.complete:  # the in-process recorder should never miss anything: say so, fail
            print(f"{scenario.name} / {kind}: PARTIAL record {bag}: {analysis.completeness.describe()}",
                  file=sys.stderr)
        runs.append((kind, analysis.result, analysis.metrics))
    if not runs:
        return 1 if failed else 130
    write_runs(args.out, scenario.name, joints, runs, f" (ROS, {mode})", per_kind=len(plan) > 1)  # beside its bag
    return 1 if failed or any(r.diverged or d["errors_reported"] or d["partial"] for _, r, d in runs) else 0


if __name__ == "__main__":
    sys.exit(main())
