"""How the offline tools (afc_ros.sim, run, analyze, study, tune) end."""

from __future__ import annotations

import gc
import sys
from typing import NoReturn


def exit_with(status: int) -> NoReturn:
    """sys.exit(status) without the interpreter's last garbage collections: after numba has
    loaded its kernels and matplotlib has drawn, they walk hundreds of thousands of objects
    that are about to go anyway, 0.3-0.4 s of every command's end.  Frozen (gc.freeze), they
    are left to the process's exit; files and streams are still closed and flushed."""
    gc.freeze()
    sys.exit(status)
