# The user's commands. Each one runs the bootstrap first, so on a fresh Debian 12 machine it is
# the only command needed.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
MAKEFLAGS += --no-print-directory
CTEST_ARGS ?=

.PHONY: all bootstrap configure build test demo bench format clean

all: build

bootstrap:
	@bash deploy/bootstrap.sh

configure: bootstrap
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS) $(CTEST_ARGS)

demo: build
	@bash deploy/demo.sh $(BUILD_DIR)

bench: build
	@bash tests/bench/run.sh $(BUILD_DIR)

format:
	@git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	@rm -rf $(BUILD_DIR) out
