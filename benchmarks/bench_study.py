"""Speed of studies, in one run on this machine (not a test).

Prints:
* one 20 s run of paper case (b) per law, three ways: the whole-loop kernel (what a study
  runs), the per-tick compiled loop (afc_ros.sim) and, for afc, the numpy reference; as
  multiples of real time;
* what a study adds per run (the run's scenario validated, the law and plant built, the
  metrics: afc_ros.study.runs.execute) on top of the kernel;
* the robustness study (config/studies/paper_b_robustness.yaml) on 1 and 2 workers of the
  embedded Dask cluster: runs per second, the scaling, and the 10 002-run study's time from
  that rate;
* its targets: >= 200x real time per core for paper_b afc; the 10 002 runs in
  <= 10 minutes on 2 cores.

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
from afc_ros.study.spec import load_study
from afc_ros.study.store import ResultStore

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "config" / "studies" / "paper_b_robustness.yaml"
DURATION = 20.0


def _once(scenario, law: str, implementation: str, run) -> float:
    plant = build_plant(replace(scenario.plant, implementation=implementation))
    controller = build_controller(replace(scenario.controller, implementation=implementation), law)
    start = time.perf_counter()
    run(plant, controller, scenario.reference.shape, scenario.plant.x0, DURATION, scenario.control_period)
    return time.perf_counter() - start


def best_of(n: int, fn) -> float:
    return min(fn() for _ in range(n))


def per_run(scenario) -> float:
    print(f"one {DURATION:g} s run of paper case (b), best of 3 (x real time)")
    print(f"  {'law':<5}{'whole loop':>14}{'per tick':>14}{'reference':>14}")
    afc_whole = 0.0
    for law in ("afc", "pd", "ct"):
        whole = best_of(3, lambda: _once(scenario, law, "compiled", run_whole))
        tick = _once(scenario, law, "compiled", simulate)
        ref = _once(scenario, law, "reference", simulate)
        afc_whole = whole if law == "afc" else afc_whole
        print(f"  {law:<5}{DURATION / whole:13.0f}x{DURATION / tick:13.0f}x{DURATION / ref:13.1f}x"
              f"   ({whole * 1e3:.0f} ms whole loop)")
    return DURATION / afc_whole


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
    keys = study.keys(draws)
    print(f"\nthe robustness study, {len(keys)} runs (afc, pd, ct x {draws} draws), embedded Dask cluster")
    rates = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            store = ResultStore(Path(tmp), study, metric_columns(("joint1", "joint2")))
            with engine.connect(workers, None) as client:
                client.submit(execute, study, keys[:1], pure=False).result()  # workers warm
                start = time.perf_counter()
                errors = engine.run_batches(client, study, engine.batches(keys, workers), store.write)
                wall = time.perf_counter() - start
            store.close()
        assert not errors, errors
        rates[workers] = len(keys) / wall
        print(f"  {workers} worker(s): {wall:6.1f} s, {rates[workers]:5.1f} runs/s")
    full = 3334 * 3 / rates[2]
    print(f"  scaling 1 -> 2 workers: {rates[2] / rates[1]:.2f}x; the 10 002-run study at this rate: "
          f"{full / 60:.1f} min")
    return full


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--draws", type=int, default=100, help="draws of the scaling measurement (x 3 laws)")
    args = p.parse_args()
    print(f"python {platform.python_version()}, {os.cpu_count()} cores, {platform.processor() or platform.machine()}")
    print(compiled.ready().describe())
    scenario = load_scenario(ROOT / "config" / "scenarios" / "paper_b.yaml")
    study = load_study(STUDY)
    rtf = per_run(scenario)
    study_overhead(replace(study, laws=("afc",)))
    full = scaling(study, args.draws)
    print("\ntargets")
    print(f"  paper_b afc whole loop >= 200x real time: {rtf:.0f}x  {'met' if rtf >= 200 else 'NOT met'}")
    print(f"  10 002-run robustness study <= 10 min on 2 workers: {full / 60:.1f} min  "
          f"{'met' if full <= 600 else 'NOT met'}")


if __name__ == "__main__":
    main()
