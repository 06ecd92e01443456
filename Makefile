# iicontrol: two commands.
#   make reproduce   set up .venv (if missing), install, run every shipped scenario into out/
#   make test        same set-up, then the test suite (tests marked slow: make test-slow)
#   make docs        the documentation site (pages and API reference) into site/
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
# scenarios reproduced at once by make reproduce (the numbers do not depend on it)
JOBS ?= 2

.PHONY: reproduce test test-slow setup lint bench docs clean

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[all]"
	@touch $(STAMP)

setup: $(STAMP)

reproduce: $(STAMP)
	$(BIN)/iicontrol reproduce --out out --jobs $(JOBS)

# the two test processes keep both cores busy: figures are drawn in the test process itself
test: $(STAMP)
	IICONTROL_FIGURE_WORKERS=1 $(BIN)/python -m pytest -q -n 2 --dist loadfile -m "not slow"

test-slow: $(STAMP)
	IICONTROL_FIGURE_WORKERS=1 $(BIN)/python -m pytest -q -n 2 --dist loadfile -m slow

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_engine.py

docs: $(STAMP)
	$(BIN)/mkdocs build --strict --site-dir site

clean:
	rm -rf out site .pytest_cache
