# Selvedge — every install step lives here. Targets are idempotent.
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
DEMO_DIR ?= demo-out

.PHONY: install demo test bench lock clean

install: $(STAMP)

# Rebuilt only when the lock or the package metadata change.
$(STAMP): requirements.lock pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check --require-hashes -r requirements.lock
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	@touch $(STAMP)

demo: install
	$(VENV)/bin/selvedge demo $(DEMO_DIR)

test: install
	$(PY) -m pytest -n 2 -q

# Benchmarks (not part of `make test`): the capture engine, then the catalogue service.
# Each exits non-zero when it misses a target; both always run, and the target fails if either did.
bench: install
	@status=0; $(PY) bench/run.py || status=1; $(PY) bench/catalogue/run.py || status=1; exit $$status

# Regenerate requirements.lock on Python 3.11 (needs uv in the venv: pip install uv).
lock:
	$(PY) -m pip install --quiet uv
	$(VENV)/bin/uv pip compile pyproject.toml --extra dev --python-version 3.11 --generate-hashes -o requirements.lock

clean:
	rm -rf $(VENV) $(DEMO_DIR) .pytest_cache
