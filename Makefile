# `make run` starts the lab, `make test` installs what the tests drive, lints and runs the tests;
# both set up .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
HOST ?= 127.0.0.1
PORT ?= 8000
# Python may write its bytecode caches: with PYTHONDONTWRITEBYTECODE set (some images set it) every
# server a test starts compiled the app again, and pytest rewrote ~330 modules' asserts (its own and
# the plugins') at every collection: 80 s of collection became 25 s once the caches could be kept.
unexport PYTHONDONTWRITEBYTECODE

.PHONY: run classroom deps check test lint types format lock bench clean

$(BIN)/python:
	@echo "make: creating the virtual environment $(VENV) (once)"
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Reinstall only when the project's metadata changes (editable install: code edits need none).
# pip speaks (what it fetches and installs): the first install takes minutes on a fresh machine.
# requirements.lock pins every package (and what it pulls in) to the versions the tests passed with.
$(VENV)/.installed-run: pyproject.toml requirements.lock | $(BIN)/python
	@echo "make: installing rplab and its dependencies into $(VENV) (once, again only when pyproject.toml or requirements.lock changes)"
	$(BIN)/python -m pip install -c requirements.lock -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml requirements.lock | $(BIN)/python
	@echo "make: installing rplab, its dependencies and the test tools into $(VENV) (once, again only when pyproject.toml or requirements.lock changes)"
	$(BIN)/python -m pip install -c requirements.lock -e '.[test]'
	touch $@ $(VENV)/.installed-run

run: $(VENV)/.installed-run
	$(BIN)/rplab serve --host $(HOST) --port $(PORT)

# Classroom mode binds this machine's network address unless HOST is given on the command line.
classroom: $(VENV)/.installed-run
	$(BIN)/rplab serve --classroom --port $(PORT) $(if $(filter command line,$(origin HOST)),--host $(HOST))

# lint-imports: the layers of [tool.importlinter] in pyproject.toml (no cache written: it takes 0.5 s).
lint: $(VENV)/.installed-test
	$(BIN)/ruff check app tests bench
	$(BIN)/ruff format --check app tests bench
	$(BIN)/mypy
	$(BIN)/lint-imports --no-cache

# The packages of [tool.mypy] files in pyproject.toml.
types: $(VENV)/.installed-test
	$(BIN)/mypy

# The fast tier while working: lint, types and the unit tests (no server process, no browser, none of
# the files measured slow; tests/conftest.py sets those markers from each file).
UNIT := not browser and not live and not slow
# Two workers: the unit tier starts no server and no browser, so nothing in it can starve on two cores.
CHECK_WORKERS ?= 2
check: lint
	$(BIN)/python -m pytest -q -m "$(UNIT)" $(if $(filter 0,$(CHECK_WORKERS)),,-n $(CHECK_WORKERS) --dist loadgroup)

format: $(VENV)/.installed-test
	$(BIN)/ruff format app tests bench
	$(BIN)/ruff check --fix app tests bench

# The programs some tests drive for real (Chromium, redis-server, caddy, Maxima, axe-core): installed
# where this machine allows (apt-get as root, npm), else one line each on what skips and how to get it.
deps:
	@sh tools/deps.sh

# Two xdist workers, a file at a time each (the files that drive Chromium all on one worker, the fuzz's
# operations on either): 20 min against 30 in one process on this 2-core machine. Browser tabs draw 3
# frames/s, waits end on events, and a test reads only its own part of a shared server's log, so a
# starved lab test no longer fails the ones after it. TEST_WORKERS=0 runs in one process.
TEST_WORKERS ?= 2
test: deps lint
	$(BIN)/python -m pytest $(if $(filter 0,$(TEST_WORKERS)),,-n $(TEST_WORKERS) --dist loadgroup)

$(VENV)/.installed-bench: pyproject.toml requirements.lock $(VENV)/.installed-test
	$(BIN)/python -m pip install --quiet -c requirements.lock -e '.[test,bench]'
	touch $@

bench: $(VENV)/.installed-bench
	$(BIN)/python -m bench

# requirements.lock again from pyproject.toml: the versions it pins are kept where pyproject still
# allows them; `make lock UPGRADE=1` takes the newest PyPI has. Then `make test` installs and tests them.
lock: $(VENV)/.installed-test
	$(BIN)/uv pip compile pyproject.toml --extra test --extra bench --universal --python-version 3.11 \
		$(if $(UPGRADE),--upgrade) -o requirements.lock

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis test-artifacts
