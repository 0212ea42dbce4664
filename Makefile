# The two commands of README.md. Each installs what it needs, configures, builds, then works.
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
PRESET ?= release
BUILD  := build/$(PRESET)
VOXFLOW := $(BUILD)/apps/voxflow/voxflow
GL ?= auto

.PHONY: run test deps configure build docs format clean

run: build
	@mkdir -p out
	$(VOXFLOW) run workspaces/default.vfw -o out/default.png --gl $(GL) --times

test: build
	ctest --preset $(PRESET)

deps:
	@scripts/install-deps.sh

configure: deps
	@test -f $(BUILD)/build.ninja || cmake --preset $(PRESET) >/dev/null

build: configure
	@cmake --build $(BUILD) -j2

# Regenerates docs/processors/ from the registry (voxflow describe --markdown).
docs: build
	$(VOXFLOW) describe --markdown-dir docs/processors

format:
	clang-format -i $$(git ls-files '*.cpp' '*.hpp')

clean:
	rm -rf build out
