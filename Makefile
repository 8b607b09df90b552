# Two commands for a fresh machine: `make run` and `make test`.
# Each creates .venv, installs the package, and (as root with apt) the display libraries.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DEB_PACKAGES := xvfb xauth libgl1-mesa-dri libegl1 libxkbcommon-x11-0 libxcb-cursor0 \
	libxcb-icccm4 libxcb-keysyms1 libxcb-shape0 libxcb-render-util0 libxcb-image0

.PHONY: run test venv sysdeps lint bench clean lock test-blender

run: venv sysdeps
	$(BIN)/recipe-editor

test: venv sysdeps
	$(BIN)/ruff check .
	$(BIN)/lint-imports
	$(BIN)/mypy
	$(BIN)/python -m pytest

venv: $(STAMP)

# constraints.txt pins every package to the version the tests were run with (`make lock`).
$(STAMP): pyproject.toml constraints.txt
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "recipe-editor needs Python >= 3.11; set PYTHON=python3.11 (or newer)")'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -c constraints.txt --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[test]'
	touch $(STAMP)

# Refresh constraints.txt with the newest versions pyproject.toml allows; then run `make test`
# and commit the file with the results.
lock:
	rm -rf .venv-lock
	$(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet --upgrade pip
	.venv-lock/bin/python -m pip install --quiet -e '.[test]'
	{ sed -n '/^#/p' constraints.txt; .venv-lock/bin/python -m pip freeze --exclude-editable --all; } > constraints.txt.new
	mv constraints.txt.new constraints.txt
	rm -rf .venv-lock
	@echo "constraints.txt refreshed: run make test, then commit it"

# The Qt window and VTK need an X server (Xvfb when there is no display) and Mesa's GL.
sysdeps:
	@missing=""; for p in $(DEB_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -z "$$missing" ]; then exit 0; fi; \
	if ! command -v dpkg-query >/dev/null 2>&1; then \
	  echo "note: not a Debian system; make sure Xvfb, Mesa GL/EGL and the xcb libraries for Qt are installed."; exit 0; fi; \
	if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "installing display packages:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null \
	    || { echo "error: apt-get could not install:$$missing"; exit 1; }; \
	else \
	  echo "missing Debian packages:$$missing"; \
	  echo "install them with: sudo apt-get install$$missing"; \
	  echo "(window tests are skipped without them)"; \
	fi

# Blender 5.0.1 as a Python module (about 1 GB, Python 3.11 only) and the Khronos glTF
# validator, both under .tools/ (never in .venv); then the tests that drive them.
BLENDER_PYTHON ?= python3.11
TOOLS := .tools
BLENDER_VENV := $(TOOLS)/blender
BPY_VERSION := 5.0.1
GLTF_VALIDATOR_VERSION := 2.0.0-dev.3.10

test-blender: venv $(BLENDER_VENV)/.installed $(TOOLS)/node_modules/gltf-validator/package.json
	RECIPE_EDITOR_BLENDER_PYTHON=$(abspath $(BLENDER_VENV))/bin/python $(BIN)/python -m pytest -s tests/tools

$(BLENDER_VENV)/.installed:
	@command -v $(BLENDER_PYTHON) >/dev/null || { echo "error: bpy $(BPY_VERSION) needs Python 3.11; set BLENDER_PYTHON"; exit 1; }
	test -x $(BLENDER_VENV)/bin/python || $(BLENDER_PYTHON) -m venv $(BLENDER_VENV)
	$(BLENDER_VENV)/bin/python -m pip install --quiet bpy==$(BPY_VERSION)
	touch $@

$(TOOLS)/node_modules/gltf-validator/package.json:
	@command -v npm >/dev/null || { echo "error: the glTF validator needs node and npm"; exit 1; }
	npm install --silent --no-audit --no-fund --prefix $(TOOLS) gltf-validator@$(GLTF_VALIDATOR_VERSION)

lint: venv
	$(BIN)/ruff check .
	$(BIN)/lint-imports
	$(BIN)/mypy

bench: venv sysdeps
	for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) .venv-lock $(TOOLS) .pytest_cache .ruff_cache .mypy_cache .hypothesis
