# Finger-Eye: `make demo` runs the main job, `make test` runs the tests.
# Each does the whole set-up when needed (Debian packages, virtualenv, project) and is quick after.
SHELL := /bin/bash
# Debian's own Python, so that Debian's python3-louis and python3-brlapi match its ABI.
PYTHON ?= /usr/bin/python3
VENV := .venv
STAMP_DEPS := $(VENV)/.deps-stamp
STAMP_PY := $(VENV)/.py-stamp
BIN := $(VENV)/bin
export OMP_THREAD_LIMIT ?= 1

.PHONY: all setup demo test lint typecheck unit bench doctor clean

all: test

$(STAMP_DEPS): packaging/install-deps.sh packaging/languages.conf
	bash packaging/install-deps.sh $(if $(LANGUAGES),--languages $(LANGUAGES))
	@mkdir -p $(VENV) && touch $@

$(STAMP_PY): $(STAMP_DEPS) pyproject.toml packaging/link-debian-modules.sh
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	bash packaging/link-debian-modules.sh $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --upgrade "pip>=23"
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e ".[dev]"
	@touch $@

setup: $(STAMP_PY)

demo: setup
	$(BIN)/fingereye demo

doctor: setup
	$(BIN)/fingereye doctor

lint: setup
	$(BIN)/ruff check app drivers vision profiles tests benchmarks
	$(BIN)/ruff format --check app drivers vision profiles tests benchmarks

typecheck: setup
	$(BIN)/mypy

unit: setup
	$(BIN)/python -m pytest -q

test: lint typecheck unit

bench: setup
	$(BIN)/python -m benchmarks

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .mypy_cache .ruff_cache
