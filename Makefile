# The project's two commands. Each creates .venv when it is missing and installs into it;
# nothing outside the repository is needed.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: demo test test-quick clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# `make demo`: install the package and run the main job on the bundled robots.
demo: $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	$(BIN)/pkm-ked demo

# Two test processes share the two cores; one BLAS thread each, since small LAPACK calls
# slow down by orders of magnitude when threads oversubscribe the cores.
TEST_ENV := OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1

# `make test`: install with the test extras and run the whole suite (both cores).
test: $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"
	$(TEST_ENV) $(BIN)/python -m pytest -n 2 -q

# The quick subset: everything but the runs marked slow.
test-quick: $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"
	$(TEST_ENV) $(BIN)/python -m pytest -n 2 -q -m "not slow"

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .hypothesis
