// The renderer: frames against a stored reference, the PNG/GIF/MP4 writers
// checked by decoding (our reader, Debian's ffmpeg), the HTML viewer played
// in headless Chromium, and the CLI.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "base/error.h"
#include "base/files.h"
#include "sim/top_down.h"
#include "render/gif.h"
#include "render/png.h"
#include "render/recording.h"
#include "render/render.h"
#include "render/trajectory.h"
#include "render/viewer.h"
#include "sim/highway_env.h"
#include "test_util.h"

namespace sarad::render {
namespace {

using sarad::testing::data_path;
using sarad::testing::run_sarad;
using sarad::testing::shell_quote;
using sarad::testing::TempDir;

// sarad preset, reset(seed=3): the ego starts in lane 3; these actions end
// in a collision at step 5, LANE_LEFT x2 then IDLE drive it to lane 1 safely.
const std::vector<int> kCrashActions = {sim::kFaster, sim::kFaster, sim::kLaneRight, sim::kIdle, sim::kLaneLeft};
const std::vector<int> kLaneChangeActions = {sim::kLaneLeft, sim::kLaneLeft, sim::kIdle, sim::kIdle, sim::kIdle, sim::kIdle};

Recording scripted(const std::vector<int>& actions, uint64_t seed = 3) {
  sim::HighwayEnv env(sim::make_preset("sarad"));
  // the actions in order
  struct Scripted final : policy::Policy {
    explicit Scripted(const std::vector<int>& actions) : actions(actions) {}
    policy::Decision decide(const sim::HighwayEnv&) override {
      policy::Decision d;
      d.action = actions[next++];
      d.source = "scripted";
      return d;
    }
    const std::vector<int>& actions;
    size_t next = 0;
  } policy(actions);
  return record_episode(&env, seed, policy, "test", static_cast<int>(actions.size()));
}

// Pixels whose colour is within `tolerance` of `c` in every channel.
struct Blob {
  int count = 0;
  double x = 0, y = 0;  // centroid [px]
};

Blob find_colour(const sim::RgbImage& image, sim::Rgb c, int tolerance = 3) {
  Blob b;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const sim::Rgb p = image.at(x, y);
      if (std::abs(p.r - c.r) <= tolerance && std::abs(p.g - c.g) <= tolerance && std::abs(p.b - c.b) <= tolerance) {
        ++b.count;
        b.x += x;
        b.y += y;
      }
    }
  }
  if (b.count > 0) {
    b.x /= b.count;
    b.y /= b.count;
  }
  return b;
}

std::string command_output(const std::string& command) {
  std::string out;
  if (FILE* p = ::popen(command.c_str(), "r")) {
    char buffer[4096];
    size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, p)) > 0) out.append(buffer, n);
    ::pclose(p);
  }
  return out;
}

TEST(Frame, MatchesTheStoredReferenceImage) {
  const Recording r = scripted(kCrashActions);
  ASSERT_TRUE(r.steps.back().crashed);
  sim::ViewOptions view;
  view.width = 240;
  view.height = 80;
  view.scaling = 4;
  sim::Image image;
  render_frame(*r.road, r.frames.back(), view, &image);
  const std::string reference = data_path("render/seed3-crash-240x80.png");
  if (std::getenv("SARAD_UPDATE_RENDER_REFERENCE")) write_file_atomic(reference, encode_png(image));
  const sim::RgbImage expected = read_png(reference), actual = to_rgb(image);
  ASSERT_EQ(expected.width, actual.width);
  ASSERT_EQ(expected.height, actual.height);
  int differing = 0;
  for (size_t i = 0; i < actual.rgb.size(); i += 3) {
    for (int c = 0; c < 3; ++c) {
      if (std::abs(actual.rgb[i + c] - expected.rgb[i + c]) > 16) {
        ++differing;
        break;
      }
    }
  }
  EXPECT_LE(differing, static_cast<int>(0.005 * view.width * view.height)) << "pixels differing from " << reference;
}

TEST(Frame, DrawsTheLookAndFollowsTheEgo) {
  const Recording r = scripted(kCrashActions);
  const sim::ViewOptions view;  // highway-env's 600 x 150 at 5.5 px/m, ego at 30 %
  sim::Image image;
  const auto& p = sim::palette();
  for (size_t f : {size_t{0}, size_t{40}}) {  // before and during the run: the ego stays at 30 % of the width
    render_frame(*r.road, r.frames[f], view, &image);
    const sim::RgbImage rgb = to_rgb(image);
    // the ego's body and headlights (their centroid: the body's centre, up to pixel rounding)
    const Blob body = find_colour(rgb, p[sim::kEgo], 0), lights = find_colour(rgb, p[sim::kEgoLight], 0);
    EXPECT_GT(body.count, 100) << "frame " << f;
    EXPECT_GT(lights.count, 10) << "frame " << f;
    const double ego_x = (body.x * body.count + lights.x * lights.count) / (body.count + lights.count);
    EXPECT_NEAR(ego_x, 0.3 * view.width, 2) << "frame " << f;
    EXPECT_EQ(rgb.at(1, 1).r, p[sim::kRoad].r);                       // grey road
    EXPECT_GT(find_colour(rgb, p[sim::kOther], 0).count, 100);        // blue traffic
    EXPECT_GT(find_colour(rgb, p[sim::kMarking], 0).count, 4 * 500);  // edge lines and dashes
  }
  render_frame(*r.road, r.frames.back(), view, &image);
  const sim::RgbImage crashed = to_rgb(image);
  EXPECT_EQ(find_colour(crashed, p[sim::kEgo], 0).count, 0) << "a crashed ego is red";
  EXPECT_GT(find_colour(crashed, p[sim::kCrashed], 0).count, 200) << "the ego and the vehicle it hit";
}

TEST(Recording, HasAFrameForEverySimulationStep) {
  const Recording r = scripted(kLaneChangeActions);
  ASSERT_EQ(r.steps.size(), kLaneChangeActions.size());
  EXPECT_EQ(r.frames_per_step, 15);
  EXPECT_EQ(r.frames.size(), 1 + 15 * kLaneChangeActions.size());
  EXPECT_GT(r.steps[0].reward, 0);
  EXPECT_FALSE(r.steps.back().crashed);
  // Frames are states after each sub-step: the ego moves every frame.
  EXPECT_GT(r.frames[1].vehicles[0].x, r.frames[0].vehicles[0].x);
}

TEST(Png, RoundTripsAndRejectsCorruptFiles) {
  const Recording r = scripted(kCrashActions);
  sim::Image image;
  render_frame(*r.road, r.frames[20], sim::ViewOptions{}, &image);
  const std::string png = encode_png(image);
  const sim::RgbImage decoded = decode_png(png, "frame.png");
  EXPECT_EQ(decoded.rgb, to_rgb(image).rgb);
  std::string corrupt = png;
  corrupt[png.size() / 2] ^= 0x5a;  // inside IDAT
  EXPECT_THROW(decode_png(corrupt, "frame.png"), InputError);
  EXPECT_THROW(decode_png("GIF89a", "frame.png"), InputError);
}

TEST(Gif, DelaysFollowTheSimulationClock) {
  int sum = 0;
  for (int k = 0; k < 15; ++k) sum += frame_delay_centiseconds(k, 15);
  EXPECT_EQ(sum, 100);
  EXPECT_EQ(frame_delay_centiseconds(0, 15), 7);
  EXPECT_EQ(frame_delay_centiseconds(1, 15), 6);
}

TEST(Gif, FfmpegDecodesEveryFrameAsRendered) {
  TempDir dir;
  const Recording r = scripted(kCrashActions);
  RenderOptions options;
  options.width = 300;
  options.height = 90;
  const std::string path = dir.file("episode.gif");
  write_recording(r, path, options);
  const std::string raw = command_output("ffmpeg -v error -i " + shell_quote(path) +
                                         " -fps_mode passthrough -f rawvideo -pix_fmt rgb24 - 2>/dev/null");
  const size_t frame_bytes = 300 * 90 * 3;
  ASSERT_EQ(raw.size() % frame_bytes, 0u) << "ffmpeg output: " << raw.size() << " bytes";
  ASSERT_EQ(raw.size() / frame_bytes, r.frames.size());
  sim::Image image;
  for (size_t f = 0; f < r.frames.size(); f += 7) {
    render_frame(*r.road, r.frames[f], options.view(r.view), &image);
    const std::vector<uint8_t> expected = to_rgb(image).rgb;
    ASSERT_EQ(0, std::memcmp(raw.data() + f * frame_bytes, expected.data(), frame_bytes)) << "frame " << f;
  }
}

TEST(Mp4, HasEveryFrame) {
  TempDir dir;
  const Recording r = scripted(kLaneChangeActions);
  const std::string path = dir.file("episode.mp4");
  write_recording(r, path, RenderOptions{});
  const std::string count = command_output("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                           "stream=nb_read_frames,width,height -of csv=p=0 " + shell_quote(path));
  EXPECT_EQ(count, "600,150," + std::to_string(r.frames.size()) + "\n");
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp-" + std::to_string(::getpid()) + ".mp4"));
  try {
    write_recording(r, dir.file("missing/episode.mp4"), RenderOptions{});
    ADD_FAILURE() << "wrote into a missing directory";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no directory"), std::string::npos) << e.what();
  }
}

// Chromium's screenshot of the page; `hash` picks the start ("frame=N") or
// plays ("play"). The window is taller than the page: headless Chromium
// leaves part of a scrolled page unpainted in screenshots.
sim::RgbImage screenshot(const std::string& html, const std::string& hash, int virtual_ms, const TempDir& dir) {
  const std::string shot = dir.file("shot-" + std::to_string(virtual_ms) + ".png");
  const std::string command = "chromium --headless --no-sandbox --disable-gpu --disable-background-networking "
                              "--window-size=1300,1400 --virtual-time-budget=" +
                              std::to_string(virtual_ms) + " --screenshot=" + shell_quote(shot) + " " +
                              shell_quote("file://" + html + "#" + hash) + " >/dev/null 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  return read_png(shot);
}

TEST(Viewer, IsSelfContained) {
  Recording r = scripted(kLaneChangeActions);
  r.title = "</script><b>title</b>";
  r.steps[0].scene_text = "a </script> in the scene text";
  const std::string html = viewer_html(r, sim::ViewOptions{});
  EXPECT_NE(html.find("Content-Security-Policy\" content=\"default-src 'none'"), std::string::npos);
  for (const char* network : {"http://", "https://", "src=", "href=", "url(", "fetch(", "XMLHttpRequest", "import "})
    EXPECT_EQ(html.find(network), std::string::npos) << network;
  EXPECT_EQ(html.find("</script><b>"), std::string::npos) << "the title is escaped";
  EXPECT_EQ(html.find("a </script> in"), std::string::npos) << "the data cannot close its script element";
  for (const char* control : {"id=\"play\"", "id=\"slider\"", "id=\"speed\"", "id=\"i-source\"", "id=\"i-risk\"", "id=\"scene\""})
    EXPECT_NE(html.find(control), std::string::npos) << control;
}

TEST(Viewer, ChromiumShowsTheRoadAndTheEgoMovesWhenPlayed) {
  TempDir dir;
  const Recording r = scripted(kLaneChangeActions);
  const std::string html = dir.file("replay.html");
  write_recording(r, html, RenderOptions{});
  const sim::RgbImage still = screenshot(html, "frame=0", 500, dir);
  const sim::RgbImage played = screenshot(html, "play", 8000, dir);  // the 6 s episode plays to its end: two lane changes
  const auto& p = sim::palette();
  const Blob road_still = find_colour(still, p[sim::kRoad], 1);
  EXPECT_GT(road_still.count, 1200 * 300 / 2) << "the road canvas (600 x 150 at zoom 2)";
  const Blob ego_still = find_colour(still, p[sim::kEgo]), ego_played = find_colour(played, p[sim::kEgo]);
  ASSERT_GT(ego_still.count, 500);
  ASSERT_GT(ego_played.count, 500);
  // Two lanes to the left at 5.5 px/m x zoom 2: the ego rises by about 88 px on the page.
  EXPECT_LT(ego_played.y, ego_still.y - 40) << "the ego did not move up the screen";
  EXPECT_NEAR(ego_played.x, ego_still.x, 12) << "the view follows the ego along the road";
}

TEST(Trajectory, HighwayEnvRecordingsRenderFromTheStateAlone) {
  // Recorded by highway-env itself, every sub-step: the ego rear-ends a car at step 18.
  const Recording crash = read_trajectory(data_path("highway-env/ref4_highway-v0_seed1_crash_frames.jsonl"));
  EXPECT_EQ(crash.steps.size(), 18u);
  EXPECT_EQ(crash.frames.size(), 1 + 18 * 15u);
  EXPECT_TRUE(crash.steps.back().crashed);
  sim::Image image;
  render_frame(*crash.road, crash.frames.back(), sim::ViewOptions{}, &image);
  EXPECT_GT(find_colour(to_rgb(image), sim::palette()[sim::kCrashed], 0).count, 200);
  // Without frames: one frame per policy step, played at the policy frequency.
  const Recording coarse = read_trajectory(data_path("highway-env/ref1_highway-v0_seed0.jsonl"));
  EXPECT_EQ(coarse.frames.size(), 1 + coarse.steps.size());
  EXPECT_EQ(coarse.frames_per_step, 1);
  EXPECT_EQ(coarse.simulation_frequency, 1);
}

TEST(Trajectory, ASimRecordingReadsBackAsTheLiveOne) {
  TempDir dir;
  const std::string path = dir.file("t.jsonl");
  const auto r = run_sarad({"sim", "--env", "sarad", "--seed", "3", "--actions", "LANE_LEFT,LANE_LEFT,IDLE", "--frames",
                            "--scene-text", "--out", path});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Recording read = read_trajectory(path);
  const Recording live = scripted({sim::kLaneLeft, sim::kLaneLeft, sim::kIdle});
  ASSERT_EQ(read.frames.size(), live.frames.size());
  for (size_t f = 0; f < live.frames.size(); ++f) {
    EXPECT_NEAR(read.frames[f].vehicles[0].y, live.frames[f].vehicles[0].y, 1e-4) << "frame " << f;
  }
  ASSERT_EQ(read.steps.size(), 3u);
  EXPECT_EQ(read.steps[1].action, sim::kLaneLeft);
  EXPECT_NEAR(read.steps[2].reward, live.steps[2].reward, 1e-9);
  // A step's scene text is the one of the state it was decided in: step 0's is the reset's (lane 3, rightmost).
  EXPECT_NE(read.steps[0].scene_text.find("rightmost lane"), std::string::npos) << read.steps[0].scene_text;
  EXPECT_EQ(read.steps[1].scene_text.find("rightmost lane"), std::string::npos);
  const std::string broken = dir.file("broken.jsonl");
  write_file_atomic(broken, sarad::testing::read_text(path).substr(0, 2000));
  try {
    read_trajectory(broken);
    ADD_FAILURE() << "a truncated file was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.jsonl:"), std::string::npos) << e.what();
  }
}

TEST(Cli, SimRendersTheTrajectory) {
  TempDir dir;
  const std::string gif = dir.file("t.gif");
  const auto r = run_sarad({"sim", "--env", "sarad", "--seed", "3", "--actions", "LANE_LEFT,IDLE,FASTER", "--out",
                            dir.file("t.jsonl"), "--render", gif});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string count = command_output("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                           "stream=nb_read_frames -of csv=p=0 " + shell_quote(gif));
  EXPECT_EQ(count, "46\n");
  sarad::testing::expect_input_error({"sim", "--seed", "1", "--actions", "IDLE", "--render", dir.file("x.bmp")},
                                     "unknown render format '.bmp'");
  sarad::testing::expect_input_error({"sim", "--seed", "1", "--actions", "IDLE", "--render", dir.file("x.png"), "--width", "3"},
                                     "--width");
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.png")));
}

}  // namespace
}  // namespace sarad::render
