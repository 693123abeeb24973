"""``python -m afc_ros.tune STUDY.yaml --out DIR``: tune a law's parameters with Optuna over a
study's conditions (afc_ros.study.tune; doc/studies.md, "Tuning")."""

from .study.tune import main
from .system.ending import exit_with

if __name__ == "__main__":
    exit_with(main())
