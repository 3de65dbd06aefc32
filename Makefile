# Set-up and everyday commands. Only python3 (>= 3.11) is assumed on the machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: help demo test bench lint clean

help:
	@echo "make demo   - create .venv, install, run the main job (static, BSC, tool change, stability), out/report.md"
	@echo "make test   - create .venv, install, run every test (notebooks included)"
	@echo "make bench  - run the benchmarks, write out/bench.json"
	@echo "make lint   - ruff on the package and tests"

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip >/dev/null
	$(PY) -m pip install -e ".[dev]"
	touch $(STAMP)

demo: $(STAMP)
	$(PY) -m basesense.diagrams demo --out out

# Every core (tests/conftest.py: the longest first, a module fixture's tests on one worker).
test: $(STAMP)
	$(PY) -m pytest -q -n auto --dist loadgroup --durations=15

bench: $(STAMP)
	$(PY) -m tests.benchmarks.bench_hold_pose --out out/bench.json
	$(PY) -m tests.benchmarks.bench_sweep --out out/bench_sweep.json
	$(PY) -m tests.benchmarks.bench_estimators --out out/bench_estimators.json
	$(PY) -m tests.benchmarks.bench_tracking --out out/bench_tracking.json
	$(PY) -m tests.benchmarks.bench_speed --out out/bench_speed.json
	$(PY) -m tests.benchmarks.bench_titan2 --out out/bench_titan2.json
	$(PY) -m tests.benchmarks.bench_context_gains --out out/bench_context_gains.json
	$(PY) -m tests.benchmarks.bench_cluster --out out/bench_cluster.json

lint: $(STAMP)
	$(VENV)/bin/ruff check plants systems diagrams tests
	$(VENV)/bin/ruff format --check plants systems diagrams tests

clean:
	rm -rf $(VENV) out
