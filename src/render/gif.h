// Animated GIF89a in the renderer's palette, with a GIF LZW encoder.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "render/image.h"

namespace sarad::render {

// Builds the file in memory, frame by frame; every frame covers the whole
// screen. The animation loops forever.
class GifEncoder {
 public:
  GifEncoder(int width, int height);
  // REQUIRES: frame is width x height. delay in 1/100 s (GIF's unit).
  void add_frame(const Image& frame, int delay_centiseconds);
  int frames() const { return frames_; }
  // The file; the encoder is spent afterwards.
  std::string finish();

 private:
  void compress(const std::vector<uint8_t>& pixels);
  void emit(int code, int width);
  void flush_block();

  int width_, height_, frames_ = 0;
  std::string out_;
  std::vector<uint16_t> children_;  // LZW trie: children_[code * 16 + index], 0 = none
  uint64_t bits_ = 0;               // pending code bits, LSB first
  int bit_count_ = 0;
  std::string block_;               // the data sub-block being filled (<= 255 bytes)
};

// Centisecond delays whose running sum follows frame k at k / fps seconds
// (15 Hz: 7, 6, 7, 7, 6, 7, ... averaging 6.67).
int frame_delay_centiseconds(int frame_index, int frames_per_second);

}  // namespace sarad::render
