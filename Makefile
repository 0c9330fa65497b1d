# Two entry points, each installing what it needs into .venv:
#   make reproduce   run the main job (results/)
#   make test        run the whole test suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: reproduce kvlcc2 test test-fast lint benchmark benchmark-identify clean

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

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy

benchmark: $(STAMP)
	$(BIN)/python benchmarks/bench_simulate.py

benchmark-identify: $(STAMP)
	$(BIN)/python benchmarks/bench_identify.py

clean:
	rm -rf $(VENV) results .pytest_cache
