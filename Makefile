# Selvedge — every install step lives here. Targets are idempotent.
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
DEMO_DIR ?= demo-out
# Debian's Chromium, for the browser tests (tests/browser drive it through Playwright; Playwright's own
# browser downloads are never used: `playwright install` cannot reach its servers here).
CHROMIUM ?= /usr/bin/chromium
# Debian's PostgreSQL 15 server binaries, for the catalogue tests' throw-away servers (tests/pgserver.py
# runs initdb and pg_ctl from here; no server is installed as a service or started by make).
PG_BIN ?= /usr/lib/postgresql/15/bin
# The web front end (web/): its npm packages, and its build into the Python package, which
# `selvedge serve` serves by default.
WEB := web
NPM_STAMP := $(WEB)/node_modules/.npm-ci.stamp
FRONTEND := src/selvedge/server/frontend
FRONTEND_SOURCES := $(shell find $(WEB)/src) $(addprefix $(WEB)/,index.html bench.html gltf-preview.html vite.config.ts tsconfig.json package-lock.json)

.PHONY: install demo test test-tools bench bench-tools lock clean

install: $(STAMP) $(CHROMIUM) $(PG_BIN)/pg_ctl $(FRONTEND)/index.html test-tools

# Rebuilt only when the lock or the package metadata change.
$(STAMP): requirements.lock pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check --require-hashes -r requirements.lock
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	@touch $(STAMP)

# Installed only when missing (apt needs root: a non-root user is told what to run).
$(CHROMIUM):
	@if [ "$$(id -u)" != 0 ]; then \
		echo "$(CHROMIUM) is missing and installing it needs root: run 'sudo apt-get update && sudo apt-get install -y --no-install-recommends chromium', then make again" >&2; \
		exit 1; \
	fi
	apt-get update
	DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends chromium
	@test -x $(CHROMIUM) || { echo "apt-get installed chromium but $(CHROMIUM) is still missing" >&2; exit 1; }

# Installed only when missing, like Chromium.  The package's own cluster (and the service that starts it) is
# not used: the tests make and stop their own servers.
$(PG_BIN)/pg_ctl:
	@if [ "$$(id -u)" != 0 ]; then \
		echo "$(PG_BIN)/pg_ctl is missing and installing it needs root: run 'sudo apt-get update && sudo apt-get install -y --no-install-recommends postgresql-15', then make again" >&2; \
		exit 1; \
	fi
	apt-get update
	DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends postgresql-15
	@test -x $(PG_BIN)/pg_ctl || { echo "apt-get installed postgresql-15 but $(PG_BIN)/pg_ctl is still missing" >&2; exit 1; }

# `npm ci` again only when the lock changes (it empties node_modules, then the stamp is written).
$(NPM_STAMP): $(WEB)/package-lock.json
	@command -v npm >/dev/null || { echo "npm is missing: the front end needs Node.js >= 20.19 with npm" >&2; exit 1; }
	cd $(WEB) && SCARF_ANALYTICS=false npm ci --no-audit --no-fund --loglevel=error
	@touch $@

# Vite empties $(FRONTEND) and writes it anew; its index.html is the stamp. Listing the folders of
# web/src too makes a removed or renamed file count as a change.
$(FRONTEND)/index.html: $(FRONTEND_SOURCES) $(NPM_STAMP)
	cd $(WEB) && npm run build --silent -- --logLevel warn
	@touch $@

demo: install
	$(VENV)/bin/selvedge demo $(DEMO_DIR)

# The front end's unit tests (Vitest) and type check, the Python static checks (ruff: pyflakes and bugbear;
# mypy with the pydantic plugin), then the Python tests (tests/browser included: they drive the built front
# end in Chromium), last so that pytest's summary closes the output. All run; the target fails if any did.
test: install
	@status=0; \
	npm --prefix $(WEB) test || status=1; \
	npm --prefix $(WEB) run typecheck || status=1; \
	$(VENV)/bin/ruff check src tests bench || status=1; \
	$(VENV)/bin/mypy || status=1; \
	$(PY) -m pytest -n 2 -q || status=1; \
	exit $$status

# The benchmarks' own tools, built from their Go modules into .tools/bin (gitignored): vegeta, the open-loop
# load generator of bench/search. Rebuilt only when the pinned version changes (one stamp file per version).
TOOLS := .tools/bin
GO ?= $(shell command -v go 2>/dev/null || echo /usr/local/go/bin/go)
VEGETA_VERSION := v12.13.0
VEGETA_STAMP := $(TOOLS)/.vegeta-$(VEGETA_VERSION)

bench-tools: $(VEGETA_STAMP)

# The tests' own tool, built the same way and part of `make install`: versitygw, the S3 server the blob
# tests start on loopback (tests/s3server.py). Its Go module cache and build cache stay in .tools too.
VERSITYGW_VERSION := v1.8.0
VERSITYGW_STAMP := $(TOOLS)/.versitygw-$(VERSITYGW_VERSION)
GO_ENV = GOBIN=$(abspath $(TOOLS)) GOPATH=$(abspath .tools/go) GOMODCACHE=$(abspath .tools/go/pkg/mod) \
	GOCACHE=$(abspath .tools/go-cache) GOFLAGS=-modcacherw

test-tools: $(VERSITYGW_STAMP)

ifeq ($(wildcard $(TOOLS)/versitygw),)
.PHONY: $(VERSITYGW_STAMP)
endif

$(VERSITYGW_STAMP):
	@test -x "$(GO)" || { echo "the blob tests need versitygw, built by Go (go install from the Go module proxy): $(GO) is missing" >&2; exit 1; }
	@mkdir -p $(TOOLS)
	$(GO_ENV) $(GO) install github.com/versity/versitygw/cmd/versitygw@$(VERSITYGW_VERSION)
	@rm -f $(TOOLS)/.versitygw-*
	@touch $@

# A missing binary rebuilds even when the stamp is there.
ifeq ($(wildcard $(TOOLS)/vegeta),)
.PHONY: $(VEGETA_STAMP)
endif

$(VEGETA_STAMP):
	@test -x "$(GO)" || { echo "bench-tools needs Go (go install builds vegeta from the Go module proxy): $(GO) is missing" >&2; exit 1; }
	@mkdir -p $(TOOLS)
	GOBIN=$(abspath $(TOOLS)) $(GO) install -ldflags="-X main.Version=$(VEGETA_VERSION)" github.com/tsenart/vegeta/v12@$(VEGETA_VERSION)
	@rm -f $(TOOLS)/.vegeta-*
	@touch $@

# Benchmarks (not part of `make test`): the capture engine, its solvers, light calibration and real-rig figures,
# the measured material's fit and re-solve,
# the catalogue service, the 3D viewer, the exports, the catalogue page, the blob stores (folder against S3).
# Each exits non-zero when it misses a target or cannot run; all run, and the target fails if any did.
bench: install bench-tools
	@status=0; \
	$(PY) bench/run.py || status=1; \
	$(PY) bench/solvers/run.py || status=1; \
	$(PY) bench/calibration/run.py || status=1; \
	$(PY) bench/rigs/run.py || status=1; \
	$(PY) bench/material/timing.py || status=1; \
	$(PY) bench/catalogue/run.py || status=1; \
	$(PY) bench/viewer/run.py || status=1; \
	$(PY) bench/interchange/run.py || status=1; \
	$(PY) bench/pages/run.py || status=1; \
	$(PY) bench/search/run.py || status=1; \
	$(PY) bench/blobs/run.py || status=1; \
	exit $$status

# Regenerate requirements.lock on Python 3.11 (needs uv in the venv: pip install uv).
lock:
	$(PY) -m pip install --quiet uv
	$(VENV)/bin/uv pip compile pyproject.toml --extra dev --python-version 3.11 --generate-hashes -o requirements.lock

clean:
	rm -rf $(VENV) $(DEMO_DIR) .pytest_cache $(WEB)/node_modules $(FRONTEND)
