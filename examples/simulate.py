"""Simulate a scenario offline (no ROS) with several laws and compare their tracking.

    .venv/bin/python examples/simulate.py [SCENARIO.yaml] [SECONDS]

The offline loop is the nodes' loop without DDS: in lockstep the ROS pipeline reproduces it
sample for sample (``python -m afc_ros.sim`` is the same with figures and ``metrics.json``).
"""

import sys
from pathlib import Path

from afc_ros.configuration.build import run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.core.metrics import tracking_metrics

SCENARIOS = Path(__file__).resolve().parents[1] / "config" / "scenarios"

scenario = load_scenario(sys.argv[1] if len(sys.argv) > 1 else SCENARIOS / "paper_b.yaml")
seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 20.0
print(f"{scenario.name}, {seconds:g} s; RMS error over the last half per joint [rad]")
for law in ("afc", "pd", "ct"):
    r = run_offline(scenario, law, seconds)  # the scenario's controller parameters, this law
    rms = tracking_metrics(r.t, r.q, r.dq, r.qd, r.dqd, r.u)["rms_error_last_half"]
    print(f"  {law:4s}", "  ".join(f"{e:.2e}" for e in rms) + ("  (diverged)" if r.diverged else ""))
