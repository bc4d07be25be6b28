# TrackBench: every target creates .venv and installs what it needs first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

NODE_BIN := node_modules/.bin
NODE_STAMP := node_modules/.installed
CHROMIUM := /usr/bin/chromium
OPENSSL := /usr/bin/openssl
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: install test test-fast lint bench run clean debian

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

# the frontend's checkers (package.json, versions pinned by package-lock.json): eslint, prettier
# and tsc over the JSDoc types (jsconfig.json); the dashboard itself needs no node: plain ES
# modules served as they are
$(NODE_STAMP): package.json package-lock.json
	@command -v npm >/dev/null || { echo "make: the frontend's checks need Node.js 20+ and npm"; exit 2; }
	npm ci --no-audit --no-fund --loglevel=error
	touch $(NODE_STAMP)

FRONTEND_CHECKED := frontend tests/frontend eslint.config.js

lint: $(STAMP) $(NODE_STAMP)
	$(BIN)/ruff check backend tests benchmarks
	$(BIN)/ruff format --check backend tests benchmarks
	$(BIN)/mypy
	$(NODE_BIN)/eslint $(FRONTEND_CHECKED)
	$(NODE_BIN)/prettier --check --log-level warn $(FRONTEND_CHECKED)
	$(NODE_BIN)/tsc -p jsconfig.json

# Debian's packages the tests use: chromium (the browser tier: Playwright never downloads a
# browser here), openssl (the TLS test's certificate), postgresql (its server binaries:
# tests/postgres.py starts a throwaway cluster), docker-compose (its `config` checks
# docker-compose.yml; no engine is installed or started)
POSTGRES_SERVER := $(firstword $(wildcard /usr/lib/postgresql/*/bin/initdb))
COMPOSE := /usr/bin/docker-compose
APT_GET := $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get
debian:
	@test -x $(CHROMIUM) -a -x $(OPENSSL) -a -n "$(POSTGRES_SERVER)" -a -x $(COMPOSE) || \
		($(APT_GET) update -qq && \
		$(APT_GET) install -y -qq chromium openssl postgresql && \
		$(APT_GET) install -y -qq --no-install-recommends docker-compose)

# every tier (pyproject.toml's markers): unit, api, system, browser (realtime within system);
# every test's outcome and duration also in artifacts/pytest.xml and pytest-realtime.xml (JUnit),
# for the suite's budget.
# The suite is CPU-bound (serially 88 % of a core: a service, its twin and worker take turns),
# so all but the realtime tests run in TEST_WORKERS processes, a module's tests in one of them
# (its service started once): four API modules took 109 s against 158 s serially, and `.ci/run`
# on a clean clone 13.5 min (16.7 beside a CPU hog). The realtime tests (their subject is the
# wall clock) then run alone, so no other test loads their bounds.
TEST_WORKERS ?= 2
PYTEST := TRACKBENCH_TEST_DEBIAN=required $(BIN)/python -m pytest
test: lint debian
	node --test tests/frontend/
	$(PYTEST) -n $(TEST_WORKERS) --dist loadfile -m "not realtime" --durations=20 \
		--junitxml=artifacts/pytest.xml
	$(PYTEST) -m realtime --durations=5 --junitxml=artifacts/pytest-realtime.xml

# the tiers without processes or a browser, for the edit-test loop (issue 16: ≤ 2 min)
test-fast: $(STAMP)
	node --test tests/frontend/
	$(BIN)/python -m pytest -m "unit or api"

bench: $(STAMP) debian
	$(BIN)/python -m benchmarks

clean:
	rm -rf $(VENV) node_modules .pytest_cache .mypy_cache .ruff_cache .hypothesis artifacts

# the whole system on http://127.0.0.1:8000: migrations, the bench twin, the API and dashboard
run: $(STAMP)
	$(BIN)/trackbench serve
