# The README's two commands: `make test` and `make demo`. Both set up .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Extras the test suite needs. torch comes first, pinned to the CPU wheel on these machines'
# disk: any other version (as a dependency of stable-baselines3) pulls a CUDA build of GBs.
TORCH := torch==2.13.0
EXTRAS := dev,train,plot,ray

.PHONY: setup setup-all test test-fast test-oldest test-clients lint typecheck warm pytest demo bench \
	clean clean-cache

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

# Compile (or load from the cache) the simulation and the env's step once, before pytest
# starts its two workers (each would compile the same code at the same time).
warm: setup
	$(BIN)/ccpp compile

# Every test, the slow ones (full grids, statistical and full-scale runs) included.
pytest: warm
	$(BIN)/python -m pytest -q -n 2 -m "(slow or not slow) and not clients"

test: lint typecheck pytest

# The contributor's loop: the unit and kernel tests on tiny maps, the default subsets of
# the grids (README, "Contributing"); about a minute on 2 cores with a warm cache.
SLOW_MODULES := test_baselines test_benchmarks test_clients test_cli test_examples test_large_walls \
	test_learning test_reproduction test_scaling_fixes test_sweep test_unknown_rates
FAST_TESTS := $(filter-out $(foreach t,$(SLOW_MODULES),tests/$(t).py),$(wildcard tests/test_*.py))
test-fast: warm
	$(BIN)/python -m pytest -q -n 2 -m "not slow and not clients" $(FAST_TESTS)

# The env's suite against the oldest PettingZoo and Gymnasium that pyproject admits, in a
# venv of its own (.ci/run runs it; `pettingzoo.register` exists only from 1.27).
OLDEST := .venv-oldest
OLDEST_PINS := "pettingzoo==1.24.*" "gymnasium==1.0.*" "numpy>=1.24" "numba>=0.58" "tqdm>=4.60"
ENV_TESTS := tests/test_env.py tests/test_env_strategy.py tests/test_infos.py tests/test_rules.py \
	tests/test_equations.py tests/test_maps.py tests/test_golden.py

$(OLDEST)/.installed: pyproject.toml
	$(PYTHON) -m venv $(OLDEST)
	$(OLDEST)/bin/python -m pip install --quiet --upgrade pip
	$(OLDEST)/bin/python -m pip install --quiet $(OLDEST_PINS) pytest pytest-xdist hypothesis
	$(OLDEST)/bin/python -m pip install --quiet --no-deps -e .
	@touch $@

test-oldest: $(OLDEST)/.installed
	$(OLDEST)/bin/python -c "import pettingzoo; print('pettingzoo', pettingzoo.__version__)"
	$(OLDEST)/bin/python -m pytest -q -n 2 -p no:cacheprovider $(ENV_TESTS)

# The client libraries' examples (examples/*), each client in a venv of its own built from
# requirements/<name>.txt (their pins clash: docs/ecosystem.md); torch stays at $(TORCH).
CLIENTS := clients benchmarl agilerl

.venv-%/.installed: requirements/%.txt pyproject.toml
	$(PYTHON) -m venv .venv-$*
	.venv-$*/bin/python -m pip install --quiet --upgrade pip
	.venv-$*/bin/python -m pip install --quiet $(TORCH)
	.venv-$*/bin/python -m pip install --quiet -r requirements/$*.txt
	.venv-$*/bin/python -m pip install --quiet --no-deps -e .
	.venv-$*/bin/python -c "import torch; assert torch.__version__.startswith('2.13.0'), torch.__version__"
	@touch $@

test-clients: setup $(foreach c,$(CLIENTS),.venv-$(c)/.installed)
	$(BIN)/python -m pytest -q -m clients tests/test_clients.py

# The main job: a short scripted-baseline benchmark printing a D/C table.
demo: setup
	$(BIN)/python -m baselines.benchmark

# Every strategy and regime at full scale (500,000 ticks).
bench: setup
	$(BIN)/python benchmarks/speed.py

# Compiled numba code lives under ~/.cache/ccpp_env/numba-<hash of the compiled code>.
clean-cache:
	rm -rf "$${XDG_CACHE_HOME:-$$HOME/.cache}/ccpp_env"

clean: clean-cache
	rm -rf $(VENV) $(OLDEST) $(foreach c,$(CLIENTS),.venv-$(c)) .pytest_cache .mypy_cache \
		.ruff_cache *.egg-info
