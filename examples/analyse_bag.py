"""Record a run of the ROS pipeline to a bag, then read the bag back and analyse it.

    .venv/bin/python examples/analyse_bag.py [BAG_DIR]

Without an argument it records 3 s of case (b) into a temporary directory first (the plant,
controller, reference and recorder nodes in this process, real DDS, lockstep).  A bag from
``make run`` or ``recorder_node`` works the same.  ``python -m afc_ros.analyze`` is this with
figures and ``metrics.json``.
"""

import sys
import tempfile
from pathlib import Path

from afc_ros.configuration.files import load_scenario
from afc_ros.nodes.pipeline import run_pipeline
from afc_ros.results.analysis import BagRun

if len(sys.argv) > 1:
    bag = Path(sys.argv[1])
else:
    bag = Path(tempfile.mkdtemp()) / "paper_b_afc"
    scenario = load_scenario(Path(__file__).resolve().parents[1] / "config" / "scenarios" / "paper_b.yaml")
    run_pipeline(scenario, 3.0, bag)  # returns this same analysis; read back below as for any bag

analysis = BagRun(bag).analysis()
c = analysis.completeness
print(f"{bag}: states from {c.first_s:g} to {c.last_s:g} s, " + ("complete" if c.complete else c.describe()))
m = analysis.metrics
print(f"{m['controller']} on {m['scenario']}, {len(analysis.result.t)} states")
for joint, rms, peak in zip(m["joint_names"], m["rms_error_last_half"], m["max_effort"]):
    print(f"  {joint}: RMS error over the last half {rms:.2e} rad, peak effort {peak:.1f} N m")
