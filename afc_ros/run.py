"""``python -m afc_ros.run SCENARIO.yaml --out DIR``: the ROS pipeline, all nodes in one process, recorded.

Starts recorder_node, reference_node, controller_node and plant_node (rclpy, real DDS) in
one EventsExecutor with the scenario as their ``--params-file`` and ``use_sim_time``, runs
for ``--duration`` seconds of simulated time, closes the bag, and analyses it exactly as
``python -m afc_ros.analyze`` does: ``metrics.json`` and figures next to the bag; and writes the
arm's link frames into ``<bag>/frames.mcap`` (afc_ros.bag.frames).  With
several controllers each run gets ``DIR/<controller>/`` (bag ``<scenario>_<controller>/``),
and ``DIR`` the overlaid figures and ``summary.json``.

The pipeline itself, and when it stops a run: afc_ros.nodes.pipeline.

Exit status: 0 tracked; 1 diverged, stalled, a node reported ERROR, a partial record or a run that
failed (the runs that finished are written); 2 bad arguments or files (nothing run); 130 interrupted
before any run finished.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from pathlib import Path
from typing import Optional, Sequence

from .configuration.files import DEFAULT_DURATION, load_scenario
from .configuration.schema import MODES
from .core.laws import LAW_NAMES, controllers_to_run
from .errors import ParameterError
from .results.report import write_runs
from .system.ending import exit_with


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m afc_ros.run", description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", type=Path, help="scenario file (config/scenarios/*.yaml)")
    p.add_argument("--out", type=Path, required=True, help="run directory for metrics.json and figures")
    p.add_argument("--params-file", action="append", default=[], metavar="FILE", dest="layers",
                   help="a parameter file read over the scenario, as a second --params-file in ROS "
                        "(e.g. config/realtime.yaml); repeatable, later files win")
    p.add_argument("--mode", choices=MODES, help="time mode of plant and controller (default: the files' plant mode)")
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION, help="simulated time [s] (default 20)")
    p.add_argument("--real-time-factor", type=float, default=1.0, help="realtime mode: sim s per wall s (0 = max)")
    p.add_argument("--controller", nargs="+", choices=LAW_NAMES + ("all",),
                   help="control law(s), one pipeline run each (default: the file's controller_type)")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = _parser().parse_args(argv)
    if not 0.0 < args.duration <= 1e6 or args.real_time_factor < 0.0:
        print("error: --duration must be in (0, 1e6] s and --real-time-factor >= 0", file=sys.stderr)
        return 2
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    try:  # the set-up: a bad file, argument or output directory is exit status 2, nothing run
        scenario = load_scenario(args.scenario, layers=args.layers)
        mode = args.mode or scenario.plant.mode
        joints = scenario.plant.joint_names
        kinds = controllers_to_run(args.controller, scenario.controller.controller_type)
        plan = [(kind, (args.out / kind if len(kinds) > 1 else args.out) / f"{scenario.name}_{kind}") for kind in kinds]
        taken = [str(bag) for _, bag in plan if bag.exists()]
        if taken:
            raise ValueError(f"{taken[0]} exists already: choose another --out")
    except (ParameterError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from .nodes.pipeline import run_pipeline  # rclpy and the nodes only now: --help and argument errors need no ROS

    runs, failed = [], False
    for kind, bag in plan:
        print(f"{scenario.name} / {kind}: ROS pipeline, {mode}, {args.duration:g} s -> {bag}", file=sys.stderr)
        try:
            analysis = run_pipeline(scenario, args.duration, bag, mode, args.real_time_factor, kind, progress=True)
        except ParameterError as exc:  # a node refused its parameters: the files are wrong
            print(f"error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("interrupted: the runs finished so far are written", file=sys.stderr)
            break
        except Exception:  # a failure of the run itself: say so, keep the runs that finished
            print(f"error: {scenario.name} / {kind}: the run failed", file=sys.stderr)
            traceback.print_exc()
            failed = True
            continue
        if not analysis.completeness.complete:  # the in-process recorder should never miss anything: say so, fail
            print(f"{scenario.name} / {kind}: PARTIAL record {bag}: {analysis.completeness.describe()}",
                  file=sys.stderr)
        runs.append((kind, analysis.result, analysis.metrics))
    if not runs:
        return 1 if failed else 130
    write_runs(args.out, scenario.name, joints, runs, f" (ROS, {mode})", per_kind=len(plan) > 1)  # beside its bag
    return 1 if failed or any(r.diverged or d["errors_reported"] or d["partial"] for _, r, d in runs) else 0


if __name__ == "__main__":
    exit_with(main())
