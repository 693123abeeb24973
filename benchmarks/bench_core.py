"""Speed of the numerical core, measured in one run on this machine (not a test).

Prints, for the paper's 81-rule, 2-joint controller:
* the latency of one controller ``update`` inside a real closed loop (median, p99, max),
  and as a fraction of the 1 ms control period;
* the cost of its parts (fuzzy basis, projection) and of one plant period (10 RK4 sub-steps);
* whole 20 s scenarios (20 000 ticks, 200 000 RK4 sub-steps) as multiples of real time.

Usage: python benchmarks/bench_core.py [--duration 20]
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from afc_ros.scenario import build_controller, build_plant, build_reference, initial_state, load_scenario
from afc_ros.sim import run_offline

SCENARIOS = Path(__file__).resolve().parents[1] / "config" / "scenarios"


def percentiles(samples_ns: list[int]) -> str:
    us = np.asarray(samples_ns) / 1e3
    return f"median {np.median(us):7.1f} µs   p99 {np.percentile(us, 99):7.1f} µs   max {us.max():8.1f} µs"


def timed_loop(scenario, duration: float) -> tuple[list[int], list[int]]:
    """The closed loop of afc_ros.core.simulate with each update and plant period timed."""
    plant, ctrl, ref = build_plant(scenario.plant), build_controller(scenario.controller), build_reference(scenario.reference)
    x, dt = initial_state(scenario.plant), scenario.control_period
    t_update, t_plant = [], []
    clock = time.perf_counter_ns
    for k in range(int(round(duration / dt))):
        t = k * dt
        r = ref.sample(t)
        a = clock()
        u = ctrl.update(t, x, r).effort
        b = clock()
        x = plant.step(t, x, u)
        t_update.append(b - a)
        t_plant.append(clock() - b)
    return t_update, t_plant


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=20.0)
    args = ap.parse_args()
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.processor() or platform.machine()}")
    a, b = load_scenario(SCENARIOS / "paper_a.yaml"), load_scenario(SCENARIOS / "paper_b.yaml")

    upd, plant = timed_loop(b, args.duration)
    period_us = b.control_period * 1e6
    print(f"\ncontroller update (afc, 81 rules, in the case-b loop, {len(upd)} ticks)")
    print(f"  {percentiles(upd)}")
    print(f"  median = {np.median(upd) / 1e3 / period_us:.1%} of the {period_us:.0f} µs control period")
    print(f"plant period (10 RK4 sub-steps, case-b disturbance)\n  {percentiles(plant)}")

    ctrl = build_controller(b.controller)
    x = initial_state(b.plant)
    basis_ns, proj_ns = [], []
    from afc_ros.core.linalg import project_sym_part

    for _ in range(5000):
        t0 = time.perf_counter_ns()
        ctrl.basis(x)
        t1 = time.perf_counter_ns()
        project_sym_part(ctrl.state.theta[2:], 2, 0.05)
        basis_ns.append(t1 - t0)
        proj_ns.append(time.perf_counter_ns() - t1)
    print(f"fuzzy basis ξ(x), 81 rules\n  {percentiles(basis_ns)}")
    print(f"projection check, nothing to clip\n  {percentiles(proj_ns)}")

    print(f"\nwhole scenarios, {args.duration:g} s simulated (x = faster than real time)")
    for scenario in (a, b):
        for kind in ("afc", "pd", "ct"):
            r = run_offline(scenario, kind, args.duration)
            print(f"  {scenario.name} {kind:>3}: wall {r.wall_time_s:6.2f} s   {args.duration / r.wall_time_s:6.1f}x real time")


if __name__ == "__main__":
    main()
