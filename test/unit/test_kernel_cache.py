"""numba's cache judges a cached function by its own file; a kernel compiles the helpers it
calls from other files into itself.  afc_ros.core.kernels stamps every entry with the whole
package's sources, so a changed helper recompiles the kernels built on it instead of their
stale copies being loaded (the bug that let a whole-loop kernel run an old plant period)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import afc_ros.core.kernels as kernels

pytestmark = pytest.mark.unit

CALLER = "from . import kernel\nfrom .inner import offset\n\n\n@kernel\ndef shifted(x):\n    return offset(x)\n"
INNER = "from . import helper\n\n\n@helper\ndef offset(x):\n    return x + {:.1f}\n"


def _shifted(root: Path) -> str:
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_CACHE_DIR": ""}
    env.pop("NUMBA_CACHE_DIR")  # the cache next to the sources, as an install from a clone has it
    run = subprocess.run([sys.executable, "-c", "import pkg.caller as c; print(c.shifted(1.0), "
                          "sum(c.shifted.stats.cache_hits.values()))"], env=env, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    return run.stdout.split()


def test_a_changed_helper_in_another_file_recompiles_the_kernel_that_calls_it(tmp_path):
    package = tmp_path / "pkg"
    package.mkdir()
    shutil.copy(Path(kernels.__file__), package / "__init__.py")
    (package / "caller.py").write_text(CALLER)
    (package / "inner.py").write_text(INNER.format(1.0))
    assert _shifted(tmp_path) == ["2.0", "0"]  # compiled and cached
    assert _shifted(tmp_path) == ["2.0", "1"]  # loaded from the cache
    (package / "inner.py").write_text(INNER.format(2.0))  # caller.py itself unchanged
    assert _shifted(tmp_path) == ["3.0", "0"]  # not the cached 2.0: compiled again
    assert _shifted(tmp_path) == ["3.0", "1"]
    assert list(package.glob("__pycache__/caller.shifted-*.nbi")), "the cache is beside the sources"
