"""The documents of a rosbag2 bag as types: metadata.yaml (version 9) and the offered QoS
profiles in it and in each MCAP channel, in rosbag2's YAML form.

TypedDicts, as rosbags' ``metadata.py`` declares them: the writer builds these, the reader
returns them, and a checker (or a reader of the code) sees a misspelt key at once.  The
shapes follow rosbag2 Jazzy (``rosbag2_storage/yaml.hpp``); only what this package writes.
"""

from __future__ import annotations

from typing import Dict, List, Optional, TypedDict


class Nanoseconds(TypedDict):
    nanoseconds: int


class NanosecondsSinceEpoch(TypedDict):
    nanoseconds_since_epoch: int


class Duration(TypedDict):
    """An rmw duration: ``{sec: 9223372036, nsec: 854775807}`` is infinite."""

    sec: int
    nsec: int


class QosProfile(TypedDict):
    """One entry of ``offered_qos_profiles`` (policy names in lower case)."""

    history: str
    depth: int
    reliability: str
    durability: str
    deadline: Duration
    lifespan: Duration
    liveliness: str
    liveliness_lease_duration: Duration
    avoid_ros_namespace_conventions: bool


class TopicMetadata(TypedDict):
    name: str
    type: str
    serialization_format: str
    offered_qos_profiles: List[QosProfile]
    type_description_hash: str


class TopicWithMessageCount(TypedDict):
    topic_metadata: TopicMetadata
    message_count: int


class FileInformation(TypedDict):
    path: str
    starting_time: NanosecondsSinceEpoch
    duration: Nanoseconds
    message_count: int


class BagFileInformation(TypedDict):
    """metadata.yaml's ``rosbag2_bagfile_information``."""

    version: int
    storage_identifier: str
    duration: Nanoseconds
    starting_time: NanosecondsSinceEpoch
    message_count: int
    topics_with_message_count: List[TopicWithMessageCount]
    compression_format: str
    compression_mode: str
    relative_file_paths: List[str]
    files: List[FileInformation]
    custom_data: Optional[Dict[str, str]]
    ros_distro: str


class Metadata(TypedDict):
    """metadata.yaml."""

    rosbag2_bagfile_information: BagFileInformation
