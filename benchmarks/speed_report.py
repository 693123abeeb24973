"""``make bench``: every benchmark in one run, their output kept, and doc/speed.md written from it.

Speed is a property of a machine, so the page says which one: the CPU and its cores, the
versions of what the loop runs on, the commit, and the load average before and after (a
machine busy with something else shows there).  Each benchmark prints its own figures and
targets (met or not); this script only runs them one after the other, shows their output as
it comes, and writes it down unchanged.  Compare ratios of one run, not absolute times across
machines: machines of one kind differ several times in speed.

Usage: python benchmarks/speed_report.py --out RUN_DIR [--page doc/speed.md] [--quick]
       [--args NAME="ARGS"] [NAME ...]
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import shlex
import subprocess
import sys
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import List, Sequence, Tuple

HERE = Path(__file__).resolve().parent
REPO = HERE.parent

#: (name, arguments of a full run, arguments of a --quick one): the order they run in
BENCHES: Tuple[Tuple[str, Tuple[str, ...], Tuple[str, ...]], ...] = (
    ("bench_core", (), ("--duration", "5")),
    ("bench_study", (), ("--draws", "20")),
    ("bench_bag", (), ()),
    ("bench_interface", (), ("--skip-urdf", "--skip-ros")),
    ("bench_ros", (), ("--starts", "1", "--rt-duration", "5", "--ur5-starts", "1", "--recorded-starts", "1",
                       "--recorded-duration", "10")),
)
VERSIONS = ("numpy", "numba", "scipy", "pin", "ros-jazzy-rclpy", "ros-fastrtps", "mcap", "dask", "optuna")


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> List[str]:
    """The facts a reader needs to compare these figures with theirs."""
    def ver(dist: str) -> str:
        try:
            return version(dist)
        except PackageNotFoundError:
            return "not installed"

    commit = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=REPO, capture_output=True,
                            text=True).stdout.strip() or "unknown"
    return [
        f"- CPU: {cpu_model()}, {os.cpu_count()} logical cores; {platform.system()} {platform.release()}",
        f"- Python {platform.python_version()}; " + ", ".join(f"{d} {ver(d)}" for d in VERSIONS),
        f"- NUMBA_CPU_NAME: {os.environ.get('NUMBA_CPU_NAME', 'unset (the kernels compiled for this CPU)')}",
        f"- commit {commit}",
    ]


def run_one(name: str, args: Sequence[str], log: Path) -> Tuple[int, float, str]:
    """Run one benchmark, its output to the terminal as it comes and to ``log``."""
    start = time.monotonic()
    lines = []
    with subprocess.Popen([sys.executable, str(HERE / f"{name}.py"), *args], cwd=REPO, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, bufsize=1) as p, open(log, "w") as f:
        for line in p.stdout:
            sys.stdout.write(line)
            f.write(line)
            lines.append(line)
    return p.returncode, time.monotonic() - start, "".join(lines)


def first_paragraph(name: str) -> str:
    text = (HERE / f"{name}.py").read_text()
    doc = text.split('"""', 2)[1] if text.lstrip().startswith('"""') else ""
    return " ".join(doc.split("\n\n")[0].split())


def main(argv: Sequence[str] = ()) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, required=True, help="run directory: one log per benchmark")
    p.add_argument("--page", type=Path, default=REPO / "doc" / "speed.md", help="the page to write")
    p.add_argument("--quick", action="store_true", help="short variants of the long benchmarks (minutes, not an hour)")
    p.add_argument("--args", action="append", default=[], metavar='NAME="ARGS"',
                   help="other arguments for one benchmark, e.g. bench_ros=\"--starts 3\" (the page shows them)")
    p.add_argument("names", nargs="*", help="only these benchmarks (default: all)")
    args = p.parse_args(argv or None)
    chosen = [b for b in BENCHES if not args.names or b[0] in args.names]
    given = {}
    for item in args.args:
        name, _, rest = item.partition("=")
        if name not in {b[0] for b in BENCHES}:
            p.error(f"--args {item!r}: no benchmark {name!r}")
        given[name] = tuple(shlex.split(rest))
    args.out.mkdir(parents=True, exist_ok=True)
    started = datetime.datetime.now(datetime.timezone.utc)
    load_before = os.getloadavg()
    sections, failed = [], []
    for name, full, quick in chosen:
        bench_args = given.get(name, quick if args.quick else full)
        code, seconds, output = run_one(name, bench_args, args.out / f"{name}.txt")
        if code:
            failed.append(name)
        command = " ".join(["python", f"benchmarks/{name}.py", *bench_args])
        status = "" if code == 0 else f", **exit status {code}**"
        sections += [f"## {name}", "", first_paragraph(name), "",
                     f"`{command}`: {seconds / 60:.1f} min{status}", "", "```", output.rstrip(), "```", ""]
    load_after = os.getloadavg()
    head = [
        "# Speed",
        "",
        "Written by `make bench` (benchmarks/speed_report.py): every benchmark's output as it printed it,",
        "with its targets met or not. Do not edit by hand; run `make bench` again. Compare ratios of one run,",
        "not absolute times across machines: machines of one kind differ several times in speed.",
        "",
        f"Measured {started:%Y-%m-%d %H:%M} UTC{' (--quick: short variants)' if args.quick else ''} on:",
        "",
        *machine(),
        f"- load average (1 min) {load_before[0]:.2f} before, {load_after[0]:.2f} after",
        "",
    ]
    args.page.write_text("\n".join(head + sections).rstrip() + "\n")
    print(f"\n{args.page} written; logs in {args.out}/" + (f"; FAILED: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
