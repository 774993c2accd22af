# coopnav: thin wrapper over CMake. `make demo`, `make test`, `make bench` first install what is missing.
BUILD ?= build
TYPE  ?= Release
JOBS  ?= $(shell nproc)
CTEST_ARGS ?=

.PHONY: all deps configure build test demo bench sanitize fuzz clean

all: build

deps:
	@bash deploy/install_deps.sh

configure: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=$(TYPE) > $(BUILD).cmake.log 2>&1 || (cat $(BUILD).cmake.log; exit 1)

build: configure
	@cmake --build $(BUILD) -j$(JOBS)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j$(JOBS) $(CTEST_ARGS)

demo: build
	@bash deploy/demo.sh $(BUILD)

bench: build
	@bash deploy/bench.sh $(BUILD)

# Debug build with address and undefined-behaviour sanitizers, then the tests.
sanitize:
	@$(MAKE) test BUILD=build-sanitize TYPE=Sanitize

# libFuzzer targets (clang, own build dir build-fuzz), open-ended: FUZZ_TIME seconds per target. `make test` runs a
# fixed number of inputs from a fixed seed instead (tests/fuzz/CMakeLists.txt).
FUZZ_TIME ?= 600
fuzz: deps
	@bash deploy/fuzz.sh --time $(FUZZ_TIME) --build build-fuzz

clean:
	rm -rf $(BUILD) build-sanitize build-fuzz
