"""``python -m afc_ros.bag info BAG`` / ``python -m afc_ros.bag recover BAG``.

``info`` prints what ``ros2 bag info`` prints, in its layout (files, size, duration, start and
end, messages, topics with type, count and serialization format), plus what the recorder
saw each topic cover (first and last time, gaps: afc_ros.bag.coverage) and the custom data.
``recover`` makes the bag of a killed recorder readable again (see ``reader.recover``).
Exit status 0, or 2 with one line naming the bag.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Optional, Sequence

from . import coverage, frames, reader
from ..configuration.schema import parse_held_joints


def _seconds(ns: int) -> str:
    """Exact decimal seconds of an integer nanosecond count (no float rounding)."""
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def _date(ns: int) -> str:
    """``ros2 bag info``'s form: local date and time with nanoseconds, then the seconds."""
    stamp = time.strftime("%b %e %Y %H:%M:%S", time.localtime(ns // 1_000_000_000))
    return f"{stamp}.{ns % 1_000_000_000:09d} ({_seconds(ns)})"


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024
    return ""


def _losses(doc) -> str:
    """``; LOST 3, 1 not written`` from the recorder's counts, '' when none."""
    lost, unwritten = int(doc.get("lost", 0)), int(doc.get("received", 0)) - int(doc.get("written", 0))
    parts = [f"LOST {lost}"] * bool(lost) + [f"{unwritten} not written"] * bool(unwritten)
    return "; " + ", ".join(parts) if parts else ""


def info(bag: Path) -> str:
    """What ``ros2 bag info`` prints for the bag (plus its custom data)."""
    with reader.BagReader(bag) as recorded:
        topics, path, meta, custom = recorded.topics, recorded.path, recorded.metadata or {}, dict(recorded.custom_data)
        start, end = recorded.start_ns or 0, recorded.end_ns or 0
    lines = [
        f"Files:             {path.name}",
        f"Bag size:          {_size(path.stat().st_size)}",
        "Storage id:        mcap",
        f"ROS Distro:        {meta.get('ros_distro', 'unknown')}",
        f"Duration:          {_seconds(end - start)}s",
        f"Start:             {_date(start)}",
        f"End:               {_date(end)}",
        f"Messages:          {sum(t.message_count for t in topics.values())}",
    ]
    entries = [f"Topic: {t.name} | Type: {t.type} | Count: {t.message_count} | Serialization Format: cdr"
               for t in topics.values()]
    lines += [("Topic information: " if i == 0 else " " * 19) + e for i, e in enumerate(entries)]
    covered = coverage.from_json(custom.pop("coverage")) if "coverage" in custom else {}
    if covered:
        width = max(len(name) for name in covered)
        lines += [("Coverage:          " if i == 0 else " " * 19) + f"{name:<{width}}  {coverage.describe(doc)}"
                  + _losses(doc) for i, (name, doc) in enumerate(covered.items())]
    if custom:
        lines.append("Custom data:       " + ", ".join(f"{k}={v}" for k, v in custom.items()))
    return "\n".join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m afc_ros.bag", description="Inspect, recover or draw an afc_ros bag.")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="what ros2 bag info shows").add_argument("bag", type=Path)
    sub.add_parser("recover", help="rewrite the bag of a killed recorder up to its last chunk").add_argument(
        "bag", type=Path)
    frames_cmd = sub.add_parser("frames", help="write <bag>/frames.mcap: the arm's link frames (/tf, /tf_static) "
                                "and URDF for Foxglove's 3D panel, from the bag's robot_description and joint states")
    frames_cmd.add_argument("bag", type=Path)
    frames_cmd.add_argument("--held", default="", metavar="'name=position, ...'",
                            help="positions of joints the states do not carry (the plant's held_joints)")
    args = p.parse_args(argv)
    try:
        if args.command == "info":
            print(info(args.bag))
            return 0
        if args.command == "frames":
            print(frames.write_frames(args.bag, parse_held_joints(args.held)))
            return 0
        r = reader.recover(args.bag)
    except (reader.BagError, OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if r.complete:
        print(f"{r.bag}: complete, {r.messages} messages; nothing to recover")
    else:
        print(f"{r.bag}: recovered {r.messages} messages ("
              + ", ".join(f"{n}: {c}" for n, c in r.topics.items())
              + f"); reading stopped at: {r.stopped_at}; the unfinished file is kept as {r.original.name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
