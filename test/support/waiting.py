"""Waiting on progress, not on the wall clock."""

from __future__ import annotations

import time
from typing import Callable, Union

import pytest

#: Wall seconds a test waits for progress (a count reached, an event seen) before failing.  A
#: limit for a stalled or broken loop, far above what any machine needs: a test asserts what
#: happens, never how fast, so it holds on a machine several times slower or under load.
PROGRESS_TIMEOUT = 60.0


def spin_until(spin_once: Callable[[], None], done: Callable[[], bool], what: Union[str, Callable[[], str]],
               timeout: float = PROGRESS_TIMEOUT) -> None:
    """Call ``spin_once()`` until ``done()`` holds; after ``timeout`` wall seconds fail the test
    naming ``what`` did not happen (a callable is evaluated then: logs, counters)."""
    deadline = time.monotonic() + timeout
    while not done():
        if time.monotonic() > deadline:
            pytest.fail(f"not within {timeout:g} s (wall): {what() if callable(what) else what}")
        spin_once()
