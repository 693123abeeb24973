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
from .spec import base_scenario, load_study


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
            status = _run(study, args)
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


def _run(study, args) -> int:
    from . import engine
    from .runs import metric_columns
    from .store import ResultStore

    joints = base_scenario(study).plant.joint_names
    store = ResultStore(args.out, study, metric_columns(joints))
    keys = study.keys(args.runs)
    done = store.done()
    todo = [k for k in keys if k.run_id not in done]
    print(f"{study.name}: {len(keys)} runs ({', '.join(study.laws)} x {len(study.grid_points)} grid point(s) x "
          f"{len(keys) // (len(study.laws) * len(study.grid_points))} draws), {len(keys) - len(todo)} stored, "
          f"{len(todo)} to run; results in {store.path}", file=sys.stderr)
    if not todo:
        store.close()
        return 0
    progress = engine.Progress(len(keys), len(keys) - len(todo))

    def on_rows(rows: list) -> None:
        store.write(rows)
        progress.update(rows)

    try:
        with engine.connect(args.workers, args.scheduler) as client:
            workers = max(len(client.scheduler_info()["workers"]), 1)
            errors = engine.run_batches(client, study, engine.batches(todo, workers, args.batch), on_rows)
    except (OSError, TimeoutError) as exc:  # the scheduler cannot be reached
        raise StudyError(f"--scheduler {args.scheduler}: cannot connect: {exc}" if args.scheduler else
                         f"cannot start the local cluster: {exc}") from None
    except KeyboardInterrupt:
        progress.close()
        print(f"interrupted: {progress.done} of {len(keys)} runs stored in {store.path}; run the same command "
              "again for the rest", file=sys.stderr)
        return 130
    finally:
        store.close()
    progress.close()
    for error in errors:
        print(f"error: {error}", file=sys.stderr)
    if errors:
        print(f"{len(errors)} batch(es) failed; run again for their runs", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
