# The two commands of the README. Each installs missing Debian packages,
# configures a Release build in build/ and builds; then
#   make demo  runs the main job on the shipped default world,
#   make test  runs the whole test suite with ctest.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all deps configure build demo test bench format clean

all: build

deps:
	@bash scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) > $(BUILD_DIR).configure.log 2>&1 \
	  || (cat $(BUILD_DIR).configure.log; exit 1)

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

demo: build
	@bash scripts/demo.sh $(BUILD_DIR)

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS) --timeout 900

bench: build
	@bash tools/bench/run_all.sh $(BUILD_DIR)

format:
	@bash tools/format.sh

clean:
	@rm -rf $(BUILD_DIR) $(BUILD_DIR).configure.log
