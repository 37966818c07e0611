# spacerobot: common tasks. `make help` lists them.
PYTHON ?= python3
N_MODES ?= 1 2 3 4 5 6 7 8

.PHONY: help install derive test test-fast summary bench sweeps clean

help:
	@echo "make install   install the package with its test dependencies (editable)"
	@echo "make derive    regenerate generated/ from derive/ (N_MODES='1 2 3 4 5 6 7 8')"
	@echo "make test      run the whole test suite"
	@echo "make test-fast the test suite without the tests marked slow"
	@echo "make summary   print the model summary (sizes, frequencies, kernel timings)"
	@echo "make bench     run the benchmark: prints a table, writes bench.json and bench_modes.png"
	@echo "make sweeps    run the shipped sweeps (mismatch, docking) on 2 local workers into sweeps/"
	@echo "make clean     remove build files and Numba caches (needed after editing a compiled"
	@echo "               module that others call: Numba does not notice a callee's change)"

install:
	$(PYTHON) -m pip install -e ".[test]"

derive:
	$(PYTHON) -m derive --modes $(N_MODES) --out generated

test:
	$(PYTHON) -m pytest -q

test-fast:
	$(PYTHON) -m pytest -q -m "not slow"

summary:
	$(PYTHON) -m spacerobot

bench:
	$(PYTHON) -m benchmarks.bench --out bench.json

sweeps:
	$(PYTHON) -m spacerobot.studies.sweep mismatch --out sweeps/mismatch
	$(PYTHON) -m spacerobot.studies.sweep docking --out sweeps/docking

clean:
	rm -rf build dist *.egg-info .pytest_cache .hypothesis
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
	find . -name "*.nbi" -o -name "*.nbc" | xargs rm -f
