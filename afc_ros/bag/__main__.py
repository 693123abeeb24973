"""``python -m afc_ros.bag info BAG`` / ``python -m afc_ros.bag recover BAG``.

``info`` prints what ``ros2 bag info`` prints (files, duration, start, messages, topics with
type, count and serialization format).  ``recover`` makes the bag of a killed recorder
readable again (see ``reader.recover``).  Exit status 0, or 2 with one line naming the bag.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Optional, Sequence

from . import reader


def info(bag: Path) -> str:
    topics = reader.topics(bag)
    path = reader.mcap_file(bag)
    meta = reader.read_metadata(bag) if bag.is_dir() else None
    stats = meta or {}
    start = stats.get("starting_time", {}).get("nanoseconds_since_epoch", 0)
    duration = stats.get("duration", {}).get("nanoseconds", 0)
    lines = [
        f"Files:             {path.name}",
        f"Bag size:          {path.stat().st_size / 1024:.1f} KiB",
        "Storage id:        mcap",
        f"ROS distro:        {stats.get('ros_distro', '?')}",
        f"Duration:          {duration / 1e9:.9f}s",
        f"Start:             {start / 1e9:.9f}s (ns since epoch {start})",
        f"Messages:          {sum(t.message_count for t in topics.values())}",
        "Topic information:",
    ]
    lines += [f"  Topic: {t.name} | Type: {t.type} | Count: {t.message_count} | Serialization Format: cdr"
              for t in topics.values()]
    custom = reader.custom_data(bag)
    if custom:
        lines.append("Custom data:       " + ", ".join(f"{k}={v}" for k, v in custom.items()))
    return "\n".join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m afc_ros.bag", description="Inspect or recover an afc_ros bag.")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="what ros2 bag info shows").add_argument("bag", type=Path)
    sub.add_parser("recover", help="rewrite the bag of a killed recorder up to its last chunk").add_argument(
        "bag", type=Path)
    args = p.parse_args(argv)
    try:
        if args.command == "info":
            print(info(args.bag))
            return 0
        r = reader.recover(args.bag)
    except (reader.BagError, OSError) as exc:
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
