"""Read bags (a rosbag2 directory or a bare .mcap: BagReader) and recover one whose recorder died.

Reading uses the ``mcap`` library and, for decoded messages, Foxglove's ``mcap_ros2``
decoder built from the schemas stored in the file, so no ROS install is needed to analyse.
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Iterable, Iterator, Mapping, NamedTuple, Optional, Tuple

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, IndexType, Writer
from mcap_ros2.decoder import DecoderFactory

from ..errors import BagError
from .metadata import BagFileInformation
from .writer import CUSTOM_DATA_RECORD, PROFILE, BagSummary, CrashSafeFile, TopicInfo, dump_yaml, metadata_document


FRAMES_FILE = "frames.mcap"  # the arm's link frames beside a bag (afc_ros.bag.frames), not part of it


class RawMessage(NamedTuple):
    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


class DecodedMessage(NamedTuple):
    topic: str
    log_time_ns: int
    publish_time_ns: int
    msg: Any  # attribute access like the ROS message (msg.header.stamp.sec)


def read_metadata(bag: Path) -> Optional[BagFileInformation]:
    """metadata.yaml's ``rosbag2_bagfile_information``, or None without one."""
    path = Path(bag) / "metadata.yaml"
    if not path.is_file():
        return None
    doc = yaml.safe_load(path.read_text()) or {}
    return doc.get("rosbag2_bagfile_information")


def mcap_file(bag: Path) -> Path:
    """The MCAP file of a bag directory (via metadata.yaml, else the only ``*.mcap``) or itself."""
    bag = Path(bag)
    if bag.is_file():
        return bag
    if not bag.is_dir():
        raise BagError(f"{bag}: no such bag (a rosbag2 directory or an .mcap file)")
    info = read_metadata(bag)
    if info and info.get("relative_file_paths"):
        files = info["relative_file_paths"]
        if len(files) != 1:
            raise BagError(f"{bag}: split bags ({len(files)} files) are not supported")
        return bag / files[0]
    found = [f for f in sorted(bag.glob("*.mcap")) if f.name != FRAMES_FILE]  # not the bag's (bag.frames)
    if len(found) != 1:
        raise BagError(f"{bag}: expected one .mcap file, found {len(found)}")
    return found[0]


def pick_topic(topics: Mapping[str, str], type_name: str, suffix: str, bag: Path,
               required: bool = True) -> Optional[str]:
    """The one recorded topic (``topics``: name -> type) of ``type_name`` whose name ends with
    ``suffix`` (``/joint_states`` finds ``/arm1/joint_states``), or the only one of that type (a
    remapped topic); None, or BagError if ``required``, when there is none; BagError if several."""
    of_type = [n for n, t in topics.items() if t == type_name]
    found = [n for n in of_type if n.endswith(suffix)] or (of_type if len(of_type) == 1 else [])
    if len(found) > 1:
        raise BagError(f"{bag}: several {suffix} topics ({', '.join(found)}); one arm per bag")
    if not found and required:
        raise BagError(f"{bag}: no {type_name} topic named *{suffix}")
    return found[0] if found else None


TRUTH_SUFFIX = "/ground_truth"  # plant_node's ~/ground_truth behind a robot interface: the simulated state


def pick_states(topics: Mapping[str, str], type_name: str, bag: Path) -> Tuple[str, Optional[str]]:
    """(the joint states' topic, the plant's ground truth topic or None) of a bag: the truth by
    its name only (the recorder may hold it empty), the states as pick_topic finds them among
    the other topics of ``type_name`` (a remapped /joint_states is the one left)."""
    truth = next((n for n, t in topics.items() if t == type_name and n.endswith(TRUTH_SUFFIX)), None)
    states = pick_topic({n: t for n, t in topics.items() if n != truth}, type_name, "/joint_states", bag)
    return states, truth


class BagReader:
    """One bag opened once: its MCAP file, summary and metadata read at open, its messages
    iterated as often as asked.  A context manager, as rosbags' ``Reader``::

        with BagReader(path) as bag:
            bag.topics, bag.start_ns, bag.custom_data
            for m in bag.decoded(["/joint_states"]): ...

    BagError at open for what is not a bag, and for a file without a summary (a recorder
    killed before it finished: ``python -m afc_ros.bag recover``).
    """

    def __init__(self, bag: Path) -> None:
        self.bag = Path(bag)
        self.path = mcap_file(self.bag)
        self.metadata = read_metadata(self.bag) if self.bag.is_dir() else None  # metadata.yaml, if any
        self._file = open(self.path, "rb")
        try:
            self._reader = make_reader(self._file, decoder_factories=[DecoderFactory()])
            found = _summary_of(self._reader)
        except BaseException:
            self._file.close()
            raise
        if found is None:
            self._file.close()
            raise BagError(f"{self.bag}: the MCAP file has no summary (recorder killed? "
                           f"python -m afc_ros.bag recover {self.bag})")
        self.summary, recorded = found
        given = (self.metadata or {}).get("custom_data")
        #: what the recording run said about itself: metadata.yaml's, else the MCAP's own copy
        self.custom_data: Dict[str, str] = {str(k): str(v) for k, v in given.items()} if given else recorded

    @property
    def topics(self) -> Dict[str, TopicInfo]:
        """Recorded topics (type, offered QoS, type hash, message count)."""
        return self.summary.topics

    @property
    def start_ns(self) -> Optional[int]:
        return self.summary.start_ns

    @property
    def end_ns(self) -> Optional[int]:
        return self.summary.end_ns

    def messages(self, topics: Optional[Iterable[str]] = None) -> Iterator[RawMessage]:
        """Messages in file order (the recorder's receive order), serialized."""
        for schema, channel, message in self._reader.iter_messages(topics=topics, log_time_order=False):
            yield RawMessage(channel.topic, schema.name if schema else "", message.log_time,
                             message.publish_time, message.data)

    def decoded(self, topics: Optional[Iterable[str]] = None) -> Iterator[DecodedMessage]:
        """Messages in file order, decoded with the definitions stored in the bag."""
        for _, channel, message, decoded in self._reader.iter_decoded_messages(topics=topics, log_time_order=False):
            yield DecodedMessage(channel.topic, message.log_time, message.publish_time, decoded)

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> "BagReader":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class Recovery:
    """What ``recover`` found and did."""

    bag: Path
    complete: bool  # the file had its summary: nothing was rewritten
    messages: int
    topics: Dict[str, int]
    stopped_at: str  # why reading stopped ("" for a complete file)
    original: Optional[Path]  # where the unfinished file was kept


def recover(bag: Path) -> Recovery:
    """Make a bag whose recorder was killed readable again (``ros2 bag reindex``'s job).

    Every record up to the last complete chunk is streamed (CRCs checked) into a new,
    finalised MCAP in place of the old file, which is kept as ``<file>.unfinished``;
    metadata.yaml is rebuilt from the channels.  A complete file is left as it is and only a
    missing metadata.yaml is written.
    """
    bag = Path(bag)
    if not bag.is_dir():
        raise BagError(f"{bag}: recover works on a bag directory")
    path = mcap_file(bag)
    found = _read_summary(path)
    if found is not None:
        complete, extra = found
        if read_metadata(bag) is None:
            (bag / "metadata.yaml").write_text(dump_yaml(metadata_document(complete, path.name, extra)))
        return Recovery(bag, True, complete.message_count,
                        {t.name: t.message_count for t in complete.topics.values()}, "", None)
    original = path.with_name(path.name + ".unfinished")
    os.replace(path, original)
    rebuilt, extra, stopped = _rewrite(original, path)
    (bag / "metadata.yaml").write_text(dump_yaml(metadata_document(rebuilt, path.name, extra)))
    return Recovery(bag, False, rebuilt.message_count,
                    {t.name: t.message_count for t in rebuilt.topics.values()}, stopped, original)


def _topic_info(channel: Channel, schema_name: str) -> TopicInfo:
    qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "") or "[]") or []
    return TopicInfo(channel.topic, schema_name, qos, channel.metadata.get("topic_type_hash", ""))


def _read_summary(path: Path):
    """(BagSummary, custom data) of a finalised file; None if it has no summary (unfinished)."""
    try:
        with open(path, "rb") as f:
            return _summary_of(make_reader(f))
    except (McapError, struct.error, ValueError, EOFError):
        return None


def _summary_of(reader):
    """(BagSummary, the last custom data record) from an open mcap reader; None without a summary."""
    try:
        s = reader.get_summary()
        if s is None:
            return None
        extra: Dict[str, str] = {}
        for record in reader.iter_metadata():
            if record.name == CUSTOM_DATA_RECORD:
                extra = dict(record.metadata)  # the last one: written at close, with the coverage
    except (McapError, struct.error, ValueError, EOFError):
        return None
    summary = BagSummary()
    for cid, channel in s.channels.items():
        info = _topic_info(channel, s.schemas[channel.schema_id].name)
        info.message_count = s.statistics.channel_message_counts.get(cid, 0) if s.statistics else 0
        summary.topics[channel.topic] = info
    if s.statistics and s.statistics.message_count:
        summary.start_ns, summary.end_ns = s.statistics.message_start_time, s.statistics.message_end_time
    return summary, extra


def _rewrite(source: Path, target: Path):
    """Stream ``source`` into a finalised ``target`` until the first incomplete record."""
    summary, extra = BagSummary(), {}
    schemas: Dict[int, Schema] = {}
    channels: Dict[int, TopicInfo] = {}
    new_schema: Dict[int, int] = {}
    file = CrashSafeFile(target)
    out = Writer(file, compression=CompressionType.ZSTD, index_types=IndexType.ALL)
    out.start(profile=PROFILE, library="afc_ros recover")
    stopped = "end of file"
    with open(source, "rb") as f:
        try:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    schema = schemas[record.schema_id]
                    if record.schema_id not in new_schema:
                        new_schema[record.schema_id] = out.register_schema(schema.name, schema.encoding, schema.data)
                    info = _topic_info(record, schema.name)
                    info.channel_id = out.register_channel(record.topic, record.message_encoding,
                                                           new_schema[record.schema_id], dict(record.metadata))
                    channels[record.id] = summary.topics[record.topic] = info
                elif isinstance(record, Message) and record.channel_id in channels:
                    info = channels[record.channel_id]
                    out.add_message(info.channel_id, record.log_time, record.data, record.publish_time,
                                    record.sequence)
                    summary.note(info, record.log_time)
                elif isinstance(record, Metadata):
                    if record.name == CUSTOM_DATA_RECORD:
                        extra = dict(record.metadata)
                    out.add_metadata(record.name, dict(record.metadata))
        except (McapError, struct.error, ValueError, EOFError) as exc:
            stopped = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    out.finish()
    file.close()
    return summary, extra, stopped
