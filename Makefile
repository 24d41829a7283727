# Quick start: `make demo` plans a built-in example; `make test` runs the whole suite.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-core test-sim bench system-deps clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml setup.py drakegrasp/planning/_kernel.c
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/drakegrasp plan --example square-1 --plot out/square-1.png
	@echo "plot written to out/square-1.png"

# Headless Chromium for the Meshcat export test (Debian package; needs root or sudo).
system-deps:
	@if ! command -v chromium >/dev/null 2>&1; then \
		if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
		$$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq chromium >/dev/null \
		|| echo "warning: could not install chromium; the browser test will be skipped"; \
	fi

test: $(STAMP) system-deps
	$(BIN)/python -m pytest -q

test-core: $(STAMP)
	$(BIN)/python -m pytest -q -m "not sim"

test-sim: $(STAMP) system-deps
	$(BIN)/python -m pytest -q -m sim

bench: $(STAMP)
	$(BIN)/drakegrasp bench --plot out/bench.png

clean:
	rm -rf $(VENV) out build *.egg-info drakegrasp/planning/_kernel*.so
