"""Speed of the bag library, measured in one run on this machine (not a test).

Prints, for the messages of a real pipeline run (a 2 s lockstep bag of case b, recorded first):
* writing: µs per message and messages per second with zstd, lz4 and no compression, the
  compressed size, and the headroom against the pipeline's ~5000 messages per second;
* reading back raw and decoded (mcap_ros2), µs per message;
* recovering the file cut at half its length.

Usage: python benchmarks/bench_bag.py
"""

from __future__ import annotations

import os
import random
import shutil
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("ROS_DOMAIN_ID", str(random.Random(os.getpid()).randint(120, 200)))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from afc_ros.bag import reader  # noqa: E402
from afc_ros.bag.writer import BagWriter  # noqa: E402
from afc_ros.configuration.files import load_scenario  # noqa: E402
from afc_ros.nodes.pipeline import run_pipeline  # noqa: E402
SCENARIO = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "paper_b.yaml"
PIPELINE_RATE = 5000.0  # messages per simulated second recorded by the main job (six topics)


def rewrite(messages, topics, path: Path, compression: str) -> float:
    """Seconds to write ``messages`` into a new bag with ``compression``."""
    start = time.perf_counter()
    w = BagWriter(path, compression=compression)
    infos = {name: w.add_topic(name, t.type, t.offered_qos_profiles) for name, t in topics.items()}
    for m in messages:
        w.write(infos[m.topic], m.data, m.log_time_ns, m.publish_time_ns)
    w.close()
    return time.perf_counter() - start


def main() -> None:
    print(f"python {sys.version.split()[0]}, mcap writer, ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        source = tmp / "source"
        run_pipeline(load_scenario(SCENARIO), 2.0, source)
        with reader.BagReader(source) as recorded:
            topics, messages = recorded.topics, list(recorded.messages())
        n = len(messages)
        raw_bytes = sum(len(m.data) for m in messages)
        print(f"\n{n} messages ({raw_bytes / 1024:.0f} KiB of CDR) from a 2 s lockstep run, {len(topics)} topics")
        print("\nwrite (BagWriter, 768 KiB chunks)")
        for compression in ("zstd", "lz4", "none"):
            dt = rewrite(messages, topics, tmp / compression, compression)
            size = (tmp / compression / f"{compression}_0.mcap").stat().st_size
            print(f"  {compression:<5} {dt / n * 1e6:6.2f} µs/msg  {n / dt:9.0f} msg/s  "
                  f"{size / 1024:7.0f} KiB  ({size / raw_bytes:4.2f} of the CDR)  "
                  f"{n / dt / PIPELINE_RATE:5.1f}x the main job's message rate")
        print("\nread back (zstd bag)")
        start = time.perf_counter()
        count = sum(1 for _ in reader.BagReader(tmp / "zstd").messages())
        dt = time.perf_counter() - start
        print(f"  raw      {dt / count * 1e6:6.2f} µs/msg")
        start = time.perf_counter()
        count = sum(1 for _ in reader.BagReader(tmp / "zstd").decoded())
        dt = time.perf_counter() - start
        print(f"  decoded  {dt / count * 1e6:6.2f} µs/msg (mcap_ros2)")
        broken = tmp / "broken"
        broken.mkdir()
        data = (tmp / "zstd" / "zstd_0.mcap").read_bytes()
        (broken / "broken_0.mcap").write_bytes(data[: len(data) // 2])
        start = time.perf_counter()
        r = reader.recover(broken)
        dt = time.perf_counter() - start
        print(f"\nrecover a file cut in half: {r.messages} of {n} messages kept in {dt * 1e3:.0f} ms")
        shutil.rmtree(tmp / "none")


if __name__ == "__main__":
    main()
