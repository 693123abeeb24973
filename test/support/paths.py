"""The repository's files the tests read."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / "config"
SCENARIOS = CONFIG / "scenarios"
#: helper programs the tests start as foreign processes (``python SCRIPTS / "x.py" ...``)
SCRIPTS = Path(__file__).resolve().parent / "scripts"
#: the pinned npm packages of the Foxglove reader check
FOXGLOVE = Path(__file__).resolve().parent / "foxglove"
