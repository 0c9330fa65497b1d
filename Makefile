# Two entry points, each installing what it needs into .venv:
#   make reproduce   run the main job (results/)
#   make test        run the whole test suite (make test-all: with the long versions too)
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: reproduce kvlcc2 test test-all test-fast lint benchmark benchmark-identify clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,dev,dask]"
	$(BIN)/python -m shipid.warmup
	touch $(STAMP)

reproduce: $(STAMP)
	$(BIN)/shipid reproduce --out results --force

kvlcc2: $(STAMP)
	$(BIN)/shipid casestudy kvlcc2 --data ../shared/data/kvlcc2 --out results-kvlcc2 --force

test: $(STAMP)
	$(BIN)/python -m pytest

test-all: $(STAMP)
	$(BIN)/python -m pytest -m "long or not long"

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow and not long"

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy

benchmark: $(STAMP)
	$(BIN)/python benchmarks/bench_simulate.py

benchmark-identify: $(STAMP)
	$(BIN)/python benchmarks/bench_identify.py

clean:
	rm -rf $(VENV) results .pytest_cache
