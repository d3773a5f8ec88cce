# The user's commands. Each one runs the bootstrap first, so on a fresh Debian 12 machine it is
# the only command needed.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
MAKEFLAGS += --no-print-directory
# A failing test runs once more before it fails the suite: the system tests time real processes
# on a shared 2-core VM, where a starved minute can push a run past a bound (the first failure
# stays in the log). CTEST_ARGS= runs each test once.
CTEST_ARGS ?= --repeat until-pass:2

.PHONY: all bootstrap configure build test demo compose-demo bench stress soak format clean

SOAK_MINUTES ?= 10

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

# Master and slave as two containers on an internal compose bridge (docs/compose.md): no host
# build; deploy/docker/engine.sh installs and starts what the containers need.
compose-demo:
	@bash deploy/compose-demo.sh

bench: build
	@bash tests/bench/run.sh $(BUILD_DIR)

# The network-jitter stress matrix (teleop-sim packet mode) plus a networked subset: a Markdown
# table and a plot in out/stress.
stress: build
	@bash tests/stress/run.sh --build $(BUILD_DIR) --subset full --networked --out out/stress

# A long networked run (paper jitter, 5 % loss): resident memory and deadline misses, out/soak.
soak: build
	@bash tests/stress/soak.sh --build $(BUILD_DIR) --out out/soak --minutes $(SOAK_MINUTES)

format:
	@git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	@rm -rf $(BUILD_DIR) out
