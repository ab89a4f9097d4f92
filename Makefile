# The two commands of the README:
#   make demo   -> set up .venv, reproduce the paper on the default vehicle (report + figures in out/)
#   make test   -> set up .venv, run the fast suite and the slow-marked suite (one session)
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# `make demo` needs the package and its runtime dependencies only; the test extra (pytest,
# playwright, the independent oracles) is installed by the targets that run tests.
RUNTIME_STAMP := $(VENV)/.installed-runtime

.PHONY: demo test test-fast lint bench venv clean

$(RUNTIME_STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e .
	@touch $(RUNTIME_STAMP)

$(STAMP): pyproject.toml $(RUNTIME_STAMP)
	$(BIN)/python -m pip install -q -e ".[test]"
	@touch $(STAMP)

venv: $(STAMP)

demo: $(RUNTIME_STAMP)
	$(BIN)/jaxhsv reproduce --out out

# One xdist session over the fast suite and the slow-marked checks together (heaviest first,
# tests/conftest.py), so neither part waits on the other's last long test; `make test-fast` is
# the fast suite alone. Exit status 5 (no tests collected) is not a failure.
test: $(STAMP)
	@$(BIN)/python -m pytest -n 2 --dist loadgroup -q -m "slow or not slow"; rc=$$?; if [ $$rc -eq 5 ]; then echo "no tests collected"; rc=0; fi; exit $$rc

test-fast: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadgroup -q

lint: $(STAMP)
	$(BIN)/ruff check jaxhsv tests benchmarks scripts examples
	$(BIN)/ruff format --check jaxhsv tests benchmarks scripts examples

bench: $(STAMP)
	$(BIN)/python -m benchmarks.run

clean:
	rm -rf $(VENV) out .pytest_cache
