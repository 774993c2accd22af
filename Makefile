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

# Debug build with address and undefined-behaviour sanitizers, then the tests (agent processes inherit the
# options). new_delete_type_mismatch=0: one defect inside Debian's libfastrtps 2.9.1, not in coopnav: deleting
# a participant frees a StatisticsReaderImpl through RTPSReader::~RTPSReader with the base's size. Every other
# ASan check stays on; UBSan findings stop the test (halt_on_error) instead of scrolling past. tests/lsan.supp: the
# leaks of Fast DDS 2.9.1's security plugins (PKI-DH handshake with a foreign CA), each with its reason.
SANITIZE_ENV = ASAN_OPTIONS=new_delete_type_mismatch=0:detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
               LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp
sanitize:
	@$(SANITIZE_ENV) $(MAKE) test BUILD=build-sanitize TYPE=Sanitize

# libFuzzer targets (clang, own build dir build-fuzz), open-ended: FUZZ_TIME seconds per target. `make test` runs a
# fixed number of inputs from a fixed seed instead (tests/fuzz/CMakeLists.txt).
FUZZ_TIME ?= 600
fuzz: deps
	@bash deploy/fuzz.sh --time $(FUZZ_TIME) --build build-fuzz

clean:
	rm -rf $(BUILD) build-sanitize build-fuzz
