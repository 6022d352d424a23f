# vkrender: `make render` and `make test` set up everything they need on a fresh Debian 12
# machine (apt packages as root, a venv, SPIR-V), then render / test.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
# Rendering needs the driver, its loader and the shader compiler; the tests add the
# validation layer, EGL/GL for the moderngl peer, and ip/pgrep for the cluster tests.
APT_PACKAGES := mesa-vulkan-drivers libvulkan1 glslang-tools
TEST_APT_PACKAGES := vulkan-validationlayers libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri \
                     iproute2 procps
GLSLANG := glslangValidator
GLSL_FLAGS := -V --target-env vulkan1.2 -Iglsl

STAGES := $(wildcard glsl/*.vert glsl/*.frag glsl/*.geom glsl/*.comp)
SPIRV := $(patsubst glsl/%,spirv/%.spv,$(STAGES))

.PHONY: all render test test-fast lint bench bench-peers scaling gallery assets shaders system-deps \
        venv venv-test clean
all: render

system-deps: .make/system-deps
.make/system-deps:
	@bash tools/install-system-deps.sh $(APT_PACKAGES)
	@mkdir -p .make && touch $@

.make/test-deps: | .make/system-deps
	@bash tools/install-system-deps.sh $(TEST_APT_PACKAGES)
	@mkdir -p .make && touch $@

# Two stamps: rendering needs vkrender and its own dependencies only; the tests add the
# test, cluster and video extras (pytest, Ray, a static ffmpeg: most of the venv's size).
venv: $(VENV)/.installed
$(VENV)/.installed: pyproject.toml setup.py | .make/system-deps
	@test -x $(PY) || $(PYTHON) -m venv $(VENV) || { \
	  echo "error: '$(PYTHON) -m venv' failed; install the Debian package python3-venv" >&2; exit 1; }
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e .
	@touch $@

venv-test: $(VENV)/.installed-test
$(VENV)/.installed-test: $(VENV)/.installed | .make/test-deps
	$(PY) -m pip install --quiet -e '.[test,cluster,video]'
	@touch $@

shaders: $(SPIRV)
spirv/%.spv: glsl/% | .make/system-deps
	@mkdir -p spirv
	@$(GLSLANG) $(GLSL_FLAGS) --depfile spirv/$*.d -o $@ $< > spirv/$*.log 2>&1 \
	  || { grep -E "ERROR|error" spirv/$*.log >&2; rm -f $@; exit 1; }
	@rm -f spirv/$*.log
	@echo "glslang $< -> $@"

-include $(wildcard spirv/*.d)

render: venv shaders
	$(PY) -m vkrender render --out out/render.png

# ruff (lint + format check) and mypy, configured in pyproject.toml; `make test` runs them first.
LINT_PATHS := vkrender tests setup.py
lint: venv-test
	$(PY) -m ruff check $(LINT_PATHS)
	$(PY) -m ruff format --check $(LINT_PATHS)
	$(PY) -m mypy vkrender

# Tests run in parallel processes (pytest-xdist), one per core up to 4: much of a test's time
# is single-threaded (validation layer, pipeline compiles, Python), so two processes on two
# cores took the suite from 11 to 6 minutes; worksteal evens out the few long tests, which
# tests/conftest.py hands out first, spread over the processes (long_tests_first).
TEST_WORKERS ?= $(shell n=$$(nproc 2>/dev/null || echo 1); echo $$(( n < 4 ? n : 4 )))
test: venv-test lint shaders
	@$(PY) -m pytest tests -q -n $(TEST_WORKERS) --dist worksteal; rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "error: pytest collected no tests" >&2; fi; exit $$rc

# The inner loop, no lint: everything but the two-node Ray cluster tests, the wheel built
# into a new venv, the benchmark's end-to-end runs (tests/conftest.py marks these areas by
# folder) and the other tests marked `heavy`: those that take 0.6 s or more on a quiet
# machine by tests/durations.json (~270 of ~1,300, nine tenths of the rest's time: the
# shading-path property tests, the 1,000 dropped renderers, the BRDF gallery, the Ray
# security test, the larger image comparisons). `make test` runs them all.
FAST_MARKERS := not slow and not cluster and not packaging and not benchmark and not heavy
test-fast: venv-test shaders
	@$(PY) -m pytest tests -q -n $(TEST_WORKERS) --dist worksteal -m "$(FAST_MARKERS)"; rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "error: pytest collected no tests" >&2; fi; exit $$rc

bench: venv-test shaders
	$(PY) -m vkrender.benchmarks.bench --peer moderngl --json out/bench.jsonl

# The real-scene benchmark against pygfx and pyrender (vkrender/benchmarks/real_scenes.py):
# the peers live in a venv of their own, .venv-peers, pinned by the requirements file.
PEERS_VENV := .venv-peers
PEERS_REQUIREMENTS := vkrender/benchmarks/peers/requirements.txt
$(PEERS_VENV)/.installed: $(PEERS_REQUIREMENTS) | .make/test-deps
	@test -x $(PEERS_VENV)/bin/python || $(PYTHON) -m venv $(PEERS_VENV)
	$(PEERS_VENV)/bin/python -m pip install --quiet -r $(PEERS_REQUIREMENTS)
	@touch $@

bench-peers: venv shaders $(PEERS_VENV)/.installed
	$(PY) -m vkrender.benchmarks.real_scenes --peers-python $(PEERS_VENV)/bin/python \
	  --json out/real-scenes.jsonl --picture out/real-scenes/real_scenes.png

# Frame time against triangles, pixels and lights, the depth pyramid against its size: the
# rows, then the pictures in docs/images and the fitted costs (BENCHMARKS.md, "Scaling").
scaling: venv-test shaders
	$(PY) -m vkrender.benchmarks.bench --scaling --peer moderngl --json out/scaling.jsonl \
	  --scaling-lights 1 8 16 32 64 128
	$(PY) -m vkrender.benchmarks.scaling_plot out/scaling.jsonl --images docs/images

gallery: venv shaders
	$(PY) -m vkrender gallery --out out/gallery

# The project's glTF assets (vkrender/io/gltf_assets.py), written with pygltflib.
assets: venv
	$(PY) -m vkrender.io.gltf_assets out/assets

clean:
	rm -rf spirv/*.spv spirv/*.d out .make .mypy_cache .ruff_cache
