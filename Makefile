# Two commands do everything on a fresh machine (see README.md):
#   make run    the main job: both paper cases through the ROS pipeline (plant, controller and
#               reference nodes on real DDS), every controller; metrics + figures in runs/
#   make test   the test suite
# Also: make check (the suite's fast tier: unit tests without whole simulations, about a minute),
# make sim (the paper's cases without ROS, offline), make bench (speed measurements, written to
# doc/speed.md; BENCH_ARGS=--quick for short variants), make soak (600 s through the recorded
# pipeline: memory, boundedness, no loss).
# Both create the virtual environment .venv first (ROS 2 Jazzy wheels from PyPI + pins).

PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
NOW := $(shell date +%Y%m%d-%H%M%S)
RUN_DIR ?= runs/$(NOW)
PYTEST_ARGS ?=
BENCH_ARGS ?=

SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c

.PHONY: run sim test check soak bench venv clean

venv: $(STAMP)

$(STAMP): requirements/ros-jazzy.txt requirements/base.txt setup.py setup.cfg package.xml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements/ros-jazzy.txt -r requirements/base.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -e .
	$(PY) -m afc_ros.core.kernels   # compile the numba kernels into their cache once, not at each node start
	touch $@

# The two cases run side by side, one per core, each on its own ROS domain (ROS_DOMAIN_ID and the
# next one) so that their /clock and topics never meet; lines are prefixed with the case.
DOMAIN := $(or $(ROS_DOMAIN_ID),0)

run: $(STAMP)
	@mkdir -p $(RUN_DIR)
	( ROS_DOMAIN_ID=$(DOMAIN) $(PY) -m afc_ros.run config/scenarios/paper_a.yaml --controller all \
	    --out $(RUN_DIR)/paper_a 2>&1 | sed -u 's/^/[paper_a] /' ) & a=$$!; \
	( ROS_DOMAIN_ID=$$(($(DOMAIN) + 1)) $(PY) -m afc_ros.run config/scenarios/paper_b.yaml --controller all \
	    --out $(RUN_DIR)/paper_b 2>&1 | sed -u 's/^/[paper_b] /' ) & b=$$!; \
	wait $$a; sa=$$?; wait $$b; sb=$$?; \
	echo "figures and metrics.json under $(RUN_DIR)/"; exit $$(( sa > sb ? sa : sb ))

sim: $(STAMP)
	$(PY) -m afc_ros.sim config/scenarios/paper_a.yaml --controller all --out $(RUN_DIR)/offline/paper_a
	$(PY) -m afc_ros.sim config/scenarios/paper_b.yaml --controller all --out $(RUN_DIR)/offline/paper_b

test: $(STAMP)
	$(PY) -m pytest $(PYTEST_ARGS)

check: $(STAMP)
	$(PY) -m pytest -m "unit and not slow" -q $(PYTEST_ARGS)

soak: $(STAMP)
	$(PY) -m pytest -m soak $(PYTEST_ARGS)

bench: $(STAMP)
	$(PY) benchmarks/speed_report.py --out $(RUN_DIR)/bench $(BENCH_ARGS)

clean:
	rm -rf $(VENV) build install log *.egg-info
