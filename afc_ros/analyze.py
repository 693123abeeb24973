"""``python -m afc_ros.analyze BAG [BAG ...] --out DIR``: metrics and figures from recorded bags.

Reads each bag with the ``mcap`` reader and the ROS 2 decoder built from the definitions
stored in it (no ROS install needed), rebuilds the per-tick samples from the recorded topics
and writes what ``python -m afc_ros.sim`` writes for a simulation: ``metrics.json``, the
figures (seed Figs 1-6; several bags overlaid) and a printed comparison table.

What is read and how: afc_ros.results.analysis.

Exit status: 0 every bag analysed and tracked, 1 a run diverged, a node reported ERROR or a
bag is a partial record, 2 a bag could not be read.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Optional, Sequence

from .errors import BagError, PartialRecord
from .results.analysis import analyze
from .results.plots import own_cpus
from .system.ending import exit_with


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m afc_ros.analyze", description=__doc__.split("\n\n")[0])
    p.add_argument("bags", type=Path, nargs="+", help="bag directories (or .mcap files)")
    p.add_argument("--out", type=Path, required=True, help="directory for metrics.json and figures")
    p.add_argument("--allow-partial", action="store_true",
                   help="analyse a bag that lacks part of its run (missing start, gaps, states without a "
                        "reference, lost messages): the metrics cover the part that is there, labelled")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = _parser().parse_args(argv)
    try:
        runs = analyze(args.bags, args.out, args.allow_partial, own_cpus())  # no ROS here: figures in workers
    except PartialRecord as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except (BagError, OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 1 if any(r.diverged or d["errors_reported"] for _, r, d in runs) else 0


if __name__ == "__main__":
    exit_with(main())
