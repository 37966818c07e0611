# spacerobot: common tasks. `make help` lists them.
PYTHON ?= python3
N_MODES ?= 1 2 3 4 5 6 7 8
STIFFENED_MODES ?= 3 5

.PHONY: help install test-deps derive test test-fast lint summary bench sweeps convergence warmup clean

help:
	@echo "make install   install the package to run it (editable; sweeps on Dask: pip install -e '.[sweep]')"
	@echo "make test-deps install the test and lint tools (make test and make lint do it when missing)"
	@echo "make derive    regenerate generated/ from derive/ (N_MODES='1 2 3 4 5 6 7 8', STIFFENED_MODES='3 5') and generated/spatial"
	@echo "make test      run the whole test suite (2 processes)"
	@echo "make warmup    compile what case1 runs, ahead, on every core"
	@echo "make test-fast the test suite without the tests marked slow"
	@echo "make summary   print the model summary (sizes, frequencies, kernel timings)"
	@echo "make bench     run the benchmark: prints a table, writes bench.json and bench_modes.png"
	@echo "make sweeps    run the shipped sweeps (mismatch, docking, saturation, delay) on 2 local workers into sweeps/"
	@echo "make convergence  the modal convergence study: prints its tables, writes docs/figures/convergence_*"
	@echo "make lint      ruff: lint and check the formatting"
	@echo "make clean     remove build files and Numba caches (the source-keyed ones in"
	@echo "               XDG_CACHE_HOME/spacerobot, ~/.cache/spacerobot by default)"

install:
	$(PYTHON) -m pip install -e .

# the tools of make test and make lint, installed only when one is missing
test-deps:
	@$(PYTHON) -c "import pytest, xdist, hypothesis, distributed, ruff, pinocchio" 2>/dev/null || \
		$(PYTHON) -m pip install -e ".[test]"

derive:
	$(PYTHON) -m derive --modes $(N_MODES) --stiffened $(STIFFENED_MODES) --out generated
	$(PYTHON) -m derive.spatial --out generated/spatial

test: test-deps
	$(PYTHON) -m pytest -q

test-fast: test-deps
	$(PYTHON) -m pytest -q -m "not slow"

summary:
	$(PYTHON) -m spacerobot

bench:
	$(PYTHON) -m benchmarks.bench --out bench.json

sweeps:
	@$(PYTHON) -c "import distributed" 2>/dev/null || $(PYTHON) -m pip install -e ".[sweep]"
	$(PYTHON) -m spacerobot.sweep mismatch --out sweeps/mismatch
	$(PYTHON) -m spacerobot.sweep docking --out sweeps/docking
	$(PYTHON) -m spacerobot.sweep saturation --out sweeps/saturation
	$(PYTHON) -m spacerobot.sweep delay --out sweeps/delay

warmup:
	$(PYTHON) -m spacerobot warmup case1

convergence:
	$(PYTHON) -m spacerobot convergence --out docs/figures

lint: test-deps
	$(PYTHON) -m ruff check .
	$(PYTHON) -m ruff format --check .

clean:
	rm -rf build dist *.egg-info .pytest_cache .hypothesis .ruff_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
	find . -name "*.nbi" -o -name "*.nbc" | xargs rm -f
	rm -rf "$${XDG_CACHE_HOME:-$$HOME/.cache}/spacerobot"
