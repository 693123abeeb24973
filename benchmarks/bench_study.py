"""Speed of studies, in one run on this machine (not a test).

Prints:
* one 20 s run per law of paper case (b), ur5 and panda, three ways: the whole-loop kernel
  (what a study runs: kernels/loop.py for the two-link arm, kernels/urdf_loop.py for a URDF
  arm), the per-tick compiled loop (afc_ros.sim) and the reference numerics (numpy; a URDF
  arm's Pinocchio); as multiples of real time;
* what a study adds per run (the run's scenario validated, the law and plant built, the
  metrics: afc_ros.study.runs.execute) on top of the kernel;
* the robustness studies (config/studies/paper_b_robustness.yaml, ur5_robustness.yaml) on 1
  and 2 workers of the embedded Dask cluster: runs per second, the scaling, and the whole
  study's time from that rate;
* its targets: >= 200x real time per core for paper_b afc, >= 100x for ur5 and panda; the
  10 002 paper_b runs in <= 10 minutes and the 1 002 ur5 runs in <= 5 minutes on 2 cores.

Usage: python benchmarks/bench_study.py [--draws 100]
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from afc_ros.configuration.build import build_controller, build_plant
from afc_ros.configuration.files import load_scenario
from afc_ros.core import compiled
from afc_ros.core.compiled import run_whole
from afc_ros.core.simulate import simulate
from afc_ros.study import engine
from afc_ros.study.runs import execute, metric_columns
from afc_ros.study.spec import base_scenario, load_study
from afc_ros.study.store import ResultStore

ROOT = Path(__file__).resolve().parents[1]
STUDIES = {name: ROOT / "config" / "studies" / f"{name}_robustness.yaml" for name in ("paper_b", "ur5")}
DURATION = 20.0


def _once(scenario, law: str, implementation: str, run) -> float:
    plant = build_plant(replace(scenario.plant, implementation=implementation))
    controller = build_controller(replace(scenario.controller, implementation=implementation), law)
    start = time.perf_counter()
    run(plant, controller, scenario.reference.shape, scenario.plant.x0, DURATION, scenario.control_period)
    return time.perf_counter() - start


def best_of(n: int, fn) -> float:
    return min(fn() for _ in range(n))


def per_run(scenario) -> dict:
    """{law: whole-loop multiple of real time} of one run of ``scenario``, each way printed."""
    print(f"one {DURATION:g} s run of {scenario.name}, best of 3 (x real time)")
    print(f"  {'law':<5}{'whole loop':>14}{'per tick':>14}{'reference':>14}")
    rtf = {}
    for law in ("afc", "pd", "ct"):
        whole = best_of(3, lambda: _once(scenario, law, "compiled", run_whole))
        tick = _once(scenario, law, "compiled", simulate)
        ref = _once(scenario, law, "reference", simulate)
        rtf[law] = DURATION / whole
        print(f"  {law:<5}{DURATION / whole:13.0f}x{DURATION / tick:13.0f}x{DURATION / ref:13.1f}x"
              f"   ({whole * 1e3:.0f} ms whole loop)")
    return rtf


def study_overhead(study) -> None:
    keys = study.keys(4)
    execute(study, keys[:1])  # the scenario read once per process
    start = time.perf_counter()
    rows = execute(study, keys)
    total = time.perf_counter() - start
    kernel = sum(r["wall_time_s"] for r in rows)
    print(f"\na study's run (execute), {len(keys)} afc runs: {total / len(keys) * 1e3:.1f} ms each, of which the "
          f"kernel {kernel / len(keys) * 1e3:.1f} ms; validation, builders and metrics "
          f"{(total - kernel) / len(keys) * 1e3:.1f} ms")


def scaling(study, draws: int) -> float:
    """The whole study's minutes on 2 workers, from the rate over ``draws`` of its draws."""
    keys = study.keys(draws)
    joints = base_scenario(study).plant.joint_names
    print(f"\n{study.name}, {len(keys)} runs ({', '.join(study.laws)} x {draws} draws), embedded Dask cluster")
    rates = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            store = ResultStore(Path(tmp), study, metric_columns(joints))
            with engine.connect(workers, None) as client:
                client.submit(execute, study, keys[:1], pure=False).result()  # workers warm
                start = time.perf_counter()
                errors = engine.run_batches(client, study, engine.batches(keys, workers), store.write)
                wall = time.perf_counter() - start
            store.close()
        assert not errors, errors
        rates[workers] = len(keys) / wall
        print(f"  {workers} worker(s): {wall:6.1f} s, {rates[workers]:5.1f} runs/s")
    total = study.runs * len(study.laws)
    full = total / rates[2]
    print(f"  scaling 1 -> 2 workers: {rates[2] / rates[1]:.2f}x; the {total}-run study at this rate: "
          f"{full / 60:.1f} min")
    return full / 60.0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--draws", type=int, default=100, help="draws of paper_b's scaling measurement (x 3 laws); "
                   "a fifth of them for ur5's")
    args = p.parse_args()
    print(f"python {platform.python_version()}, {os.cpu_count()} cores, {platform.processor() or platform.machine()}")
    print(compiled.ready().describe())
    rtf = {name: per_run(load_scenario(ROOT / "config" / "scenarios" / f"{name}.yaml"))
           for name in ("paper_b", "ur5", "panda")}
    studies = {name: load_study(path) for name, path in STUDIES.items()}
    study_overhead(replace(studies["paper_b"], laws=("afc",)))
    minutes = {"paper_b": scaling(studies["paper_b"], args.draws),
               "ur5": scaling(studies["ur5"], max(4, args.draws // 5))}
    print("\ntargets")
    checks = [("paper_b afc whole loop >= 200x real time", rtf["paper_b"]["afc"] >= 200,
               f"{rtf['paper_b']['afc']:.0f}x"),
              *((f"{name} whole loop >= 100x real time, every law", min(rtf[name].values()) >= 100,
                 ", ".join(f"{law} {v:.0f}x" for law, v in rtf[name].items())) for name in ("ur5", "panda")),
              ("10 002-run paper_b study <= 10 min on 2 workers", minutes["paper_b"] <= 10.0,
               f"{minutes['paper_b']:.1f} min"),
              ("1 002-run ur5 study <= 5 min on 2 workers", minutes["ur5"] <= 5.0, f"{minutes['ur5']:.1f} min")]
    for what, ok, value in checks:
        print(f"  {'met    ' if ok else 'NOT met'}  {what}: {value}")


if __name__ == "__main__":
    main()
