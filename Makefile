# Rigscope: `make run` opens the window on the sample rig; `make test` runs the suite headless.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

# What Qt's xcb platform plugin and VTK's OpenGL need (Debian / Ubuntu names)...
GUI_PACKAGES := libxcb-cursor0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1 libxcb-randr0 \
	libxcb-render-util0 libxcb-xinerama0 libxcb-shape0 libxcb-xkb1 libxkbcommon-x11-0 \
	libegl1 libgl1 libgl1-mesa-dri libfontconfig1 libdbus-1-3
# ...the C compiler that builds skeleton_core's kernels at install...
BUILD_PACKAGES := gcc libc6-dev
# ...SuiteSparse's CHOLMOD, which scikit-sparse builds against (bone heat's factor at a
# million vertices), and OpenBLAS for its supernodal BLAS-3 (the reference BLAS is slow)...
CHOLMOD_PACKAGES := libsuitesparse-dev libopenblas0-pthread
# scikit-sparse 0.5 needs SuiteSparse 7; Debian 12 and Ubuntu 24.04 have 5 or 6.
CHOLMOD_PIN := scikit-sparse<0.5
# ...and the virtual X server the tests run under.
TEST_PACKAGES := $(GUI_PACKAGES) xvfb xauth
# Node.js and npm run the Khronos glTF validator the export tests use. Asked of apt only
# when `node` or `npm` is missing: NodeSource's nodejs bundles npm and conflicts with
# Debian's npm package, so requiring both packages would replace a working Node.js.
NODE_PACKAGES := nodejs npm
GLTF_VALIDATOR := gltf-validator@2.0.0-dev.3.10

.PHONY: run test bench lint sample clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Editing the C kernels rebuilds them: the editable install compiles them in place.
KERNELS := setup.py skeleton_core/native/_ckernels.c

$(VENV)/.installed-run: pyproject.toml $(KERNELS) | $(BIN)/python
	@scripts/system-packages $(BUILD_PACKAGES)
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml $(KERNELS) | $(BIN)/python
	@scripts/system-packages $(BUILD_PACKAGES) $(CHOLMOD_PACKAGES)
	$(BIN)/python -m pip install --quiet -e '.[test,cholmod]' '$(CHOLMOD_PIN)'
	touch $@ $(VENV)/.installed-run

# The validator goes into the venv (.venv/node_modules), outside the tracked files;
# scripts/validate_gltf.mjs finds it there.
$(VENV)/.installed-validator: Makefile | $(BIN)/python
	@command -v node >/dev/null && command -v npm >/dev/null \
		|| scripts/system-packages $(NODE_PACKAGES)
	npm install --prefix $(VENV) --no-save --no-audit --no-fund --loglevel=error $(GLTF_VALIDATOR)
	touch $@

run: $(VENV)/.installed-run
	@scripts/system-packages $(GUI_PACKAGES)
	$(BIN)/rigscope $(ARGS)

test: $(VENV)/.installed-test $(VENV)/.installed-validator
	@scripts/system-packages $(TEST_PACKAGES)
	xvfb-run --auto-servernum --server-args="-screen 0 1280x1024x24" \
		$(BIN)/python -m pytest $(PYTEST_ARGS)

bench: $(VENV)/.installed-test
	$(BIN)/python -m pip install --quiet -e '.[bench]'
	xvfb-run --auto-servernum --server-args="-screen 0 1280x1024x24" \
		$(BIN)/python scripts/bench/run.py $(BENCH_ARGS)

lint: $(VENV)/.installed-test
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

sample: $(VENV)/.installed-run
	$(BIN)/python scripts/make_sample_rig.py

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis .ruff_cache *.egg-info build skeleton_core/*.so
