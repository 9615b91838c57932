# Two commands set everything up on a machine with python3, make and a C compiler.
#   make run   - the main job on a small default scene, writing a run directory under runs/
#   make test  - the whole test suite
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

# one pytest-xdist worker a core, each on one Warp thread (tests/conftest.py); TEST_WORKERS=0 runs in one process
TEST_WORKERS ?= auto

.PHONY: run test bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test]"
	touch $(STAMP)

run: $(STAMP)
	$(PY) -m gpdwarp run ucs --set speed=2 --set omega=20 --out runs/ucs-$$(date +%Y%m%d-%H%M%S)

test: $(STAMP)
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadgroup

bench: $(STAMP)
	$(PY) -m gpdwarp bench

clean:
	rm -rf $(VENV) build *.egg-info
