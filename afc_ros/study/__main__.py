"""``python -m afc_ros.study STUDY.yaml --out DIR``: every run of a study (laws x grid points
x draws) on a Dask cluster, into DIR/results.sqlite as runs finish, then DIR/report.md and
its figures.  Running it again runs only the runs the table lacks.

Exit status: 0 every run stored, 1 some batches failed (run again for them), 2 a bad study
file or argument, 130 interrupted (what finished is stored).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Optional, Sequence

from ..errors import StudyError
from ..system.ending import exit_with
from .spec import load_study


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m afc_ros.study", description=__doc__.split("\n\n")[0])
    p.add_argument("study", type=Path, help="study file (config/studies/*.yaml; doc/studies.md)")
    p.add_argument("--out", type=Path, required=True, help="study directory: results.sqlite, report.md, figures")
    p.add_argument("--scenario", type=Path, help="another base scenario than the file's (the same draws over "
                   "other settings, e.g. a tuned scenario beside the paper's)")
    p.add_argument("--laws", nargs="+", help="other laws than the file's (e.g. only afc)")
    p.add_argument("--runs", type=int, help="draws (default: the file's runs); every law and grid point runs each")
    p.add_argument("--workers", type=int, help="worker processes of the embedded cluster (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://host:8786, "
                   "instead of the embedded cluster")
    p.add_argument("--export", metavar="RUN_ID", help="write DIR/exported/RUN_ID.yaml, the scenario file of that "
                   "run (for afc_ros.sim and the nodes), and run nothing")
    p.add_argument("--report", action="store_true", help="only write the report of what the table holds")
    p.add_argument("--batch", type=int, default=8, help="most runs per task (default 8)")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = _parser().parse_args(argv)
    for name in ("runs", "workers", "batch"):
        value = getattr(args, name)
        if value is not None and value < 1:
            print(f"error: --{name} must be at least 1, got {value}", file=sys.stderr)
            return 2
    try:
        study = load_study(args.study, args.scenario, args.laws)
        if args.export:
            return _export(study, args.out, args.export)
        if not args.report:
            from .engine import run_study

            status = run_study(study, args.out, runs=args.runs, workers=args.workers, scheduler=args.scheduler,
                               batch=args.batch)
            if status:
                return status
        from .report import write_report

        print(f"report: {write_report(args.out)}")
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return 0


def _export(study, out: Path, run_id: str) -> int:
    from .export import export_run
    from .store import lookup

    row = lookup(out, run_id, study) if (out / "results.sqlite").exists() else None
    path = export_run(study, run_id, out, row)
    if row is None:
        print(f"note: {run_id} is not in {out / 'results.sqlite'}: the file has no measured figures", file=sys.stderr)
    print(f"{path}\n  python -m afc_ros.sim {path} --duration {study.duration:g}")
    return 0


if __name__ == "__main__":
    exit_with(main())
