"""Speed of the numerical core, both implementations side by side in one run (not a test).

Prints, for the paper's 81-rule, 2-joint controller and each implementation (``reference``:
the readable numpy code; ``compiled``: the numba kernels):
* the latency of one controller ``update`` inside a real closed loop (median, p99, max) and
  of one plant period (10 RK4 sub-steps, case-b disturbance), and their ratios;
* whole 20 s scenarios offline (20 000 ticks) as multiples of real time;
* the compiled update at 81, 243 and 729 rules (3 and 4 joints' grids) against the 1 ms period;
* the arms from their URDF (planar3, ur5, panda, so101): the update of each scenario's law and
  the plant period (the URDF plant kernel over the arm's tree) at the scenario's sub-steps, and
  20 s offline as multiples of real time;
* ``afc_ros.sim``'s start-up on ur5: its wall time as a user runs it (a fresh process) beyond
  the run's own loop, and where it goes (imports, the kernels from the cache, the figures);
* its targets, met or not.

Ratios are what to compare across machines (this kind of machine varies 4-5x in speed).

Usage: python benchmarks/bench_core.py [--duration 20]
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from afc_ros.configuration.build import build_controller, build_plant, run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.core import compiled
from afc_ros.core.compiled import CompiledAdaptiveFuzzyController
from afc_ros.core.controller import AfcParams
from afc_ros.core.fuzzy import FuzzyBasis
from afc_ros.core.laws import IMPLEMENTATIONS
from afc_ros.core.metrics import tracking_metrics
from afc_ros.core.reference import ReferenceSample
from afc_ros.results.plots import own_cpus, write_figures

SCENARIOS = Path(__file__).resolve().parents[1] / "config" / "scenarios"
SUB = {name: load_scenario(SCENARIOS / f"{name}.yaml").plant.substeps for name in ("planar3", "ur5", "panda", "so101")}


def stats(samples_ns) -> dict:
    us = np.asarray(samples_ns) / 1e3
    return {"median": float(np.median(us)), "p99": float(np.percentile(us, 99)), "max": float(us.max())}


def fmt(s: dict) -> str:
    return f"median {s['median']:7.1f} µs   p99 {s['p99']:7.1f} µs   max {s['max']:8.1f} µs"


def timed_loop(scenario, implementation: str, duration: float, record: bool = True) -> tuple[dict, dict]:
    """The closed loop of afc_ros.core.simulate with each update and plant period timed;
    ``record`` as the update's (False: without the analysis-only internals, as a node's ticks
    that publish no ~/state)."""
    controller = replace(scenario.controller, implementation=implementation)
    plant_config = replace(scenario.plant, implementation=implementation)
    plant, ctrl, ref = build_plant(plant_config), build_controller(controller), scenario.reference.shape
    x, dt = plant_config.x0, scenario.control_period
    t_update, t_plant = [], []
    clock = time.perf_counter_ns
    for k in range(int(round(duration / dt))):
        t = k * dt
        r = ref.sample(t)
        a = clock()
        u = ctrl.update(t, x, r, record=record).effort
        b = clock()
        x = plant.step(t, x, u)
        t_update.append(b - a)
        t_plant.append(clock() - b)
    return stats(t_update), stats(t_plant)


def scaling(n_joints: int, sets: int, repeats: int = 3000) -> float:
    """Median µs of one compiled update with ``sets`` memberships on each of 2·n_joints inputs,
    tracking q_d = sin t on every joint with a small error (as in a run, where the projection
    rarely has to clip a rule)."""
    basis = FuzzyBasis.uniform(2 * n_joints, np.linspace(-1.25, 1.25, sets), 0.5)
    m = n_joints
    params = AfcParams(lam=(30.0,) * m, k0=(5.0,) * m, xi_f_bar=(0.2,) * m, xi_g_bar=(0.2,) * (m * m))
    law = CompiledAdaptiveFuzzyController(params, basis, 1e-3)
    rng = np.random.default_rng(0)
    samples = []
    for k in range(repeats):
        t = k * 1e-3
        ref = ReferenceSample((np.sin(t),) * m, (np.cos(t),) * m, (-np.sin(t),) * m)
        x = np.repeat([np.sin(t), np.cos(t)], m).reshape(2, m).T.ravel() + rng.normal(0.0, 0.01, 2 * m)
        t0 = time.perf_counter_ns()
        law.update(t, x, ref, record=False)
        samples.append(time.perf_counter_ns() - t0)
    return float(np.median(samples)) / 1e3


def startup(scenario: Path, duration: float) -> dict:
    """Seconds of ``python -m afc_ros.sim SCENARIO --duration D`` beyond its loop (the loop's
    own wall time is in its metrics.json), and three parts of them, each in a fresh process
    or measured directly: importing afc_ros.sim, the kernels' readiness (from the cache), the
    run's figures."""
    def fresh(*args: str) -> float:
        start = time.perf_counter()
        subprocess.run([sys.executable, *args], check=True, capture_output=True)
        return time.perf_counter() - start

    with tempfile.TemporaryDirectory() as out:
        wall = fresh("-m", "afc_ros.sim", str(scenario), "--duration", str(duration), "--out", out)
        loop = json.loads((Path(out) / "metrics.json").read_text())["wall_time_s"]
        imports = fresh("-c", "import afc_ros.sim")
        ready = fresh("-c", "from afc_ros.core import compiled; compiled.ready()") - \
            fresh("-c", "import afc_ros.core.compiled")
        loaded = load_scenario(scenario)
        result = run_offline(loaded, loaded.controller.controller_type, duration)
        start = time.perf_counter()
        write_figures([(loaded.controller.controller_type, result)], Path(out) / "again", "bench",
                      loaded.plant.joint_names, own_cpus())  # as afc_ros.sim draws them
        figures = time.perf_counter() - start
    return {"beyond": wall - loop, "imports": imports, "ready": ready, "figures": figures}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=20.0)
    args = ap.parse_args()
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.processor() or platform.machine()}")
    ready = compiled.ready()
    print(ready.describe())
    a, b = load_scenario(SCENARIOS / "paper_a.yaml"), load_scenario(SCENARIOS / "paper_b.yaml")
    period_us = b.control_period * 1e6

    loops = {impl: timed_loop(b, impl, min(args.duration, 10.0)) for impl in IMPLEMENTATIONS}
    print("\nper tick, afc (81 rules) in the case-b closed loop")
    for impl in IMPLEMENTATIONS:
        update, plant = loops[impl]
        print(f"  {impl:9s} update {fmt(update)}")
        print(f"  {'':9s} plant  {fmt(plant)}   (10 RK4 sub-steps)")
    update_ratio = loops["reference"][0]["median"] / loops["compiled"][0]["median"]
    plant_ratio = loops["reference"][1]["median"] / loops["compiled"][1]["median"]
    print(f"  compiled: update {update_ratio:.1f}x, plant period {plant_ratio:.1f}x faster (medians); "
          f"update = {loops['compiled'][0]['median'] / period_us:.1%} of the {period_us:.0f} µs period")
    lean = {impl: timed_loop(b, impl, min(args.duration, 10.0), record=False)[0] for impl in IMPLEMENTATIONS}
    lean_ratio = lean["reference"]["median"] / lean["compiled"]["median"]
    print(f"  without the analysis internals (record=False): reference {lean['reference']['median']:.1f} µs, "
          f"compiled {lean['compiled']['median']:.1f} µs, {lean_ratio:.1f}x")

    print(f"\nwhole scenarios offline, {args.duration:g} s simulated (x = faster than real time)")
    rtf = {}
    for scenario in (a, b):
        for kind in ("afc", "pd", "ct"):
            row = []
            for impl in IMPLEMENTATIONS:
                if impl == "reference" and kind != "afc":
                    continue
                r = run_offline(scenario, kind, args.duration, implementation=impl)
                rtf[(scenario.name, kind, impl)] = args.duration / r.wall_time_s
                row.append(f"{impl} {r.wall_time_s:6.2f} s = {args.duration / r.wall_time_s:6.1f}x")
            print(f"  {scenario.name} {kind:>3}:  " + "   ".join(row))

    print("\ncompiled update against the rule base (median, record=False)")
    table = [(2, 3, 81), (2, 4, 256), (2, 5, 625), (3, 3, 729)]
    cost = {}
    for m, sets, rules in table:
        cost[rules] = scaling(m, sets)
        print(f"  {m} joints x {sets} sets per input = {rules:4d} rules: {cost[rules]:7.1f} µs "
              f"({cost[rules] / period_us:.1%} of the period)")

    print("\narms from their URDF: per tick in the scenario's closed loop (compiled: the laws' kernels, the URDF plant "
          "kernel)")
    arms, rms = {}, {}
    for name in ("planar3", "ur5", "panda", "so101"):
        scenario = load_scenario(SCENARIOS / f"{name}.yaml")
        update, plant = timed_loop(scenario, "compiled", 5.0, record=False)
        arms[name] = (update, plant)
        m, structure = len(scenario.plant.joint_names), "per joint" if scenario.controller.residual else "full grid"
        print(f"  {name:8s} {m} joints, afc {structure:9s} update {fmt(update)}")
        print(f"  {'':8s} {scenario.plant.substeps:2d} RK4 sub-steps       plant  {fmt(plant)}")
        for kind in ("afc", "pd", "ct"):
            r = run_offline(scenario, kind, args.duration)
            rtf[(name, kind, "compiled")] = args.duration / r.wall_time_s
            rms[(name, kind)] = (np.full(r.q.shape[1], np.inf) if r.diverged else  # stopped at a limit: lost
                                 np.asarray(tracking_metrics(r.t, r.q, r.dq, r.qd, r.dqd, r.u)["rms_error_last_half"]))
        print(f"  {'':8s} {args.duration:g} s offline: " + ", ".join(
            f"{kind} {rtf[(name, kind, 'compiled')]:.1f}x" for kind in ("afc", "pd", "ct")))

    up = startup(SCENARIOS / "ur5.yaml", args.duration)
    print(f"\nafc_ros.sim ur5 --duration {args.duration:g}: {up['beyond']:.1f} s beyond the run's loop; of them "
          f"importing {up['imports']:.1f} s, the kernels from the cache {up['ready']:.1f} s, the figures "
          f"{up['figures']:.1f} s, the rest (the scenario, building the laws, metrics) "
          f"{up['beyond'] - up['imports'] - up['ready'] - up['figures']:.1f} s")

    print("\ntargets")
    checks = [
        ("controller update >= 15x the reference", update_ratio >= 15.0, f"{update_ratio:.1f}x"),
        ("plant period >= 15x the reference", plant_ratio >= 15.0, f"{plant_ratio:.1f}x"),
        ("paper_b afc offline >= 20x real time", rtf[("paper_b", "afc", "compiled")] >= 20.0,
         f"{rtf[('paper_b', 'afc', 'compiled')]:.1f}x"),
        ("729 rules <= 100 µs per update", cost[729] <= 100.0, f"{cost[729]:.1f} µs"),
        ("afc update <= 50 µs at 7 joints (panda, per joint)", arms["panda"][0]["median"] <= 50.0,
         f"{arms['panda'][0]['median']:.1f} µs"),
        *((f"{name}: afc's last-half RMS <= pd's and ct's on every joint (20 % model error, load unknown)",
           bool(np.all(rms[(name, "afc")] <= np.minimum(rms[(name, "pd")], rms[(name, "ct")]))),
           "worst ratio to the better baseline "
           f"{float(np.max(rms[(name, 'afc')] / np.minimum(rms[(name, 'pd')], rms[(name, 'ct')]))):.2f}")
          for name in ("ur5", "panda")),
        *((f"plant period <= 100 µs ({name}, {SUB[name]} sub-steps)", arms[name][1]["median"] <= 100.0,
           f"{arms[name][1]['median']:.1f} µs") for name in ("ur5", "panda", "so101", "planar3")),
        ("afc_ros.sim start-up <= 3 s beyond the run (ur5)", up["beyond"] <= 3.0, f"{up['beyond']:.1f} s"),
    ]
    for what, ok, value in checks:
        print(f"  {'met    ' if ok else 'NOT met'}  {what}: {value}")


if __name__ == "__main__":
    main()
