"""Tracking behind the robot interface profiles, in one run on this machine (not a test).

Prints, for 20 s runs (last-half RMS per joint):
* case (b) with the paper's gains and the tuned ones (afc as shipped, with [C15] alone, with
  [C16], with [C15] at delay_margin 0.75) and exact-model ct, behind ideal, encoder_1khz and
  encoder_500hz; ur5 behind franka and ur_direct_torque; panda behind franka (afc, pd, ct);
* the same case (b) afc run behind encoder_1khz through the ROS pipeline in lockstep: its
  samples against the offline run's;
* the real-arm targets: case (b) behind encoder_1khz tracks (no divergence, RMS within 2x of the
  ideal interface's: met or not, per variant), the tuned gains against ct on each profile and
  variant, ur5 and panda: afc <= pd and <= ct on every joint;
* the speed of a study's run behind encoder_1khz (whole-loop kernel) against the ideal one.

Usage: python benchmarks/bench_interface.py [--skip-urdf] [--skip-ros]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from afc_ros.configuration.build import build_controller, build_plant, run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.core.compiled import run_whole
from afc_ros.core.metrics import tracking_metrics

ROOT = Path(__file__).resolve().parents[1]
DURATION = 20.0
VARIANTS = {"shipped": {}, "[C15] alone": {"afc.predict": False}, "[C16]": {"afc.predict": True},
            "[C15] alone, c 0.75": {"afc.predict": False, "afc.delay_margin": 0.75}}


def scenario(name: str, profile: str, **controller):
    s = load_scenario(ROOT / "config" / "scenarios" / f"{name}.yaml",
                      layers=[ROOT / "config" / "interfaces" / f"{profile}.yaml"])
    return s.with_params("controller_node", controller) if controller else s


def rms(result) -> np.ndarray:
    if result.diverged:
        return np.full(result.q.shape[1], np.inf)
    return np.array(tracking_metrics(result.t, result.q, result.dq, result.qd, result.dqd,
                                     result.u)["rms_error_last_half"])


def fmt(values: np.ndarray) -> str:
    return " / ".join("diverged" if not np.isfinite(v) else f"{v:.2e}" for v in values)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--skip-urdf", action="store_true", help="leave out ur5 and panda (minutes)")
    p.add_argument("--skip-ros", action="store_true", help="leave out the lockstep run through ROS")
    args = p.parse_args()
    targets = []
    print("case (b), last-half RMS joint 1 / joint 2 [rad]; afc as shipped, with [C15] alone (predict off), "
          "with [C16] (predict on), [C15] alone at delay_margin 0.75")
    profiles = ("ideal", "encoder_1khz", "encoder_500hz")
    table = {("ct", profile): rms(run_offline(scenario("paper_b", profile), "ct", DURATION)) for profile in profiles}
    for name in ("paper_b", "paper_b_tuned", "paper_b_tuned_1khz"):
        for profile in profiles:
            for variant, changes in VARIANTS.items():
                table[name, profile, variant] = rms(run_offline(scenario(name, profile, **changes), "afc", DURATION))
            print(f"  {name:18s} {profile:14s} " + "; ".join(f"{v} {fmt(table[name, profile, v])}" for v in VARIANTS)
                  + f";  ct {fmt(table['ct', profile])}")
    ideal = table["paper_b", "ideal", "shipped"]
    for variant in VARIANTS:
        got = table["paper_b", "encoder_1khz", variant]
        targets.append((f"paper_b, paper's gains, encoder_1khz ({variant}): RMS within 2x of the ideal "
                        f"interface's ({fmt(got / ideal)} x)", bool(np.all(got <= 2.0 * ideal))))
    for name in ("paper_b_tuned", "paper_b_tuned_1khz"):
        for profile in ("encoder_1khz", "encoder_500hz"):
            for variant in VARIANTS:
                got = table[name, profile, variant]
                targets.append((f"{name} beats exact-model ct on both joints behind {profile} ({variant})",
                                bool(np.all(got < table["ct", profile]))))
    if not args.skip_urdf:
        for name, profile in (("ur5", "franka"), ("ur5", "ur_direct_torque"), ("panda", "franka")):
            s = scenario(name, profile)
            got = {law: rms(run_offline(s, law, DURATION)) for law in ("afc", "pd", "ct")}
            print(f"  {name} behind {profile}: " + "; ".join(f"{law} worst {got[law].max():.2e}" for law in got))
            targets.append((f"{name} behind {profile}: afc <= pd and <= ct on every joint",
                            bool(np.all(got["afc"] <= got["pd"]) and np.all(got["afc"] <= got["ct"]))))
    if not args.skip_ros:
        from afc_ros.nodes.pipeline import run_pipeline

        s = scenario("paper_b", "encoder_1khz")
        offline = run_offline(s, "afc", DURATION)
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            ros = run_pipeline(s, DURATION, Path(tmp) / "bag").result
            wall = time.perf_counter() - start
        gap = float(np.abs(ros.x - offline.x).max()) if len(ros.t) == len(offline.t) else float("inf")
        print(f"  through ROS in lockstep behind encoder_1khz: {len(ros.t)} samples, largest gap to offline "
              f"{gap:.1e} rad, RMS {fmt(rms(ros))}, {DURATION / wall:.1f}x real time")
        targets.append(("the lockstep ROS run behind encoder_1khz equals offline (<= 1e-9)", gap <= 1e-9))
    for profile in ("ideal", "encoder_1khz"):
        s = scenario("paper_b", profile)
        best = float("inf")
        for _ in range(3):
            plant, law = build_plant(s.plant), build_controller(s.controller, "afc")
            start = time.perf_counter()
            run_whole(plant, law, s.reference.shape, s.plant.x0, DURATION, s.control_period)
            best = min(best, time.perf_counter() - start)
        print(f"  a study's run behind {profile}: {DURATION / best:.0f}x real time (whole-loop kernel)")
    print("targets:")
    for what, met in targets:
        print(f"  {'met' if met else 'NOT met'}: {what}")


if __name__ == "__main__":
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    main()
