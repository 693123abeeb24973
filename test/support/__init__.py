"""What the tests share besides fixtures (those are in ``test/conftest.py``): where the
repository's files are, a DDS domain of one's own, waiting on progress instead of the wall
clock, the colcon-built executables started as ``ros2 run`` starts them, and a probe node
that watches them.  ``test/support/scripts/`` holds the helper programs tests start as
foreign processes; ``test/support/foxglove/`` the pinned npm packages of the Foxglove check.

Nothing here imports rclpy at import time: the suite's DDS isolation (``conftest``'s
``pytest_configure``) must come first."""

from support.domains import claim_domain, domain_lock, isolate_dds
from support.paths import CONFIG, FOXGLOVE, REPO, SCENARIOS, SCRIPTS
from support.processes import IGNORE, Processes, colcon_install, fifo_allowed, ros2_run_path
from support.probe import RosProbe
from support.results import bag_diagnostics, max_error_after
from support.waiting import PROGRESS_TIMEOUT, spin_until

__all__ = [
    "CONFIG", "FOXGLOVE", "IGNORE", "PROGRESS_TIMEOUT", "REPO", "SCENARIOS", "SCRIPTS", "Processes", "RosProbe",
    "bag_diagnostics", "claim_domain", "colcon_install", "domain_lock", "fifo_allowed", "isolate_dds",
    "max_error_after", "ros2_run_path", "spin_until",
]
