# Every target bootstraps .venv from plain python3 on a fresh machine.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
# Two install steps in one environment: the runtime set (what `make demo` needs) and, on top of
# it, the development set (what `make test` needs).  One environment, because a second one would
# hold a second copy of numpy, scipy, pandas and matplotlib and cost their install again.
RUNTIME := $(VENV)/.runtime
STAMP  := $(VENV)/.installed
OUT    ?= demo-report
# pytest-xdist workers: one per core by default (make test JOBS=1 runs in one process)
JOBS   ?= auto
FAST   := not slow and not postgres and not browser

.PHONY: setup demo check test lint bench clean postgres

$(RUNTIME): pyproject.toml
	@echo "make: installing honed and its runtime dependencies into $(VENV) ..."
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-compile -e .
	@touch $(RUNTIME)

$(STAMP): $(RUNTIME)
	@echo "make: installing the development tools (tests, lint, Dask, PostgreSQL driver) ..."
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

setup: $(STAMP)

# The first run: the runtime set only (no test tools), one line per part of the demo.
demo: $(RUNTIME)
	$(BIN)/honed demo --out $(OUT)
	@echo "report: $(OUT)/index.html"

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/mypy

# The edit-test loop: lint, types and the fast unit/reference/property tests and doctests.
check: lint
	$(BIN)/pytest -n $(JOBS) -m "$(FAST)"

# Everything CI runs (.ci/run calls it): the slow statistical, subprocess, Dask and PostgreSQL
# tests too.  PostgreSQL and Chromium are installed first; their tests fail, never skip, when
# either does not work.
test: lint postgres chromium
	$(BIN)/pytest -n $(JOBS) --dist loadgroup

# PostgreSQL server binaries for the store tests (tests/store/conftest.py starts a throwaway
# cluster): installs Debian's postgresql package when initdb is missing (needs root and apt).
postgres:
	@ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 || command -v initdb >/dev/null 2>&1 || \
	  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >/dev/null; }

# Debian's Chromium for the workbench's browser tests (tests/web, marker `browser`; owner: web):
# installed when /usr/bin/chromium is missing (needs root and apt).  Playwright drives it by
# path; no browser is ever downloaded.
.PHONY: chromium
chromium:
	@test -x /usr/bin/chromium || \
	  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium fonts-dejavu-core >/dev/null; }

bench: $(STAMP)
	$(BIN)/python -m benchmarks

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .mypy_cache .ruff_cache

# Fuzz suite (owner: x3p): tests/fuzz with many examples per generator (random seeds);
# make test runs the same tests with 8 deterministic examples each.
.PHONY: fuzz
FUZZ_EXAMPLES ?= 500
fuzz: $(STAMP)
	HONED_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(BIN)/pytest tests/fuzz -q -p no:cacheprovider
