# Two entry points, each installing what it needs into .venv:
#   make reproduce   run the main job (results/)
#   make test        run the whole test suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: reproduce test lint benchmark benchmark-identify generate clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,dev,dask]"
	$(BIN)/python -m shipid.warmup
	touch $(STAMP)

reproduce: $(STAMP)
	$(BIN)/shipid reproduce --out results --force

test: $(STAMP)
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy

benchmark: $(STAMP)
	$(BIN)/python benchmarks/bench_simulate.py

benchmark-identify: $(STAMP)
	$(BIN)/python benchmarks/bench_identify.py

generate: $(STAMP)
	$(BIN)/python -c "from shipid.terms import regenerate_compiled_polynomial as g; g()"
	$(BIN)/ruff format src/shipid/dynamics.py

clean:
	rm -rf $(VENV) results .pytest_cache
