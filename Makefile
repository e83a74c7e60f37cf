# The two commands: `make demo` and `make test`. Each installs the Debian
# packages it needs (scripts/install-deps.sh, skipped when present), builds
# into build/ and runs. `make` alone just builds.
BUILD      ?= build
ASAN_BUILD ?= build-asan
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
JOBS       ?= $(shell nproc)
MAKEFLAGS  += --no-print-directory
SHARED     ?= $(abspath ../shared)

.PHONY: all deps build asan test test-normal test-asan fuzz demo bench clean format format-check matrix docs

all: build

deps:
	@sh scripts/install-deps.sh
	@[ -f build-tools/node_modules/gltf-validator/package.json ] || npm install --prefix build-tools --no-audit --no-fund --silent gltf-validator
	@[ -f build-tools/node_modules/ajv-cli/package.json ] || npm install --prefix build-tools --no-audit --no-fund --silent ajv-cli@5

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTEXRES_WERROR=ON >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

asan: deps
	@cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Debug -DTEXRES_SANITIZE=ON -DTEXRES_WERROR=ON >/dev/null
	@cmake --build $(ASAN_BUILD) -j $(JOBS)

test-normal: build
	@cd $(BUILD) && TEXRES_SHARED=$(SHARED) ctest --output-on-failure -j $(JOBS)

test-asan: asan
	@cd $(ASAN_BUILD) && TEXRES_SHARED=$(SHARED) ASAN_OPTIONS=detect_leaks=1 ctest --output-on-failure -j $(JOBS)

test: test-normal test-asan

# libFuzzer targets (fuzz/README.md), each run for FUZZ_SECONDS; needs clang.
fuzz: deps
	@sh scripts/install-deps.sh --fuzz
	@CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTEXRES_FUZZ=ON -DTEXRES_WERROR=OFF >/dev/null
	@cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzz_targets
	@sh fuzz/run.sh $(FUZZ_BUILD) $(SHARED) $(FUZZ_SECONDS)

demo: build
	@rm -rf $(BUILD)/demo
	@$(BUILD)/texres demo-scene $(BUILD)/demo/scene --procedural >/dev/null
	@echo "== the built-in scene (mostly procedural textures): estimate"
	@$(BUILD)/texres estimate $(BUILD)/demo/scene/demo.gltf --json $(BUILD)/demo/report.json --heatmap $(BUILD)/demo/heatmap.png
	@echo "== bake at the estimated sizes"
	@$(BUILD)/texres bake $(BUILD)/demo/scene/demo.gltf -o $(BUILD)/demo/baked --quiet
	@echo "== the naive way: every texture at its reference size"
	@$(BUILD)/texres bake $(BUILD)/demo/scene/demo.gltf -o $(BUILD)/demo/reference --reference-sizes --quiet
	@echo "report: $(BUILD)/demo/report.json  heatmap: $(BUILD)/demo/heatmap.png  scene: $(BUILD)/demo/baked/demo.gltf"

# The generated parts of the docs: docs/report.md from the JSON schemas, and
# the blocks of program output in README.md and docs/*.md (the tests
# report::doc and docs::samples fail when they are stale).
docs: build
	@node scripts/report_doc.js
	@sh scripts/doc_samples.sh $(BUILD)/texres

bench: build
	@$(BUILD)/bench/prepass_bench $(SHARED) $(BUILD)/texres
	@$(BUILD)/bench/bake_bench $(SHARED)
	@mkdir -p $(BUILD)/bench/views && python3 bench/showroom_flythrough.py $(SHARED)/scenes/Showroom/Showroom.gltf $(BUILD)/bench/views/flythrough.gltf
	@$(BUILD)/bench/views_bench $(SHARED) $(BUILD)/bench/views/flythrough.gltf $(BUILD)/bench/views

# Every CMake build type with gcc and with clang, -Werror, and the builds
# without the optional dependencies (scripts/build-matrix.sh); slow.
matrix: deps
	@sh scripts/install-deps.sh --fuzz
	@sh scripts/build-matrix.sh build-matrix

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(FUZZ_BUILD)

# .clang-format matches the code as it is; `format` touches only the lines
# changed against main (BASE; git clang-format), never the whole tree;
# `format-check` counts what it would change anywhere.
BASE ?= main
FORMAT_FILES = include/texres/*.h src/*/*.c src/*/*.h tools/texres/*.c tools/texres/*.h tests/*.c tests/*.h bench/*.c fuzz/*.c fuzz/*.h examples/*.c
format:
	@git clang-format --quiet $(BASE) -- '*.c' '*.h' || true

format-check:
	@clang-format --dry-run $(FORMAT_FILES) 2>&1 | grep -c 'warning:' | sed 's/$$/ places clang-format would change/'
