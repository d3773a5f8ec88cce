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
# deploy/bootstrap.sh's target for `make bootstrap` (default: every target's packages).
FOR ?=

all: build

bootstrap:
	@bash deploy/bootstrap.sh $(if $(FOR),--for $(FOR))

# Each target installs what it needs (deploy/bootstrap.sh --for TARGET), then configures and
# builds. The tests and benchmarks need the packages of `--for test`: `make test` and `make bench`
# configure with them; `make build` and `make demo` configure a new build directory without them
# and leave an existing one's choice as it is.
WITH_TESTS = -DTELEOP_BUILD_TESTS=ON -DTELEOP_BUILD_BENCH=ON
KEEP_TESTS = $(if $(wildcard $(BUILD_DIR)/CMakeCache.txt),,-DTELEOP_BUILD_TESTS=OFF -DTELEOP_BUILD_BENCH=OFF)
# $(call prepare,BOOTSTRAP_TARGET,CMAKE_OPTIONS)
define prepare
	@bash deploy/bootstrap.sh --for $(1)
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(2) >/dev/null
endef

configure:
	$(call prepare,build,$(KEEP_TESTS))

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# tests/run_ctest.sh: ctest with its output also in $(BUILD_DIR)/ctest.log, and a last line that
# names every test that passed only on its second attempt.
test:
	$(call prepare,test,$(WITH_TESTS))
	@cmake --build $(BUILD_DIR) -j $(JOBS)
	@bash tests/run_ctest.sh $(BUILD_DIR) --output-on-failure -j $(JOBS) $(CTEST_ARGS)

# The first build takes about 2 minutes on 2 cores (README.md); it says so before it starts.
demo:
	$(if $(wildcard $(BUILD_DIR)/CMakeCache.txt),,@echo "demo: the Debian packages it needs, then a first build of $(BUILD_DIR)/: about 2 minutes on 2 cores")
	$(call prepare,demo,$(KEEP_TESTS))
	@cmake --build $(BUILD_DIR) -j $(JOBS)
	@bash deploy/demo.sh $(BUILD_DIR)

# Master and slave as two containers on an internal compose bridge (docs/compose.md): no host
# build; the engine's packages (deploy/bootstrap.sh --for compose), then deploy/docker/engine.sh
# starts the engine and makes the base image.
compose-demo:
	@bash deploy/bootstrap.sh --for compose
	@bash deploy/compose-demo.sh

bench:
	$(call prepare,test,$(WITH_TESTS))
	@cmake --build $(BUILD_DIR) -j $(JOBS)
	@bash tests/bench/run.sh $(BUILD_DIR)

# The network-jitter stress matrix (teleop-sim packet mode) plus a networked subset: a Markdown
# table and a plot in out/stress.
stress:
	$(call prepare,demo,$(KEEP_TESTS))
	@cmake --build $(BUILD_DIR) -j $(JOBS)
	@bash tests/stress/run.sh --build $(BUILD_DIR) --subset full --networked --out out/stress

# A long networked run (paper jitter, 5 % loss): resident memory and deadline misses, out/soak.
soak:
	$(call prepare,demo,$(KEEP_TESTS))
	@cmake --build $(BUILD_DIR) -j $(JOBS)
	@bash tests/stress/soak.sh --build $(BUILD_DIR) --out out/soak --minutes $(SOAK_MINUTES)

format:
	@git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	@rm -rf $(BUILD_DIR) out
