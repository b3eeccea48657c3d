# The two commands of the README's quick start: `make studio` and `make test`.
VENV ?= .venv
PYTHON ?= python3
STAMP := $(VENV)/.installed

.PHONY: studio test lint typecheck format-check chromium postgresql bench

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip
	$(VENV)/bin/pip install -q -e '.[test]'
	touch $(STAMP)

studio: $(STAMP)
	$(VENV)/bin/a1studio serve

chromium:
	@command -v chromium >/dev/null 2>&1 || (apt-get update -qq && apt-get install -y -qq chromium)

# The PostgreSQL server binaries for the shared-study test (tests/test_tune_postgres.py starts its own server).
postgresql:
	@ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 || (apt-get update -qq && apt-get install -y -qq postgresql)

test: lint format-check typecheck $(STAMP) chromium postgresql
	$(VENV)/bin/python -m pytest -q -p no:cacheprovider

lint: $(STAMP)
	$(VENV)/bin/ruff check .

typecheck: $(STAMP)
	$(VENV)/bin/mypy

# The whole tree is formatted by `ruff format`; `make test` checks it.
format-check: $(STAMP)
	$(VENV)/bin/ruff format --check .

bench: $(STAMP)
	$(VENV)/bin/a1studio bench --json
