"""``python -m afc_ros.tune STUDY.yaml --out DIR``: tune a law's parameters with Optuna over a
study's conditions (afc_ros.study.tune; doc/studies.md, "Tuning")."""

import sys

from .study.tune import main

if __name__ == "__main__":
    sys.exit(main())
