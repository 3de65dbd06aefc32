# Set-up and everyday commands. Only python3 (>= 3.11) is assumed on the machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: help demo test bench lint docs clean

help:
	@echo "make demo   - create .venv, install, run the main job (static, BSC, tool change, stability), out/report.md"
	@echo "make test   - create .venv, install, run every test (notebooks included)"
	@echo "make bench  - run the benchmarks, write out/bench.json"
	@echo "make lint   - ruff on the package and tests"
	@echo "make docs   - the documentation site into site/ (warnings are errors; runs the notebooks, ~5 min)"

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
	$(PY) -m tests.benchmarks.bench_design --out out/bench_design.json

DOCS_STAMP := $(VENV)/.docs-installed
$(DOCS_STAMP): pyproject.toml $(STAMP)
	$(PY) -m pip install -e ".[docs]"
	touch $(DOCS_STAMP)

# The pages read off the code and the executed notebooks (docs/generate.py), then the site, warnings as errors.
docs: $(DOCS_STAMP)
	$(PY) docs/generate.py --notebooks
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

lint: $(STAMP)
	$(VENV)/bin/ruff check plants systems diagrams tests docs/generate.py
	$(VENV)/bin/ruff format --check plants systems diagrams tests docs/generate.py

clean:
	rm -rf $(VENV) out site build docs/generated docs/api docs/notebooks
