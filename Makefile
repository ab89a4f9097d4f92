# The two commands of the README:
#   make demo   -> set up .venv, reproduce the paper on the default vehicle (report + figures in out/)
#   make test   -> set up .venv, run the fast suite, then the slow-marked suite
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-fast lint bench venv clean

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[test]"
	@touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/jaxhsv reproduce --out out

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadgroup -q
	@$(BIN)/python -m pytest -n 2 --dist loadgroup -q -m slow; rc=$$?; if [ $$rc -eq 5 ]; then echo "no slow tests collected"; rc=0; fi; exit $$rc

test-fast: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadgroup -q

lint: $(STAMP)
	$(BIN)/ruff check jaxhsv tests benchmarks scripts examples
	$(BIN)/ruff format --check jaxhsv tests benchmarks scripts examples

bench: $(STAMP)
	$(BIN)/python -m benchmarks.run

clean:
	rm -rf $(VENV) out .pytest_cache
