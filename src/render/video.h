// MP4 (H.264) through Debian's ffmpeg, fed raw RGB frames over a pipe.
#pragma once

#include <cstdio>
#include <string>

#include "sim/image.h"

namespace sarad::render {

class Mp4Writer {
 public:
  // Starts ffmpeg writing to a temp file beside `path`. Throws InputError
  // when ffmpeg cannot be started (not installed).
  Mp4Writer(const std::string& path, int width, int height, int frames_per_second);
  ~Mp4Writer();  // without finish(): stops ffmpeg and removes the temp file
  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;

  void add_frame(const sim::Image& frame);
  // Waits for ffmpeg and renames the file into place; throws InputError with
  // ffmpeg's last message when it failed.
  void finish();

 private:
  std::string path_, temp_, log_;
  std::FILE* pipe_ = nullptr;
  int pid_ = -1;
  std::vector<uint8_t> rgb_;
};

}  // namespace sarad::render
