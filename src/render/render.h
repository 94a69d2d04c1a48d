// Writing a recorded episode, the format by the file's extension:
//   .png   one frame (RenderOptions::frame; default the last)
//   .gif   every simulation frame, looping, at the simulation frequency
//   .mp4   every simulation frame, H.264 through ffmpeg
//   .html  the self-contained replay viewer (viewer.h)
// Files appear whole or not at all (temp file + rename).
#pragma once

#include <optional>
#include <string>

#include "sim/top_down.h"
#include "render/recording.h"

namespace sarad::render {

struct RenderOptions {
  // The picture, each unset one the recording's env's own (Recording::view).
  std::optional<int> width, height;  // [px]
  std::optional<double> scaling;     // [px/m]
  int frame = -1;  // .png: the frame index; < 0 counts from the end (-1: the last)

  // `base` with the options that are set.
  sim::ViewOptions view(const sim::ViewOptions& base) const;
};

// Throws InputError naming the path when the extension is none of the above
// (before any work is done).
void check_render_path(const std::string& path);

// Throws InputError naming the option when a set size or scaling is out of range.
void validate(const RenderOptions& options);

// Throws InputError naming the path or option on a bad extension, frame or view.
void write_recording(const Recording& recording, const std::string& path, const RenderOptions& options);

}  // namespace sarad::render
