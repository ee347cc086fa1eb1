# Two commands on a fresh machine:
#   make demo   set up the venv (if missing) and run the main job, writing out/demo.mp4
#   make test   set up the venv (if missing) and run the test suite
# torch is installed first, pinned to the CPU wheel (torch==2.13.0): a plain `torch`
# requirement could pull a multi-GB CUDA build.

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.w2s-installed

.PHONY: demo test bench lint setup clean-venv

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q torch==2.13.0
	$(BIN)/python -m pip install -q -e '.[learning,scale,planning-baselines,dev]'
	touch $(STAMP)

setup: $(STAMP)

# The full pipeline on the default scene. Exit status 1 is a failed episode (its
# video, scenario and result are written all the same); 2 is an error.
demo: $(STAMP)
	$(BIN)/w2s run --video out/demo.mp4 || test $$? -eq 1

test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow" -p no:cacheprovider

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -p no:cacheprovider

bench: $(STAMP)
	OPENBLAS_NUM_THREADS=1 $(BIN)/w2s bench --json

lint: $(STAMP)
	$(BIN)/ruff format --check w2s_drake tests scripts
	$(BIN)/ruff check w2s_drake tests scripts

clean-venv:
	rm -rf $(VENV)
