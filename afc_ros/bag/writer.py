"""Write a bag directory as ``ros2 bag record -s mcap`` does on Jazzy (rosbag2 0.26).

Layout: ``NAME/metadata.yaml`` (rosbag2 metadata version 9) and ``NAME/NAME_0.mcap``:
profile ``ros2``; per type one schema (``ros2msg``, complete definition, ``msgdef``); per
topic one channel (``cdr``, metadata ``offered_qos_profiles`` and ``topic_type_hash``); a
``rosbag2`` metadata record at open (``ROS_DISTRO``) and at close (``serialized_metadata``);
chunks compressed (zstd by default, unlike rosbag2's uncompressed default) with message
indexes, chunk indexes, statistics and summary offsets.

Crash safety: every record goes to the file with one unbuffered ``write`` as soon as the
mcap writer emits it, so a recorder killed with SIGKILL leaves every finished chunk on disk;
``flush()`` closes the open chunk early (the recorder does so every ``flush_interval``).
``reader.recover`` turns such a file back into a complete bag.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence

import yaml
from mcap.writer import CompressionType, IndexType, Writer

from . import msgdef
from .metadata import Duration, Metadata, QosProfile

METADATA_VERSION = 9  # what rosbag2 on Jazzy writes (rosbags reads up to 9)
ROS_DISTRO = "jazzy"
STORAGE = "mcap"
SERIALIZATION = "cdr"
PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
DEFAULT_CHUNK_SIZE = 768 * 1024  # rosbag2's mcap default
CUSTOM_DATA_RECORD = "custom_data"  # MCAP metadata record holding metadata.yaml's custom_data
COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}

#: rmw's "infinite" duration as rosbag2 writes it (RMW_DURATION_INFINITE).
INFINITE = Duration(sec=9223372036, nsec=854775807)


def qos_profile(reliability: str, durability: str, history: str = "keep_last", depth: int = 0,
                deadline: Optional[Duration] = None, lifespan: Optional[Duration] = None,
                liveliness: str = "automatic", liveliness_lease_duration: Optional[Duration] = None
                ) -> QosProfile:
    """One entry of ``offered_qos_profiles`` in rosbag2's YAML form (lower-case policy names;
    a duration not given is infinite)."""
    return QosProfile(
        history=history, depth=int(depth), reliability=reliability, durability=durability,
        deadline=Duration(**(deadline or INFINITE)), lifespan=Duration(**(lifespan or INFINITE)),
        liveliness=liveliness, liveliness_lease_duration=Duration(**(liveliness_lease_duration or INFINITE)),
        avoid_ros_namespace_conventions=False,
    )


def dump_yaml(doc: Any) -> str:
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=False)


@dataclass
class TopicInfo:
    """A recorded topic: what metadata.yaml and the MCAP channel say about it."""

    name: str
    type: str
    offered_qos_profiles: List[QosProfile]
    type_description_hash: str
    channel_id: int = 0
    message_count: int = 0


@dataclass
class BagSummary:
    """Counts and time span of a bag (what metadata.yaml records)."""

    topics: Dict[str, TopicInfo] = field(default_factory=dict)
    start_ns: Optional[int] = None
    end_ns: Optional[int] = None

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self.topics.values())

    def note(self, topic: TopicInfo, log_time_ns: int) -> None:
        topic.message_count += 1
        self.start_ns = log_time_ns if self.start_ns is None else min(self.start_ns, log_time_ns)
        self.end_ns = log_time_ns if self.end_ns is None else max(self.end_ns, log_time_ns)


def metadata_document(summary: BagSummary, file_name: str, custom_data: Optional[Mapping[str, str]] = None
                      ) -> Metadata:
    """metadata.yaml (version 9) for a one-file bag."""
    start = summary.start_ns or 0
    duration = (summary.end_ns - start) if summary.end_ns is not None else 0
    return {"rosbag2_bagfile_information": {
        "version": METADATA_VERSION,
        "storage_identifier": STORAGE,
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": summary.message_count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": SERIALIZATION,
                                "offered_qos_profiles": t.offered_qos_profiles,
                                "type_description_hash": t.type_description_hash},
             "message_count": t.message_count}
            for t in summary.topics.values()],
        "compression_format": "",  # rosbag2's file-level compression: none (chunks are compressed)
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": summary.message_count}],
        "custom_data": dict(custom_data) if custom_data else None,
        "ros_distro": ROS_DISTRO,
    }}


class CrashSafeFile:
    """A write-only file without a user-space buffer: each record the mcap writer emits is
    one ``os.write``, so it survives the process being killed.  Deliberately not an
    ``io.RawIOBase``, which the mcap writer would wrap in a buffer."""

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._pos = 0
        self.closed = False

    def write(self, data) -> int:
        view = memoryview(data)
        while view:
            written = os.write(self._fd, view)
            view = view[written:]
            self._pos += written
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        """Nothing is buffered here."""

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            os.fsync(self._fd)
            os.close(self._fd)


class BagWriter:
    """One bag directory being written; ``close()`` (or leaving a ``with`` block) finalises it
    (idempotent)."""

    def __init__(self, path: Path, *, compression: str = "zstd", chunk_size: int = DEFAULT_CHUNK_SIZE,
                 custom_data: Optional[Mapping[str, str]] = None, library: str = "afc_ros") -> None:
        if compression not in COMPRESSION:
            raise ValueError(f"compression must be one of {', '.join(COMPRESSION)}, not {compression!r}")
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f"bag {self.path} exists already (rosbag2 refuses to overwrite too)")
        self.path.mkdir(parents=True)
        self.file_name = f"{self.path.name}_0.mcap"
        self.custom_data = dict(custom_data or {})
        self.summary = BagSummary()
        self._schemas: Dict[str, int] = {}
        self._file = CrashSafeFile(self.path / self.file_name)
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=COMPRESSION[compression],
                            index_types=IndexType.ALL, use_chunking=True, use_statistics=True,
                            use_summary_offsets=True, enable_crcs=True)
        self._mcap.start(profile=PROFILE, library=library)
        self._mcap.add_metadata("rosbag2", {"ROS_DISTRO": ROS_DISTRO})
        if self.custom_data:  # at open too, so that a recovered bag keeps it (reader.recover)
            self._mcap.add_metadata(CUSTOM_DATA_RECORD, self.custom_data)
        self._closed = False

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()  # finalised whatever happened: a bag is readable up to its last message

    def add_topic(self, name: str, type_name: str, offered_qos_profiles: Sequence[QosProfile],
                  type_description_hash: Optional[str] = None) -> TopicInfo:
        """Register a topic (a channel, and its type's schema the first time)."""
        if name in self.summary.topics:
            return self.summary.topics[name]
        if type_name not in self._schemas:
            self._schemas[type_name] = self._mcap.register_schema(
                type_name, SCHEMA_ENCODING, msgdef.full_text(type_name).encode())
        info = TopicInfo(name, type_name, [QosProfile(**p) for p in offered_qos_profiles],
                         type_description_hash or msgdef.type_hash(type_name))
        info.channel_id = self._mcap.register_channel(
            name, SERIALIZATION, self._schemas[type_name],
            {"offered_qos_profiles": dump_yaml(info.offered_qos_profiles),
             "topic_type_hash": info.type_description_hash})
        self.summary.topics[name] = info
        return info

    def write(self, topic: TopicInfo, data: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        """Append one serialized (CDR) message of a registered topic."""
        self._mcap.add_message(topic.channel_id, log_time_ns, data, publish_time_ns, topic.message_count)
        self.summary.note(topic, log_time_ns)

    def flush(self) -> None:
        """Close the open chunk now, so that a crash cannot take it (costs compression ratio)."""
        if not self._closed:
            self._mcap.flush()

    def close(self) -> Path:
        """Finish the MCAP (summary, indexes, footer) and write metadata.yaml; returns the bag."""
        if self._closed:
            return self.path
        self._closed = True
        doc = metadata_document(self.summary, self.file_name, self.custom_data)
        text = dump_yaml(doc)
        if self.custom_data:  # again, with what was added while recording (a lone .mcap file keeps it)
            self._mcap.add_metadata(CUSTOM_DATA_RECORD, self.custom_data)
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": text})
        self._mcap.finish()
        self._file.close()
        (self.path / "metadata.yaml").write_text(text)
        return self.path
