# Quick start: `make demo` sees, plans, executes and checks part1; `make test` runs the whole suite.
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

# The card's pipeline on part1: the palm camera's image, the plan and its plot, then the best
# grasp executed in the cell (probing, six finger positions, lift), loaded, shaken and judged,
# with its Meshcat recording (about a minute on a 2-core machine).
demo: $(STAMP)
	mkdir -p out
	$(BIN)/drakegrasp plan --scene part1 --save-image out/camera.png --plot out/plan.png
	$(BIN)/drakegrasp verify --scene part1 --check full --html out/demo.html
	@echo "camera image out/camera.png, plan plot out/plan.png, recording out/demo.html"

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
