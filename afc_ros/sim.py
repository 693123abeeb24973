"""``python -m afc_ros.sim SCENARIO.yaml``: the offline closed loop, without ROS.

Runs the scenario's plant, reference and control law(s) exactly as the ROS pipeline does in
lockstep (same parameters, same integrator, same control period), prints a metrics table
and, with ``--out DIR``, writes ``DIR/metrics.json`` and the figures.  With several
controllers each gets ``DIR/<controller>/`` and ``DIR/`` holds the overlaid figures and
``summary.json``.

Exit status: 0 all runs tracked, 1 a run diverged (reported, never a traceback),
2 bad arguments or an invalid scenario file.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Optional, Sequence

from .configuration.build import run_offline
from .configuration.files import DEFAULT_DURATION, PAPER_LITERAL_OVERRIDES, load_scenario
from .core.laws import LAW_NAMES, controllers_to_run
from .errors import ParameterError
from .results.plots import own_cpus
from .results.report import run_metrics, write_runs
from .system.ending import exit_with


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m afc_ros.sim", description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", type=Path, help="scenario file (a ROS 2 parameter file, config/scenarios/*.yaml)")
    p.add_argument("--controller", nargs="+", choices=LAW_NAMES + ("all",),
                   help="control law(s) to run (default: the file's controller_type; 'all' = "
                        + " ".join(LAW_NAMES) + ")")
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION, help="simulated time [s] (default 20)")
    p.add_argument("--out", type=Path, help="run directory for metrics.json and figures")
    p.add_argument("--params-file", action="append", default=[], metavar="FILE", dest="layers",
                   help="a parameter file read over the scenario (e.g. config/realtime.yaml's limits); repeatable")
    p.add_argument("--paper-literal", action="store_true",
                   help="the seed's parameters as printed: δ(0)=0, θ_g(0)=0, ε0=0.1, no projection, no δ floor")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = _parser().parse_args(argv)
    if not 0.0 < args.duration <= 1e6:
        print(f"error: --duration must be in (0, 1e6] s, got {args.duration:g}", file=sys.stderr)
        return 2
    overrides = {"controller_node": dict(PAPER_LITERAL_OVERRIDES)} if args.paper_literal else None
    try:
        scenario = load_scenario(args.scenario, overrides, args.layers)
    except ParameterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    kinds = controllers_to_run(args.controller, scenario.controller.controller_type)
    name = scenario.name + ("_paper_literal" if args.paper_literal else "")
    joints = scenario.plant.joint_names
    runs = []
    try:
        for kind in kinds:
            result = run_offline(scenario, kind, args.duration)
            runs.append((kind, result, run_metrics(result, controller=kind, scenario=name, duration=args.duration,
                                                   joint_names=joints)))
    except ValueError as exc:  # e.g. a plant step that differs from the control period
        print(f"error: {args.scenario}: {exc}", file=sys.stderr)
        return 2
    write_runs(args.out, name, joints, runs, cpus=own_cpus())  # no ROS, no threads: the figures in workers
    return 1 if any(r.diverged for _, r, _ in runs) else 0


if __name__ == "__main__":
    exit_with(main())
