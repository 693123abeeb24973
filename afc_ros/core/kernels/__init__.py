"""Compiled (numba) kernels of everything the 1 kHz loop runs: the fuzzy basis and the whole
adaptive update, the PD and computed-torque laws, and one plant period.

The readable numpy/Python classes of afc_ros.core stay the reference implementation (they
document the equations); afc_ros.core.compiled wraps these kernels behind the same
interfaces and test/unit/test_compiled.py holds the two together over whole runs.

Kernels compile lazily, once, in :func:`ready` (afc_ros.core.compiled.ready supplies the
warm-up): the first call of a process compiles them or
loads them from numba's cache (``NUMBA_CACHE_DIR`` if set, else next to these files, else
``~/.cache/numba``; with no writable place they compile in memory at every start).  After
``ready`` no kernel compiles again: a call with other argument types raises TypeError
instead of compiling inside the loop.

A cached kernel is valid for the sources of this whole package (``SOURCE_STAMP``), not only
for its own file as numba judges it: a kernel compiles the helpers it calls from the other
files into itself, so numba alone would load a whole-loop kernel built on a helper that has
since changed.
"""

from __future__ import annotations

import hashlib
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, List, Optional

try:
    import numba
except ImportError as exc:  # pragma: no cover - depends on the installation
    raise ImportError(f"the compiled implementation needs numba ({exc}): pip install numba, or set the "
                      "parameter implementation to reference") from None

from numba.core import caching  # noqa: E402  (after the message for a missing numba)

_KERNELS: List[numba.core.registry.CPUDispatcher] = []
_CACHED = True  # False when no cache location is writable

#: The sources every kernel may have compiled into itself: this package's files.
SOURCE_STAMP = hashlib.sha256(b"".join(p.read_bytes() for p in sorted(Path(__file__).parent.glob("*.py")))).hexdigest()


class _PackageStamp:
    """A numba cache locator's stamp: the package's sources (SOURCE_STAMP), not one file's."""

    def get_source_stamp(self) -> str:
        return SOURCE_STAMP


class PackageUserProvidedLocator(_PackageStamp, caching.UserProvidedCacheLocator):
    """NUMBA_CACHE_DIR, stamped by the package."""


class PackageInTreeLocator(_PackageStamp, caching.InTreeCacheLocator):
    """Next to the sources, stamped by the package."""


class PackageUserWideLocator(_PackageStamp, caching.UserWideCacheLocator):
    """~/.cache/numba, stamped by the package."""


_LOCATORS = ",".join(f"{__name__}.{cls.__name__}"
                     for cls in (PackageUserProvidedLocator, PackageInTreeLocator, PackageUserWideLocator))


def helper(fn: Callable) -> Callable:
    """``numba.njit`` with the on-disk cache where one can be written (called from kernels only),
    its entries valid for this package's sources (numba's locators, in numba's order, with
    SOURCE_STAMP: numba reads the locators when a function is decorated, so they are set
    for this decoration only)."""
    global _CACHED
    before = numba.config.CACHE_LOCATOR_CLASSES
    numba.config.CACHE_LOCATOR_CLASSES = _LOCATORS
    try:
        return numba.njit(cache=True, error_model="numpy")(fn)
    except RuntimeError:  # "cannot cache function ...: no locator available" (read-only install)
        _CACHED = False
        return numba.njit(cache=False, error_model="numpy")(fn)
    finally:
        numba.config.CACHE_LOCATOR_CLASSES = before


def kernel(fn: Callable) -> Callable:
    """A :func:`helper` that Python calls: registered, so that ready() prepares it."""
    compiled = helper(fn)
    _KERNELS.append(compiled)
    return compiled


@dataclass(frozen=True)
class Readiness:
    """What :func:`ready` did: seconds spent, and how many kernels came from the cache."""

    seconds: float
    loaded: int
    compiled: int
    cached: bool

    def describe(self) -> str:
        how = (f"{self.loaded} loaded from the cache" if not self.compiled else
               f"{self.compiled} compiled"
               + (" and cached" if self.cached else " (no writable cache: set NUMBA_CACHE_DIR)")
               + (f", {self.loaded} loaded" if self.loaded else ""))
        return f"numerical kernels ready in {self.seconds:.2f} s ({how})"


_lock = threading.Lock()
_readiness: Optional[Readiness] = None


def ready(warm_up: Callable[[], None]) -> Readiness:
    """Compile or load every kernel (once per process) by running ``warm_up``, which calls
    each on a small case of the exact argument types the loop uses, then forbid further
    compilation.  The caller supplies it (afc_ros.core.compiled.ready, the kernels' only
    caller, which owns their argument layouts), so this package imports nothing above it."""
    global _readiness
    with _lock:
        if _readiness is None:
            start = time.perf_counter()
            warm_up()
            loaded = sum(sum(k.stats.cache_hits.values()) for k in _KERNELS)
            compiled = sum(sum(k.stats.cache_misses.values()) for k in _KERNELS)
            for k in _KERNELS:
                k.disable_compile()
            _readiness = Readiness(time.perf_counter() - start, loaded, compiled, _CACHED)
        return _readiness
