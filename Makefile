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

# The main job on its embedded defaults (no LLM server needed): the paper's
# five variants, one seed, 40,000 steps each (the paper: 160,000 and more
# seeds), both cores; prints Table 3. About 5 minutes after the build.
RUN_DIR ?= runs/quickstart-$(shell date +%Y%m%d-%H%M%S)
run: build
	$(BUILD)/sarad experiment --variants dqn,sarad-g,sarad-dg,sarad-dgh,sarad-dlh --seeds 1 --steps 40000 --jobs 2 --out $(RUN_DIR)

# The whole suite, then the simulator side alone without LibTorch
# (-DSARAD_WITH_TORCH=OFF: sim, scene, render, `sarad sim`, their tests).
test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)
	cmake -S . -B $(BUILD)-light -DCMAKE_BUILD_TYPE=Release -DSARAD_WITH_TORCH=OFF
	cmake --build $(BUILD)-light -j $(JOBS)
	cd $(BUILD)-light && ctest --output-on-failure -j $(JOBS)

bench: build
	$(BUILD)/sarad bench sim --env highway-v0 --steps 500000
	$(BUILD)/sarad bench sim --env highway-fast-v0 --steps 500000
	$(BUILD)/sarad bench sim --env highway-v0 --steps 1000000 --envs 8 --threads 2
	$(BUILD)/sarad bench train --config configs/dqn.toml --steps 20000
	$(BUILD)/sarad bench train --config configs/expert-d.toml --steps 10000
	$(BUILD)/bench/llm_bench
	$(BUILD)/bench/safety_bench
	$(BUILD)/bench/memory_bench
	$(BUILD)/bench/render_bench

clean:
	rm -rf $(BUILD) $(BUILD)-light
