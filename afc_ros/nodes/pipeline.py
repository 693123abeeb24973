"""The ROS pipeline in one process: recorder_node, reference_node, controller_node and
plant_node (rclpy, real DDS) in one executor with a scenario as their ``--params-file`` and
``use_sim_time``, run for a given simulated time, the bag closed and analysed
(afc_ros.results.analysis), the arm's link frames written into ``<bag>/frames.mcap``
(afc_ros.bag.frames).  ``python -m afc_ros.run`` is its command line; the tests run it too.

Between spins the pipeline reads the plant node's tick and state (the nodes are its own
objects, so nothing is subscribed or deserialised for it) to stop the run: at the end, when
the loop diverges (``core.simulate.divergence`` against the reference node's q_d) or when the
plant made no step for 10 s.
"""

from __future__ import annotations

import contextlib
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Optional, Sequence

import rclpy
from rclpy.parameter import Parameter

from ..bag.frames import write_frames
from ..configuration.files import Scenario
from ..core.simulate import check_lockstep_periods, divergence
from ..core.timing import ns_to_seconds, seconds_to_ns
from ..errors import BagError
from ..results.analysis import Analysis, BagRun, RunFacts
from ..system import dds, scheduling
from .controller_node import ControllerNode
from .plant_node import PlantNode
from .process import release_heap, settle_heap
from .recorder_node import RecorderNode
from .reference_node import ReferenceNode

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
