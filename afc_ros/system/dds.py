"""The DDS settings of the package's processes, applied before ``rclpy.init``.

rmw_fastrtps (Jazzy's default RMW) reads Fast DDS XML profiles from the file named by
``FASTRTPS_DEFAULT_PROFILES_FILE``; the package ships one (``fastdds_profiles.xml``, next to
this module) that shortens the reliability protocol's heartbeat from 3 s to 10 ms, so that a
sample dropped between processes is repaired before the writer's history overwrites it, and
``wait_for_all_acked`` (the lockstep back-pressure, backpressure.AckWindow) answers in about 10 ms;
and that sends the participants' data over UDP rather than shared memory, because a process
that restarts after a SIGKILL takes over the dead one's shared-memory port, and Fast DDS 2.14
can leave it listening on a segment another process's writer no longer writes to: a restarted
controller then never heard the plant, or the reference, again (the file says how).
A user's own profiles file wins (the variable is set only where it is unset), and other
RMWs are left alone.  Fast DDS reads the file once per process, at its first participant:
so this runs before the first ``rclpy.init`` (run_node, the run tool, the test suite's conftest).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

PROFILES = Path(__file__).with_name("fastdds_profiles.xml")
VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"  # what Fast DDS 2.14 (Jazzy's) reads; 3.x renamed it FASTDDS_...
FAST_DDS = ("", "rmw_fastrtps_cpp", "rmw_fastrtps_dynamic_cpp")  # "" or unset: Jazzy's default, Fast DDS


def configure() -> Optional[str]:
    """Point Fast DDS at the package's profiles unless the user chose theirs (or another RMW);
    returns the profiles file in use (None: not Fast DDS, or the file is missing)."""
    if os.environ.get("RMW_IMPLEMENTATION", "") not in FAST_DDS:
        return None
    if os.environ.get(VARIABLE):
        return os.environ[VARIABLE]
    if not PROFILES.is_file():  # an install without its package data: Fast DDS's defaults
        return None
    os.environ[VARIABLE] = str(PROFILES)
    return str(PROFILES)
