# The README's two commands: `make reproduce` (main job) and `make test` (build + all tests).
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
OUT ?= results

.PHONY: setup build test reproduce reproduce-quick clean

setup:
	bash scripts/setup.sh

build: setup
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)
	cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

reproduce: build
	$(BUILD_DIR)/apps/lt3d reproduce --out $(OUT)

reproduce-quick: build
	$(BUILD_DIR)/apps/lt3d reproduce --quick --out $(OUT)-quick

clean:
	rm -rf $(BUILD_DIR)
