# The two commands of the README, and a few more. Every target first runs scripts/setup, which
# installs what is missing (Debian packages, npm packages from web/package-lock.json) and does
# nothing when all is there.
BUILD ?= build
JOBS ?= $(shell nproc)
IBRAC = $(BUILD)/bin/ibrac

.PHONY: all setup build run test test-sanitize bench bench-video bench-load get-data format clean

all: build

setup:
	@scripts/setup

build: setup
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo > $(BUILD).configure.log 2>&1 \
	  || (cat $(BUILD).configure.log; exit 1)
	@cmake --build $(BUILD) -j$(JOBS)

# The main job: serve the built-in scene to a browser (see README).
run: build
	@$(IBRAC) serve

# The regular suite, then the sanitizer pass (docs/security.md section 5: it ran clean on every
# measured run, and it roughly doubles the time of `make test`). `make test SANITIZE=0` skips it
# while iterating.
SANITIZE ?= 1
test: build
	@ctest --test-dir $(BUILD) --output-on-failure -j$(JOBS) --timeout 600
ifneq ($(SANITIZE),0)
	@$(MAKE) --no-print-directory test-sanitize
endif

# The sanitizer pass (docs/security.md): an AddressSanitizer + UndefinedBehaviorSanitizer build
# in $(BUILD)-asan, where any report fails the test. It runs every unit test, the decoder and
# CLI tests, the conformance vectors, the fuzz corpora and the node tests that drive a
# sanitized `ibrac serve`; it skips the Chromium tests (label `browser`), the JavaScript-only
# tests (`js`), the source checks (`static`), and builds no benchmark and no WebAssembly (it
# takes the normal build's). Cost as measured so far: docs/security.md section 5. Third-party
# leaks that our code cannot avoid (teem, assimp) are suppressed by fuzz/lsan.supp, each with
# its reason.
SANITIZE_BUILD = $(BUILD)-asan
SANITIZE_ENV = ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 \
  LSAN_OPTIONS=suppressions=$(CURDIR)/fuzz/lsan.supp:print_suppressions=0 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
test-sanitize: build
	@cmake -S . -B $(SANITIZE_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DIBRAC_SANITIZE=ON \
	  -DIBRAC_WASM_PREBUILT=$(CURDIR)/$(BUILD)/web/site \
	  > $(SANITIZE_BUILD).configure.log 2>&1 || (cat $(SANITIZE_BUILD).configure.log; exit 1)
	@echo "test: the sanitizer build ($(SANITIZE_BUILD)/)"
	@cmake --build $(SANITIZE_BUILD) -j$(JOBS)
	@$(SANITIZE_ENV) ctest --test-dir $(SANITIZE_BUILD) --output-on-failure -j$(JOBS) --timeout 900 \
	  -LE 'browser|js|static'

get-data:
	@scripts/get-data

bench: build get-data
	@bench/run_all.sh $(BUILD)

# Rate-distortion curves of the video transports (bench/rd/run.sh; a subset with e.g.
# RD_ARGS="--scenes brainsmall --paths orbit --frames 24").
bench-video: build get-data
	@bench/rd/run.sh --build $(BUILD) $(RD_ARGS)

# Load and faults (issue 11, docs/security.md): 32 clients orbiting against one server on
# loopback, 60 s alone and 60 s with fault clients, both transports (bench/load/run.sh; about
# 5 minutes). LOAD_ARGS="BUILD SECONDS CLIENTS" changes the run.
bench-load: build
	@bench/load/run.sh $(if $(LOAD_ARGS),$(LOAD_ARGS),$(BUILD))

format:
	@clang-format -i $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf $(BUILD) $(BUILD).configure.log $(SANITIZE_BUILD) $(SANITIZE_BUILD).configure.log
