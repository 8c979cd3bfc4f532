# The two commands of the README: `make demo` runs the main job, `make test` the tests.
# Both create and reuse .venv and install everything into it.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl

.PHONY: demo test bench lint clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[dev]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/autograsp demo --out runs/demo

test: $(STAMP)
	$(BIN)/python -m pytest

# Every recorded benchmark at the README's size into benchmarks/results/ (about an hour
# on 2 cores; the public arms fetched from PyPI first), then the README's figure tables.
bench: $(STAMP)
	PY=$(BIN)/python benchmarks/arms/get_robosuite_arms.sh
	$(BIN)/autograsp bench record --results benchmarks/results
	$(BIN)/autograsp bench readme --results benchmarks/results

# ruff; the layering contracts of ../shared/ARCHITECTURE.md (pyproject's importlinter);
# mypy over src/.
lint: $(STAMP)
	$(BIN)/ruff check src tests
	$(BIN)/lint-imports
	$(BIN)/mypy

clean:
	rm -rf $(VENV) runs
