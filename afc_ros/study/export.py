"""A study's run as a scenario file: the base scenario's sections with the run's changes
written in, so that ``python -m afc_ros.sim FILE`` and the nodes (``--params-file FILE``)
run exactly that run."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, Mapping, Optional

import yaml

from ..configuration.files import read_params_file
from ..errors import StudyError
from .spec import RunKey, Study, file_settings


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def exported_document(study: Study, key: RunKey) -> Dict[str, Any]:
    """The base scenario's document with its params_files' settings (each node's, as ROS
    reads them) and then the run's changes at their nested places."""
    doc = read_params_file(study.scenario)
    layers: Dict[str, Dict[str, Any]] = {}
    for f in study.params_files:
        for node, param, value in file_settings(Path(f), f"{study.path}: study.params_files"):
            layers.setdefault(node, {})[param] = value
    for node, params in [*layers.items(), *study.changes(key).items()]:
        section = doc.setdefault(node, {}).setdefault("ros__parameters", {})
        for name, value in params.items():
            *path, leaf = name.split(".")
            here = section
            for part in path:
                here = here.setdefault(part, {})
                if not isinstance(here, dict):
                    raise StudyError(f"{study.scenario}: {node}.{name}: a value where a group is expected")
            here[leaf] = _plain(value)
    return doc


def export_run(study: Study, run_id: str, out: Path, row: Optional[Mapping[str, Any]] = None) -> Path:
    """Write ``out/exported/<run_id>.yaml``; its header says where it comes from and what the
    study measured (``row``)."""
    key = RunKey.parse(run_id)
    if key.law not in study.laws or not 0 <= key.grid < len(study.grid_points) or key.draw < 0:
        raise StudyError(f"run id {run_id!r}: not a run of {study.path} (laws {', '.join(study.laws)}, "
                         f"grid points 0-{len(study.grid_points) - 1})")
    path = out / "exported" / f"{run_id}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    header = [f"# Run {run_id} of the study {study.path}", f"# (seed {study.seed}, draw {key.draw}, grid point "
              f"{key.grid}): its base scenario {study.scenario} with the run's values written in.",
              f"#   python -m afc_ros.sim {path} --duration {study.duration:g}",
              f"#   ros2 run afc_ros plant_node --ros-args --params-file {path}   (and the other nodes)"]
    for name, value in study.factor_values(key).items():
        header.append(f"# factor {name}: {value}")
    if row is not None:
        worst = row.get("worst_rms_error_last_half")
        header.append(f"# the study measured: worst joint's RMS error over the last half {worst}, max |u| "
                      f"{row.get('max_effort')}, diverged {bool(row.get('diverged'))}")
    body = yaml.safe_dump(exported_document(study, key), sort_keys=False, default_flow_style=None)
    path.write_text("\n".join(header) + "\n" + body)
    return path
