# The two commands of the README, and a few more. Every target first runs scripts/setup, which
# installs what is missing (Debian packages, npm packages from web/package-lock.json) and does
# nothing when all is there.
BUILD ?= build
JOBS ?= $(shell nproc)
IBRAC = $(BUILD)/bin/ibrac

.PHONY: all setup build run test bench bench-video get-data format clean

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

test: build
	@ctest --test-dir $(BUILD) --output-on-failure -j$(JOBS) --timeout 600

get-data:
	@scripts/get-data

bench: build get-data
	@bench/run_all.sh $(BUILD)

# Rate-distortion curves of the video transports (bench/rd/run.sh; a subset with e.g.
# RD_ARGS="--scenes brainsmall --paths orbit --frames 24").
bench-video: build get-data
	@bench/rd/run.sh --build $(BUILD) $(RD_ARGS)

format:
	@clang-format -i $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf $(BUILD) $(BUILD).configure.log
