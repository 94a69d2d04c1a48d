# Convenience wrapper: `make run` and `make test` install what is missing,
# build, and run. Everything else is plain CMake in build/.
BUILD ?= build
JOBS ?= $(shell nproc)

.PHONY: deps build run test bench clean

deps:
	./tools/install-deps.sh

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD) -j $(JOBS)

# The main job on its embedded defaults (no LLM server needed): a short DQN
# training run of the paper's baseline, then its greedy evaluation. 20,000
# steps is a smoke test (about 15 s); the paper's budget is 160,000 (about 2 min).
RUN_DIR ?= runs/quickstart-$(shell date +%Y%m%d-%H%M%S)
run: build
	$(BUILD)/sarad train --config configs/dqn.toml --steps 20000 --out $(RUN_DIR)
	$(BUILD)/sarad eval --run $(RUN_DIR) --episodes 200

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

bench: build
	$(BUILD)/sarad bench sim --env highway-v0 --steps 500000
	$(BUILD)/sarad bench sim --env highway-fast-v0 --steps 500000
	$(BUILD)/sarad bench sim --env highway-v0 --steps 1000000 --envs 8 --threads 2
	$(BUILD)/sarad bench train --config configs/dqn.toml --steps 20000
	$(BUILD)/sarad bench train --config configs/expert-d.toml --steps 10000

clean:
	rm -rf $(BUILD)
