# The README's two commands: `make test` and `make demo`. Both set up .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Extras the test suite needs. torch comes first, pinned to the CPU wheel on these machines'
# disk: any other version (as a dependency of stable-baselines3) pulls a CUDA build of GBs.
TORCH := torch==2.13.0
EXTRAS := dev,train,plot,ray

.PHONY: setup setup-all test lint typecheck pytest demo bench clean clean-cache

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet $(TORCH)
	$(BIN)/python -m pip install --quiet -e ".[$(EXTRAS)]"
	@touch $(STAMP)

setup: $(STAMP)

# Every extra (plotting, Ray) on top.
setup-all: setup
	$(BIN)/python -m pip install --quiet -e ".[all]"

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: setup
	$(BIN)/mypy

pytest: setup
	$(BIN)/python -m pytest -q -m "slow or not slow"

test: lint typecheck pytest

# The main job: a short scripted-baseline benchmark printing a D/C table.
demo: setup
	$(BIN)/python -m baselines.benchmark

# Every strategy and regime at full scale (500,000 ticks).
bench: setup
	$(BIN)/python benchmarks/speed.py

# Compiled numba code lives under ~/.cache/ccpp_env/numba-<hash of the sources>.
clean-cache:
	rm -rf "$${XDG_CACHE_HOME:-$$HOME/.cache}/ccpp_env"

clean: clean-cache
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache *.egg-info
