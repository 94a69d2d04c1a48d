#include "render/gif.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace sarad::render {

namespace {

// GIF LZW with 4-bit pixels (16 colours): codes 0..15 are the colours.
constexpr int kMinCodeSize = 4;
constexpr int kClearCode = 1 << kMinCodeSize;
constexpr int kEndCode = kClearCode + 1;
constexpr int kFirstFree = kClearCode + 2;
constexpr int kMaxCodes = 4096;  // 12-bit codes at most
constexpr int kSymbols = kPaletteSize;

static_assert(kPaletteSize == 1 << kMinCodeSize);

void put_u16(std::string* out, int v) {
  out->push_back(static_cast<char>(v & 0xff));
  out->push_back(static_cast<char>((v >> 8) & 0xff));
}

// Code width the decoder reads when its table holds `next` codes (it widens
// as the table reaches 2^width), in 5..12.
int width_for(int next) { return std::clamp(static_cast<int>(std::bit_width(static_cast<unsigned>(next))), kMinCodeSize + 1, 12); }

}  // namespace

int frame_delay_centiseconds(int frame_index, int frames_per_second) {
  const auto at = [&](int k) { return static_cast<int>(std::lround(100.0 * k / frames_per_second)); };
  return at(frame_index + 1) - at(frame_index);
}

GifEncoder::GifEncoder(int width, int height) : width_(width), height_(height), children_(kMaxCodes * kSymbols) {
  out_ = "GIF89a";
  put_u16(&out_, width);
  put_u16(&out_, height);
  out_ += static_cast<char>(0xf0 | (kMinCodeSize - 1));  // global colour table of 16, 8 bits per primary
  out_ += '\0';                                          // background colour index
  out_ += '\0';                                          // square pixels
  for (const Rgb& c : palette()) out_ += {static_cast<char>(c.r), static_cast<char>(c.g), static_cast<char>(c.b)};
  out_ += std::string("\x21\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00", 19);  // loop forever
}

void GifEncoder::add_frame(const Image& frame, int delay_centiseconds) {
  out_ += std::string("\x21\xf9\x04\x04", 4);  // graphic control: disposal "do not dispose", no transparency
  put_u16(&out_, delay_centiseconds);
  out_ += std::string("\x00\x00", 2);
  out_ += '\x2c';  // image descriptor: the whole screen, no local colour table
  put_u16(&out_, 0);
  put_u16(&out_, 0);
  put_u16(&out_, width_);
  put_u16(&out_, height_);
  out_ += '\0';
  out_ += static_cast<char>(kMinCodeSize);
  compress(frame.pixels);
  out_ += '\0';  // block terminator
  ++frames_;
}

std::string GifEncoder::finish() {
  out_ += '\x3b';
  return std::move(out_);
}

void GifEncoder::emit(int code, int width) {
  bits_ |= static_cast<uint64_t>(code) << bit_count_;
  bit_count_ += width;
  while (bit_count_ >= 8) {
    block_ += static_cast<char>(bits_ & 0xff);
    bits_ >>= 8;
    bit_count_ -= 8;
    if (block_.size() == 255) flush_block();
  }
}

void GifEncoder::flush_block() {
  if (block_.empty()) return;
  out_ += static_cast<char>(block_.size());
  out_ += block_;
  block_.clear();
}

// Encoder and decoder tables stay one code apart: the encoder adds a code
// with every code it emits, the decoder with every code but the first after
// a clear. So a code goes out in width_for(next - 1), the end code (after
// which the decoder has caught up) in width_for(next).
void GifEncoder::compress(const std::vector<uint8_t>& pixels) {
  int next = kFirstFree;
  std::fill(children_.begin(), children_.end(), 0);
  emit(kClearCode, width_for(next - 1));
  int prefix = pixels.empty() ? 0 : pixels[0];
  for (size_t i = 1; i < pixels.size(); ++i) {
    const int symbol = pixels[i];
    uint16_t& child = children_[static_cast<size_t>(prefix) * kSymbols + symbol];
    if (child != 0) {
      prefix = child;
      continue;
    }
    emit(prefix, width_for(next - 1));
    child = static_cast<uint16_t>(next++);
    if (next == kMaxCodes) {
      emit(kClearCode, width_for(next - 1));
      next = kFirstFree;
      std::fill(children_.begin(), children_.end(), 0);
    }
    prefix = symbol;
  }
  emit(prefix, width_for(next - 1));
  emit(kEndCode, width_for(next));
  if (bit_count_ > 0) emit(0, 8 - bit_count_);
  flush_block();
}

}  // namespace sarad::render
