// Animated GIF89a in the renderer's palette, through giflib.
#pragma once

#include <string>

#include "sim/image.h"

struct GifFileType;  // giflib's

namespace sarad::render {

// Builds the file in memory, frame by frame; every frame covers the whole
// screen. The animation loops forever.
class GifEncoder {
 public:
  GifEncoder(int width, int height);
  ~GifEncoder();
  GifEncoder(const GifEncoder&) = delete;
  GifEncoder& operator=(const GifEncoder&) = delete;
  // REQUIRES: frame is width x height. delay in 1/100 s (GIF's unit).
  void add_frame(const sim::Image& frame, int delay_centiseconds);
  // The file; the encoder is spent afterwards.
  std::string finish();

 private:
  static int write(GifFileType* gif, const unsigned char* bytes, int length);
  void check(int result, const char* call) const;

  int width_, height_;
  GifFileType* gif_ = nullptr;
  std::string out_;
};

// Centisecond delays whose running sum follows frame k at k / fps seconds
// (15 Hz: 7, 6, 7, 7, 6, 7, ... averaging 6.67).
int frame_delay_centiseconds(int frame_index, int frames_per_second);

}  // namespace sarad::render
