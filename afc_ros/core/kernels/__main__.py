"""python -m afc_ros.core.kernels: compile the kernels into numba's cache (make venv runs it)."""

from . import ready

print(ready().describe())
