"""Speed of the ROS pipeline, measured in one run on this machine (not a test).

Prints, side by side:
* the bare rclpy round trip (publish -> callback -> reply) between two nodes, in one process
  (EventsExecutor) and across two processes: the floor any lockstep step pays;
* the lockstep step of the three nodes (plant, controller, reference) on paper case (b):
  in one process, bare and as the run tool runs it (with the recorder), and as three processes;
* where one in-process step goes: plant step and controller update (measured inside the
  nodes) against the messaging around them;
* real time in one process (the run tool, recorded) and across three processes started as
  the README starts them, with config/realtime.yaml, several starts in a row: with its
  real-time priority (thread_priority 50) and without it (0), on a quiet machine and beside a
  busy core (a process spinning on CPU 0), and with a third-party listener on the loop's
  topics: the share of plant steps on a held command, trips, the controller's update time
  under that load, and the tracking error;
* the recorded recipes of the README (recorder_node + the three, config/record.yaml), 60 s of
  simulated time per start, lockstep quiet and beside a busy core, real time beside a busy
  core: messages lost (the target is none), what the bag covers, and the lockstep pace under
  back-pressure;
and ratios to real time (1 kHz control) and to the round-trip floor.

Usage: python benchmarks/bench_ros.py [--starts 5] [--rt-duration 20] [--recorded-starts 5] [--recorded-duration 60]
"""

from __future__ import annotations

import argparse
import math
import os
import random
import signal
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
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from afc_ros.configuration.files import load_scenario  # noqa: E402
from afc_ros.nodes import qos  # noqa: E402
from afc_ros.nodes.controller_node import ControllerNode  # noqa: E402
from afc_ros.nodes.pipeline import run_pipeline  # noqa: E402
from afc_ros.nodes.plant_node import PlantNode  # noqa: E402
from afc_ros.nodes.reference_node import ReferenceNode  # noqa: E402
from afc_ros.nodes.upstream import events_executor  # noqa: E402
from afc_ros.protocol.plant import PlantCounters  # noqa: E402
from afc_ros.protocol.status import BackPressure, label  # noqa: E402

HELD = label(PlantCounters, "held")  # the plant's /diagnostics key of held commands
SCENARIO = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "paper_b.yaml"
UR5 = SCENARIO.with_name("ur5.yaml")
REALTIME = Path(__file__).resolve().parents[1] / "config" / "realtime.yaml"
ECHO = """
import signal, threading, rclpy
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Float64MultiArray
from afc_ros.nodes import qos
from afc_ros.nodes.upstream import events_executor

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
    original = plant.loop.plant.step

    def timed_step(*a):
        t0 = time.perf_counter()
        out = original(*a)
        step_s[0] += time.perf_counter() - t0
        return out

    plant.loop.plant.step = timed_step
    ex = events_executor(context=ctx)
    for node in nodes:
        ex.add_node(node)
    while plant.loop.k < 200:  # start-up and the first transient out of the way
        ex.spin_once(timeout_sec=0.1)
    k0, s0, u0 = plant.loop.k, step_s[0], controller.loop.update_s
    start = time.perf_counter()
    while time.perf_counter() - start < wall_s:
        ex.spin_once(timeout_sec=0.1)
    steps = plant.loop.k - k0
    elapsed = time.perf_counter() - start
    out = (elapsed / steps * 1e6, (step_s[0] - s0) / steps * 1e6, (controller.loop.update_s - u0) / steps * 1e6)
    ex.shutdown()
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return out


RECORD = Path(__file__).resolve().parents[1] / "config" / "record.yaml"
NORMAL = ("plant_node:\n  ros__parameters:\n    thread_priority: 0\n"
          "controller_node:\n  ros__parameters:\n    thread_priority: 0\n")


class BusyCore:
    """A process spinning on CPU 0 while the block runs (the shared machine users run on)."""

    def __init__(self, on: bool) -> None:
        self.on, self.proc = on, None

    def __enter__(self) -> "BusyCore":
        if self.on:
            self.proc = subprocess.Popen(["taskset", "-c", "0", sys.executable, "-c", "while True:\n    pass\n"])
        return self

    def __exit__(self, *exc: object) -> None:
        if self.proc is not None:
            self.proc.kill()
            self.proc.wait()


def _start_three(files: list[str], extra_args: tuple = ()) -> list[subprocess.Popen]:
    """plant, controller and reference as the README starts them: three executables, each with
    ``files`` as --params-file (config/realtime.yaml sets use_sim_time where it is needed)."""
    args = ["--ros-args", *(a for f in files for a in ("--params-file", f)), *extra_args]
    sim = [] if any(f.endswith("realtime.yaml") for f in files) else ["-p", "use_sim_time:=true"]
    bin_dir = Path(sys.executable).parent
    return [subprocess.Popen([str(bin_dir / name), *args, *extra], env=dict(os.environ),
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for name, extra in (("plant_node", []), ("reference_node", sim), ("controller_node", sim))]


def _watch(procs: list[subprocess.Popen], sim_s: float, on_state=None, listen_reference: bool = False):
    """Spin a probe on /clock and /diagnostics (and /joint_states, /reference if asked) until the
    loop has run ``sim_s`` simulated seconds past t = 0.2 s; returns (sim-time advance [s],
    wall [s], latest diagnostics per node, the plant's sim seconds per wall second from its
    reports).  Gives up after 10x the simulated time."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bench_probe", context=ctx)
    last, diagnostics, pace = [0], {}, []  # pace: (wall, the plant's sim time) at each plant report

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            diagnostics[status.name.split(":")[0]] = values
            if status.name.startswith("/plant_node:") and "sim time [s]" in values:
                pace.append((time.monotonic(), float(values["sim time [s]"])))

    node.create_subscription(Clock, "/clock", lambda m: last.__setitem__(0, m.clock.sec * 10**9 + m.clock.nanosec),
                             qos.CLOCK)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, qos.DIAGNOSTICS)
    if on_state is not None:
        node.create_subscription(JointState, "/joint_states", on_state, qos.inbound(qos.STATE))
    if listen_reference:
        node.create_subscription(JointTrajectory, "/reference", lambda m: None, qos.inbound(qos.REFERENCE))
    ex = events_executor(context=ctx)
    ex.add_node(node)
    try:
        deadline = time.monotonic() + 60
        while last[0] < 200_000_000 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        t0, start = last[0], time.perf_counter()
        deadline = time.monotonic() + 10 * sim_s + 10
        while last[0] - t0 < sim_s * 1e9 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        end = time.monotonic() + 1.5  # the final 1 Hz diagnostics
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.1)
        running = [(w, t) for w, t in pace if t > 0.2]  # the plant's own clock against the wall, once started
        rtf = ((running[-1][1] - running[0][1]) / (running[-1][0] - running[0][0])) if len(running) > 1 else math.nan
        return (last[0] - t0) / 1e9, time.perf_counter() - start - 1.5, diagnostics, rtf
    finally:
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)
        for p in procs:
            p.send_signal(signal.SIGINT)
        for p in procs:
            p.wait(timeout=20)


def three_processes(sim_s: float) -> float:
    """µs per lockstep step with each node in its own process (measured from /clock)."""
    _, _, _, rtf = _watch(_start_three([str(SCENARIO)]), sim_s)
    return 1e3 / rtf


def three_processes_realtime(sim_s: float, listen_all: bool, files: tuple = (), scenario_file: Path = SCENARIO) -> dict:
    """Real time across three processes with config/realtime.yaml (and ``files`` over it): how
    much of the plant's pace the controller keeps, and the tracking error it leaves (against
    the scenario's reference, per joint by name).  ``listen_all``: the probe also takes
    /reference (a third-party listener on every loop topic)."""
    errors = []
    shape = load_scenario(scenario_file).reference
    names, reference = list(shape.joint_names), shape.shape

    def on_state(msg: JointState) -> None:
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if t >= 2.0:
            q = dict(zip(msg.name, msg.position))
            errors.append(max(abs(qd - q[n]) for qd, n in zip(reference.sample(t).q, names)))

    _, _, diag, rtf = _watch(_start_three([str(scenario_file), str(REALTIME), *files]), sim_s, on_state, listen_all)
    plant, ctrl = diag.get("/plant_node", {}), diag.get("/controller_node", {})
    steps = int(plant.get("steps", 0))
    return {"rtf": rtf, "held": int(plant.get(HELD, 0)) / max(steps, 1),
            "late": int(plant.get("late steps (overruns)", 0)), "steps": steps,
            "update_us": float(ctrl.get("mean update [us]", "nan")), "trips": ctrl.get("trips", "?"),
            "max_e": max(errors, default=float("nan"))}


def recorded_processes(sim_s: float, realtime: bool, tmp: Path) -> dict:
    """The README's recorded recipe: recorder_node, then the three with config/record.yaml (and
    config/realtime.yaml), for ``sim_s`` of simulated time, stopped with SIGINT; what the bag
    holds and what was lost."""
    from afc_ros.results.analysis import BagRun

    bag = tmp / f"recorded_{time.monotonic_ns()}"
    bin_dir = Path(sys.executable).parent
    rt = [str(REALTIME)] if realtime else []
    recorder = subprocess.Popen([str(bin_dir / "recorder_node"), "--ros-args",
                                 *(a for f in rt for a in ("--params-file", f)),
                                 "-p", f"output:={bag}", "-p", "use_sim_time:=true"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(2.0)
    _, wall, diag, rtf = _watch(_start_three([str(SCENARIO), *rt, str(RECORD)]), sim_s)
    recorder.send_signal(signal.SIGINT)
    code = recorder.wait(timeout=120)
    run = BagRun(bag)
    lost = sum(run.lost_messages().values())
    checked = run.completeness()
    plant = diag.get("/plant_node", {})
    return {"rtf": rtf, "lost": lost, "code": code, "complete": checked.complete,
            "span": (checked.first_s, checked.last_s),
            "waited": float(plant.get(label(BackPressure, "held_s"), 0.0)), "wall": wall}


def realtime_in_process(sim_s: float) -> dict:
    """python -m afc_ros.run --mode realtime: the recorded pipeline in one process."""
    scenario = load_scenario(SCENARIO, layers=[str(REALTIME)])
    with tempfile.TemporaryDirectory() as tmp:
        analysis = run_pipeline(scenario, sim_s, Path(tmp) / "rt", mode="realtime")
        result, analysed = analysis.result, analysis.run
        plant = next((v for k, v in analysed.health.items() if k.startswith("/plant_node:")), {})
    steps = int(plant.get("steps", 0))
    e = abs(result.qd - result.q)[result.t >= 2.0]
    return {"rtf": sim_s / result.wall_time_s, "held": int(plant.get(HELD, 0)) / max(steps, 1),
            "max_e": float(e.max()) if e.size else float("nan")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--starts", type=int, default=5, help="real-time starts of the three processes (default 5)")
    ap.add_argument("--rt-duration", type=float, default=20.0, help="simulated seconds per real-time start")
    ap.add_argument("--ur5-starts", type=int, default=3, help="real-time starts of the UR5's three processes")
    ap.add_argument("--recorded-starts", type=int, default=5, help="starts of each recorded recipe (default 5)")
    ap.add_argument("--recorded-duration", type=float, default=60.0, help="simulated seconds per recorded start")
    args = ap.parse_args()
    print(f"python {sys.version.split()[0]}, rclpy EventsExecutor, Fast DDS, "
          f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}")
    rt_in = round_trip_us(3000, other_process=False)
    rt_mp = round_trip_us(1000, other_process=True)
    step, plant_us, ctrl_us = three_nodes_in_process(6.0)
    scenario = load_scenario(SCENARIO)
    with tempfile.TemporaryDirectory() as tmp:
        recorded = run_pipeline(scenario, 5.0, Path(tmp) / "bench").result
    monitored = recorded.wall_time_s / len(recorded.t) * 1e6
    mp = three_processes(8.0)
    period = 1000.0
    print("\nbare round trip (publish -> callback -> reply)")
    print(f"  one process     {rt_in:8.1f} µs")
    print(f"  two processes   {rt_mp:8.1f} µs")
    print("\nlockstep step, paper case (b), afc")
    print(f"  3 nodes, one process         {step:8.1f} µs   {period / step:5.2f}x real time   "
          f"{step / rt_in:4.1f}x the in-process round trip (target <= 3)")
    print(f"    of which plant step {plant_us:.1f} µs, controller update {ctrl_us:.1f} µs, "
          f"messaging and callbacks {step - plant_us - ctrl_us:.1f} µs")
    print(f"  + recorder (the run tool)    {monitored:8.1f} µs   {period / monitored:5.2f}x real time   "
          f"{monitored / rt_in:4.1f}x the in-process round trip (target <= 4)")
    print(f"  3 processes                  {mp:8.1f} µs   {period / mp:5.2f}x real time   "
          f"{mp / rt_mp:4.1f}x the cross-process round trip")

    one = realtime_in_process(8.0)
    print("\nreal time in one process (python -m afc_ros.run --mode realtime, recorded), 8 s")
    print(f"  sim s per wall s {one['rtf']:.3f}; held commands {100 * one['held']:.1f} %; max |e| after 2 s "
          f"{one['max_e']:.4f} rad")
    print(f"\nreal time, 3 processes as the README starts them (config/realtime.yaml over paper case b), "
          f"{args.rt_duration:g} s, {args.starts} starts each")
    print("  targets: held <= 1 % with priority on a quiet machine, <= 3 % beside a busy core; no trip; "
          "max |e| after 2 s <= 0.02 rad; without priority: reported")
    with tempfile.TemporaryDirectory() as tmp:
        normal = Path(tmp) / "normal.yaml"
        normal.write_text(NORMAL)
        cases = [(True, False, False, "thread_priority 50 (config/realtime.yaml), quiet", 0.01),
                 (True, True, False, "thread_priority 50, beside a busy core", 0.03),
                 (False, False, False, "normal scheduling (thread_priority 0), quiet", None),
                 (False, True, False, "normal scheduling, beside a busy core", None),
                 (True, False, True, "thread_priority 50, quiet, third-party listener on /joint_states, /reference, "
                                     "/clock, /diagnostics", 0.01)]
        for priority, busy, listen_all, who, held_target in cases:
            print(f"  {who}")
            with BusyCore(busy):
                for i in range(args.starts):
                    rt = three_processes_realtime(args.rt_duration, listen_all, () if priority else (str(normal),))
                    ok = held_target is None or (rt["held"] <= held_target and rt["trips"] == "0"
                                                 and rt["max_e"] <= 0.02)
                    verdict = "reported" if held_target is None else ("met     " if ok else "NOT met ")
                    print(f"    start {i + 1}: {verdict} sim s per wall s {rt['rtf']:.3f}; held "
                          f"{100 * rt['held']:4.1f} % of {rt['steps']} steps, {rt['late']} late; controller update "
                          f"{rt['update_us']:.0f} µs mean; trips {rt['trips']}; "
                          f"max |e| after 2 s {rt['max_e']:.4f} rad")
        print(f"\nreal time, 3 processes, the UR5 (config/scenarios/ur5.yaml + config/realtime.yaml; afc per joint, "
              f"Pinocchio plant), {args.rt_duration:g} s, {args.ur5_starts} starts each; the paper's held targets, "
              "no trip, max |e| after 2 s <= 0.05 rad (offline: 0.037, at the payload)")
        for busy in (False, True):
            print(f"  thread_priority 50, {'beside a busy core' if busy else 'quiet'}")
            with BusyCore(busy):
                for i in range(args.ur5_starts):
                    rt = three_processes_realtime(args.rt_duration, False, (), UR5)
                    ok = rt["held"] <= (0.03 if busy else 0.01) and rt["trips"] == "0" and rt["max_e"] <= 0.05
                    print(f"    start {i + 1}: {'met     ' if ok else 'NOT met '} sim s per wall s {rt['rtf']:.3f}; "
                          f"held {100 * rt['held']:4.1f} % of {rt['steps']} steps, {rt['late']} late; controller "
                          f"update {rt['update_us']:.0f} µs mean; trips {rt['trips']}; max |e| after 2 s "
                          f"{rt['max_e']:.4f} rad")
        print(f"\nrecorded recipes (recorder_node + the three, config/record.yaml), {args.recorded_duration:g} s each "
              "(targets: 0 lost, complete from t = 0; lockstep >= 1x real time on a quiet machine, beside a busy core "
              "reported)")
        for realtime, busy in ((False, False), (False, True), (True, True)):
            print(f"  {'real time (config/realtime.yaml)' if realtime else 'lockstep'}, "
                  f"{'beside a busy core' if busy else 'quiet'}")
            with BusyCore(busy):
                for i in range(args.recorded_starts):
                    r = recorded_processes(args.recorded_duration, realtime, Path(tmp))
                    ok = r["lost"] == 0 and r["complete"] and r["code"] == 0 and (realtime or busy or r["rtf"] >= 1.0)
                    print(f"    start {i + 1}: {'met    ' if ok else 'NOT met'} lost {r['lost']}; bag complete "
                          f"{r['complete']} ({r['span'][0]:.3f}-{r['span'][1]:.3f} s); recorder exit {r['code']}; "
                          f"sim s per wall s {r['rtf']:.3f}; the plant waited {r['waited']:.2f} s for acknowledgements")


if __name__ == "__main__":
    main()
