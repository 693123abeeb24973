"""Speed of the ROS pipeline, measured in one run on this machine (not a test).

Prints, side by side:
* the bare rclpy round trip (publish -> callback -> reply) between two nodes, in one process
  (EventsExecutor) and across two processes: the floor any lockstep step pays;
* the lockstep step of the three nodes (plant, controller, reference) on paper case (b):
  in one process, bare and as the run tool runs it (with the recorder), and as three processes;
* where one in-process step goes: plant step and controller update (measured inside the
  nodes) against the messaging around them;
* real time across three processes with config/realtime.yaml: the share of plant steps on a
  held command, the controller's update time under that load, and the tracking error;
and ratios to real time (1 kHz control) and to the round-trip floor.

Usage: python benchmarks/bench_ros.py
"""

from __future__ import annotations

import math
import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 100)))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import rclpy  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from afc_ros.nodes import qos  # noqa: E402
from afc_ros.nodes.common import events_executor  # noqa: E402
from afc_ros.nodes.controller_node import ControllerNode  # noqa: E402
from afc_ros.nodes.plant_node import PlantNode  # noqa: E402
from afc_ros.nodes.reference_node import ReferenceNode  # noqa: E402
from afc_ros.run import run_pipeline  # noqa: E402
from afc_ros.scenario import load_scenario  # noqa: E402

SCENARIO = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "paper_b.yaml"
REALTIME = Path(__file__).resolve().parents[1] / "config" / "realtime.yaml"
ECHO = """
import signal, threading, rclpy
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Float64MultiArray
from afc_ros.nodes import qos
from afc_ros.nodes.common import events_executor
rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
stop = threading.Event()
signal.signal(signal.SIGTERM, lambda *_: stop.set())
node = rclpy.create_node("bench_echo")
pub = node.create_publisher(Float64MultiArray, "bench_pong", qos.COMMAND)
node.create_subscription(Float64MultiArray, "bench_ping", pub.publish, qos.COMMAND)
ex = events_executor(); ex.add_node(node)
while not stop.is_set():
    ex.spin_once(timeout_sec=0.1)
ex.shutdown(); node.destroy_node(); rclpy.try_shutdown()
"""


def round_trip_us(n: int, other_process: bool) -> float:
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    ping = rclpy.create_node("bench_ping", context=ctx)
    ex = events_executor(context=ctx)
    echo_proc = None
    if other_process:
        echo_proc = subprocess.Popen([sys.executable, "-c", ECHO])
    else:
        echo = rclpy.create_node("bench_echo", context=ctx)
        back = echo.create_publisher(Float64MultiArray, "bench_pong", qos.COMMAND)
        echo.create_subscription(Float64MultiArray, "bench_ping", back.publish, qos.COMMAND)
        ex.add_node(echo)
    pub = ping.create_publisher(Float64MultiArray, "bench_ping", qos.COMMAND)
    got = [0]

    def on_pong(msg: Float64MultiArray) -> None:
        got[0] += 1
        if got[0] < n:
            pub.publish(msg)

    ping.create_subscription(Float64MultiArray, "bench_pong", on_pong, qos.COMMAND)
    ex.add_node(ping)
    deadline = time.monotonic() + 20
    while (pub.get_subscription_count() < 1 or ping.count_publishers("bench_pong") < 1) and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    for _ in range(20):
        ex.spin_once(timeout_sec=0.02)
    start = time.perf_counter()
    pub.publish(Float64MultiArray(data=[1.0, 2.0]))
    while got[0] < n:
        ex.spin_once(timeout_sec=1.0)
    elapsed = time.perf_counter() - start
    ex.shutdown()
    if echo_proc:
        echo_proc.terminate()
        echo_proc.wait()
    rclpy.try_shutdown(context=ctx)
    return elapsed / n * 1e6


def three_nodes_in_process(wall_s: float) -> tuple[float, float, float]:
    """(µs per lockstep step, µs in plant steps, µs in controller updates) over ``wall_s``."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=["--ros-args", "--params-file", str(SCENARIO)])
    sim = [Parameter("use_sim_time", value=True)]
    nodes = [ReferenceNode(context=ctx, parameter_overrides=sim), ControllerNode(context=ctx, parameter_overrides=sim),
             PlantNode(context=ctx)]
    plant, controller = nodes[2], nodes[1]
    step_s = [0.0]
    original = plant.plant.step

    def timed_step(*a):
        t0 = time.perf_counter()
        out = original(*a)
        step_s[0] += time.perf_counter() - t0
        return out

    plant.plant.step = timed_step
    ex = events_executor(context=ctx)
    for node in nodes:
        ex.add_node(node)
    while plant.k < 200:  # start-up and the first transient out of the way
        ex.spin_once(timeout_sec=0.1)
    k0, s0, u0 = plant.k, step_s[0], controller.update_s
    start = time.perf_counter()
    while time.perf_counter() - start < wall_s:
        ex.spin_once(timeout_sec=0.1)
    steps = plant.k - k0
    elapsed = time.perf_counter() - start
    out = (elapsed / steps * 1e6, (step_s[0] - s0) / steps * 1e6, (controller.update_s - u0) / steps * 1e6)
    ex.shutdown()
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return out


def _start_three(files: list[str]) -> list[subprocess.Popen]:
    """reference, controller and plant as three processes, with ``files`` as --params-file."""
    args = ["--ros-args", *(a for f in files for a in ("--params-file", f))]
    return [subprocess.Popen([sys.executable, "-m", f"afc_ros.nodes.{name}", *args, *extra], env=dict(os.environ),
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for name, extra in (("reference_node", ["-p", "use_sim_time:=true"]),
                                ("controller_node", ["-p", "use_sim_time:=true"]), ("plant_node", []))]


def _watch(procs: list[subprocess.Popen], wall_s: float, on_state=None):
    """Spin a probe on /clock (and /diagnostics, /joint_states) for ``wall_s`` once the loop
    has passed t = 0.2 s; returns (sim-time advance [s], wall [s], latest diagnostics per node)."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bench_probe", context=ctx)
    last, diagnostics = [0], {}
    node.create_subscription(Clock, "/clock", lambda m: last.__setitem__(0, m.clock.sec * 10**9 + m.clock.nanosec),
                             qos.CLOCK)
    node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: diagnostics.update(
        {s.name.split(":")[0]: {kv.key: kv.value for kv in s.values} for s in m.status}), qos.DIAGNOSTICS)
    if on_state is not None:
        node.create_subscription(JointState, "/joint_states", on_state, qos.inbound(qos.STATE))
    ex = events_executor(context=ctx)
    ex.add_node(node)
    try:
        deadline = time.monotonic() + 60
        while last[0] < 200_000_000 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        t0, start = last[0], time.perf_counter()
        while time.perf_counter() - start < wall_s:
            ex.spin_once(timeout_sec=0.1)
        return (last[0] - t0) / 1e9, time.perf_counter() - start, diagnostics
    finally:
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(timeout=10)


def three_processes(wall_s: float) -> float:
    """µs per lockstep step with each node in its own process (measured from /clock)."""
    sim_s, wall, _ = _watch(_start_three([str(SCENARIO)]), wall_s)
    return wall / max(sim_s * 1e3, 1) * 1e6


def three_processes_realtime(wall_s: float) -> dict:
    """Real time across three processes with config/realtime.yaml: how much of the plant's
    pace the controller keeps, and the tracking error it leaves."""
    errors = []

    def on_state(msg: JointState) -> None:
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if t >= 2.0:
            errors.append(max(abs(math.sin(t) - q) for q in msg.position))

    sim_s, wall, diag = _watch(_start_three([str(SCENARIO), str(REALTIME)]), wall_s, on_state)
    plant, ctrl = diag.get("/plant_node", {}), diag.get("/controller_node", {})
    steps = int(plant.get("steps", 0))
    return {"rtf": sim_s / wall, "held": int(plant.get("held commands", 0)) / max(steps, 1),
            "late": int(plant.get("late steps (overruns)", 0)), "steps": steps,
            "update_us": float(ctrl.get("mean update [us]", "nan")), "trips": ctrl.get("trips", "?"),
            "max_e": max(errors, default=float("nan"))}


def main() -> None:
    print(f"python {sys.version.split()[0]}, rclpy EventsExecutor, Fast DDS, ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}")
    rt_in = round_trip_us(3000, other_process=False)
    rt_mp = round_trip_us(1000, other_process=True)
    step, plant_us, ctrl_us = three_nodes_in_process(6.0)
    scenario = load_scenario(SCENARIO)
    with tempfile.TemporaryDirectory() as tmp:
        recorded, _ = run_pipeline(scenario, 5.0, Path(tmp) / "bench")
    monitored = recorded.wall_time_s / len(recorded.t) * 1e6
    mp = three_processes(8.0)
    rt = three_processes_realtime(8.0)
    period = 1000.0
    print("\nbare round trip (publish -> callback -> reply)")
    print(f"  one process     {rt_in:8.1f} µs")
    print(f"  two processes   {rt_mp:8.1f} µs")
    print("\nlockstep step, paper case (b), afc")
    print(f"  3 nodes, one process         {step:8.1f} µs   {period / step:5.2f}x real time   "
          f"{step / rt_in:4.1f}x the in-process round trip")
    print(f"    of which plant step {plant_us:.1f} µs, controller update {ctrl_us:.1f} µs, "
          f"messaging and callbacks {step - plant_us - ctrl_us:.1f} µs")
    print(f"  + recorder and run watcher   {monitored:8.1f} µs   {period / monitored:5.2f}x real time")
    print(f"  3 processes                  {mp:8.1f} µs   {period / mp:5.2f}x real time   "
          f"{mp / rt_mp:4.1f}x the cross-process round trip")
    print("\nreal time, 3 processes, config/realtime.yaml over paper case (b), 8 s")
    print(f"  sim s per wall s {rt['rtf']:.2f}; held commands {100 * rt['held']:.0f} % of {rt['steps']} plant "
          f"steps, {rt['late']} late steps; controller update {rt['update_us']:.0f} µs mean (alone: see "
          f"bench_core); trips {rt['trips']}; max |e| after 2 s {rt['max_e']:.4f} rad")


if __name__ == "__main__":
    main()
