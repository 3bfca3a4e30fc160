# Two commands do all the set-up on a fresh machine:
#   make run   - creates .venv, installs flocke, runs a short default training run, prints its summary
#   make test  - installs the test extras (PPO, cluster, viz, Brian2, system packages) and runs the suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP_RUN := $(VENV)/.installed-run
STAMP_TEST := $(VENV)/.installed-test

.PHONY: run test test-slow lint format bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP_RUN): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e .
	touch $@

$(STAMP_TEST): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e '.[all]'
	./scripts/install-system-deps.sh
	touch $@ $(STAMP_RUN)

run: $(STAMP_RUN)
	$(BIN)/flocke run

test: $(STAMP_TEST)
	$(BIN)/python -m pytest -q; rc=$$?; [ $$rc -eq 5 ] && rc=0; exit $$rc

test-slow: $(STAMP_TEST)
	$(BIN)/python -m pytest -q -m slow; rc=$$?; [ $$rc -eq 5 ] && rc=0; [ $$rc -eq 0 ] || exit $$rc; \
	FLOCKE_FUZZ_EXAMPLES=1000 $(BIN)/python -m pytest -q tests/test_config_fuzz.py

lint: $(STAMP_TEST)
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples

format: $(STAMP_TEST)
	$(BIN)/ruff format src tests benchmarks examples
	$(BIN)/ruff check --fix src tests benchmarks examples

bench: $(STAMP_TEST)
	$(BIN)/python benchmarks/bench_env.py
	$(BIN)/python benchmarks/bench_brain.py

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache .ruff_cache
