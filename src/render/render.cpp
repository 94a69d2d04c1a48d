#include "render/render.h"

#include <filesystem>

#include "base/error.h"
#include "base/files.h"
#include "render/gif.h"
#include "render/png.h"
#include "render/video.h"
#include "render/viewer.h"

namespace sarad::render {

namespace {

std::string extension_of(const std::string& path) { return std::filesystem::path(path).extension().string(); }

std::string gif_of(const Recording& r, const sim::ViewOptions& view) {
  GifEncoder gif(view.width, view.height);
  sim::Image image;
  for (size_t f = 0; f < r.frames.size(); ++f) {
    render_frame(*r.road, r.frames[f], view, &image);
    gif.add_frame(image, frame_delay_centiseconds(static_cast<int>(f), r.simulation_frequency));
  }
  return gif.finish();
}

void write_mp4(const Recording& r, const std::string& path, const sim::ViewOptions& view) {
  Mp4Writer mp4(path, view.width, view.height, r.simulation_frequency);
  sim::Image image;
  for (const sim::Frame& frame : r.frames) {
    render_frame(*r.road, frame, view, &image);
    mp4.add_frame(image);
  }
  mp4.finish();
}

}  // namespace

sim::ViewOptions RenderOptions::view(const sim::ViewOptions& base) const {
  sim::ViewOptions v = base;
  if (width) v.width = *width;
  if (height) v.height = *height;
  if (scaling) v.scaling = *scaling;
  return v;
}

void validate(const RenderOptions& options) { validate(options.view(sim::ViewOptions{})); }

void check_render_path(const std::string& path) {
  const std::string ext = extension_of(path);
  if (ext != ".png" && ext != ".gif" && ext != ".mp4" && ext != ".html")
    throw InputError(path + ": unknown render format '" + ext + "'; expected .png, .gif, .mp4 or .html");
}

void write_recording(const Recording& recording, const std::string& path, const RenderOptions& options) {
  check_render_path(path);
  const sim::ViewOptions view = options.view(recording.view);
  validate(view);
  if (recording.frames.empty()) throw InputError(path + ": the recording holds no frame");
  const std::string ext = extension_of(path);
  if (ext == ".png") {
    const int count = static_cast<int>(recording.frames.size());
    const int index = options.frame < 0 ? count + options.frame : options.frame;
    if (index < 0 || index >= count)
      throw InputError("--frame " + std::to_string(options.frame) + ": the episode has frames 0.." +
                       std::to_string(count - 1));
    sim::Image image;
    render_frame(*recording.road, recording.frames[index], view, &image);
    write_file_atomic(path, encode_png(image));
  } else if (ext == ".gif") {
    write_file_atomic(path, gif_of(recording, view));
  } else if (ext == ".mp4") {
    write_mp4(recording, path, view);
  } else {
    write_file_atomic(path, viewer_html(recording, view));
  }
}

}  // namespace sarad::render
