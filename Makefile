# Surveyless — the two commands of the README, and a few for development.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
HOST ?= 127.0.0.1
PORT ?= 8000

# Every dependency (the app's and the test and bench extras') is pinned, with hashes, in
# requirements.lock; the app itself is installed on top without resolving again.
LOCK ?= requirements.lock
# The app's own dependencies alone, at the same versions (the container image installs these).
APP_LOCK ?= requirements-app.lock

.PHONY: run test install install-test lint bench docs lock clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

install: $(BIN)/python
	$(BIN)/pip install --quiet -r $(LOCK)
	$(BIN)/pip install --quiet --no-deps -e .

install-test: install

## Install and run the app on SQLite, with the demo site seeded on first run.
run: install
	$(BIN)/surveyless serve --demo --host $(HOST) --port $(PORT)

## Install and run every test (browser tests skip without Chromium, except in CI), in parallel
## on up to 4 cores (pytest-xdist; each worker has its own databases, the browser tests share
## one worker). TEST_ARGS= runs them in one process.
TEST_ARGS ?= -n auto --maxprocesses 4 --dist loadgroup
test: install-test
	$(BIN)/pytest $(TEST_ARGS)

lint: install-test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

## Benchmarks: figures as ratios against a baseline measured in the same run.
bench: install-test
	$(BIN)/python -m benchmarks

## Regenerate docs/thesis-vs-computed.md from the code.
docs: install
	$(BIN)/python -m app.thesis_report > docs/thesis-vs-computed.md

## Re-resolve requirements.lock from pyproject.toml (uv in a throwaway venv), e.g. to upgrade.
lock:
	tools=$$(mktemp -d) && trap 'rm -rf "$$tools"' EXIT && \
	$(PYTHON) -m venv "$$tools" && "$$tools/bin/pip" install --quiet uv && \
	"$$tools/bin/uv" pip compile pyproject.toml --extra test --extra bench --generate-hashes \
		--universal --python-version 3.11 --custom-compile-command "make lock" \
		--annotation-style line --quiet -o $(LOCK) && \
	"$$tools/bin/uv" pip compile pyproject.toml -c $(LOCK) --generate-hashes \
		--universal --python-version 3.11 --custom-compile-command "make lock" \
		--annotation-style line --quiet -o $(APP_LOCK)

clean:
	rm -rf $(VENV) var test-artifacts .pytest_cache .mypy_cache .ruff_cache
