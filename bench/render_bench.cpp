// Rendering a 40 s episode at 15 Hz (601 frames, highway-env's 600 x 150
// view) to GIF, and its parts: one frame, the GIF encoding of one frame; one
// frame of roundabout-v0 (600 x 600, circular and sine lanes).
// Target: the whole episode to a GIF file in under 2 s.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "sim/top_down.h"
#include "render/gif.h"
#include "render/recording.h"
#include "render/render.h"
#include "sim/highway_env.h"

namespace {

using namespace sarad;

// 40 policy steps of IDLE from reset(seed=1) of the sarad preset; steps go on
// after a crash, so the episode always has 40 x 15 + 1 frames.
const render::Recording& episode() {
  static const render::Recording recording = [] {
    sim::HighwayEnv env(sim::make_preset("sarad"));
    env.reset(1);
    render::EpisodeRecorder recorder(&env, "bench");
    for (int step = 0; step < 40; ++step) {
      env.step(sim::kIdle);
      render::StepNote note;
      note.source = "idle";
      recorder.end_step(note);
    }
    return recorder.recording();
  }();
  return recording;
}

void BM_EpisodeToGifFile(benchmark::State& state) {
  const render::Recording& r = episode();
  const std::string path = (std::filesystem::temp_directory_path() / "sarad-render-bench.gif").string();
  for (auto _ : state) render::write_recording(r, path, render::RenderOptions{});
  state.counters["frames"] = static_cast<double>(r.frames.size());
  state.counters["bytes"] = static_cast<double>(std::filesystem::file_size(path));
  std::filesystem::remove(path);
}
BENCHMARK(BM_EpisodeToGifFile)->Unit(benchmark::kMillisecond);

void BM_RenderFrame(benchmark::State& state) {
  const render::Recording& r = episode();
  sim::Image image;
  size_t f = 0;
  for (auto _ : state) {
    sim::render_frame(*r.road, r.frames[f], r.view, &image);
    benchmark::DoNotOptimize(image.pixels.data());
    f = (f + 1) % r.frames.size();
  }
}
BENCHMARK(BM_RenderFrame)->Unit(benchmark::kMicrosecond);

void BM_RenderRoundaboutFrame(benchmark::State& state) {
  static const render::Recording r = [] {
    sim::HighwayEnv env(sim::make_preset("roundabout-v0"));
    env.reset(1);
    render::EpisodeRecorder recorder(&env, "bench");
    for (int step = 0; step < 6; ++step) {
      env.step(sim::kIdle);
      recorder.end_step(render::StepNote{});
    }
    return recorder.recording();
  }();
  sim::Image image;
  size_t f = 0;
  for (auto _ : state) {
    sim::render_frame(*r.road, r.frames[f], r.view, &image);
    benchmark::DoNotOptimize(image.pixels.data());
    f = (f + 1) % r.frames.size();
  }
}
BENCHMARK(BM_RenderRoundaboutFrame)->Unit(benchmark::kMicrosecond);

void BM_GifEncodeFrame(benchmark::State& state) {
  const render::Recording& r = episode();
  sim::Image image;
  sim::render_frame(*r.road, r.frames[200], r.view, &image);
  render::GifEncoder gif(image.width, image.height);
  for (auto _ : state) gif.add_frame(image, 7);
  benchmark::DoNotOptimize(gif.finish());
}
BENCHMARK(BM_GifEncodeFrame)->Unit(benchmark::kMicrosecond);

}  // namespace
