"""A small study: every law of a study file over a few random draws, on a local Dask cluster.

    .venv/bin/python examples/small_study.py [STUDY.yaml] [RUNS]

``python -m afc_ros.study`` is this with every option (doc/studies.md).  The results table
(``results.sqlite``) keeps every finished run: run it again and only missing runs run.
"""

import sys
import tempfile
from pathlib import Path

from afc_ros.study.engine import run_study
from afc_ros.study.report import write_report
from afc_ros.study.spec import load_study
from afc_ros.study.store import read_rows

STUDIES = Path(__file__).resolve().parents[1] / "config" / "studies"


def main() -> None:
    study = load_study(sys.argv[1] if len(sys.argv) > 1 else STUDIES / "paper_b_robustness.yaml")
    out = Path(tempfile.mkdtemp()) / study.name
    if run_study(study, out, runs=int(sys.argv[2]) if len(sys.argv) > 2 else 4, workers=2) != 0:
        sys.exit("some runs failed: run again for them")
    _, rows = read_rows(out)
    for law in study.laws:
        mine = [r for r in rows if r["law"] == law]
        print(f"{law}: {sum(bool(r['tracked']) for r in mine)} of {len(mine)} runs tracked")
    print(f"report: {write_report(out)}")


if __name__ == "__main__":  # the cluster's worker processes import this file: they must not run it
    main()
