"""A DDS domain per test run, and per multi-process test: runs in parallel on one machine (and
anything else on it) never cross-talk."""

from __future__ import annotations

import fcntl
import os
import random
import tempfile
from typing import IO

_DOMAIN_LOCKS: dict[int, IO[str]] = {}  # domain id -> its locked file, for the life of this process


def claim_domain() -> int:
    """A ROS domain no other test run on this machine holds: an exclusive lock per domain id,
    kept for the life of this process (the kernel drops it when the process ends) and passed to
    the nodes a test starts, so that a node outliving its run still holds its domain.  The pool
    is 2..101 (the ids safe from Linux's ephemeral ports) without the domain this shell uses and
    the one after it: ``make run`` runs its two cases there (0 and 1 by default), and a test that
    shared a domain with it would see its nodes (a lifecycle test's get_state answered "active")."""
    user = int(os.environ.get("ROS_DOMAIN_ID") or 0)
    ids = [d for d in range(2, 102) if d not in (user, user + 1)]
    random.Random(os.getpid()).shuffle(ids)
    for domain in ids:
        handle = open(os.path.join(tempfile.gettempdir(), f"afc_ros_test_domain_{domain}.lock"), "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _DOMAIN_LOCKS[domain] = handle
        return domain
    raise RuntimeError("no free ROS domain id for the tests (100 test runs at once?)")


def domain_lock(env: dict) -> tuple:
    """The file descriptor that locks ``env``'s domain, for a child to inherit (none for a domain
    this run did not claim)."""
    handle = _DOMAIN_LOCKS.get(int(env.get("ROS_DOMAIN_ID") or 0))
    return (handle.fileno(),) if handle else ()


def isolate_dds() -> None:
    """This process (and the nodes it starts) on a domain of its own, discovery on this host
    only, with the package's Fast DDS profile: called once, before anything loads rclpy."""
    os.environ["ROS_DOMAIN_ID"] = str(claim_domain())
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_STATIC_PEERS", None)
    from afc_ros.system import dds

    dds.configure()
