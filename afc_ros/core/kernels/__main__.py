"""python -m afc_ros.core.kernels: compile the kernels into numba's cache (make venv and
setup.py install/develop run it)."""

from ..compiled import ready

print(ready().describe())
