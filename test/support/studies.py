"""A small study file for the tests: case (b), 4 s runs, a grid of two eta_f values and three
draws (model error, torque amplitude, noise seed), every law by default."""

from __future__ import annotations

from pathlib import Path

from support.paths import SCENARIOS


def small_study(tmp: Path, name: str = "small", runs: int = 3, laws=("afc", "pd", "ct"), extra: str = "",
                grid: bool = True) -> Path:
    """``tmp/<name>.yaml``, with ``extra`` appended (more study keys, or a tune: section)."""
    path = tmp / f"{name}.yaml"
    text = f"""study:
  scenario: {SCENARIOS / 'paper_b.yaml'}
  laws: [{', '.join(laws)}]
  duration: 4.0
  seed: 7
  runs: {runs}
  set: {{plant_node.disturbance.noise.enabled: true}}
  grid:
    controller_node.afc.eta_f: [0.5, 100.0]
  draws:
    controller_node.model_mass_scale: {{uniform: [0.8, 1.2]}}
    plant_node.disturbance.torque.amplitude: {{uniform: [0.5, 1.5], relative: scale}}
    plant_node.disturbance.noise.seed: {{integers: [0, 1000]}}
{extra}"""
    path.write_text(text if grid else text.replace("  grid:\n    controller_node.afc.eta_f: [0.5, 100.0]\n", ""))
    return path
