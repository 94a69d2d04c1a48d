#include "render/gif.h"

#include <gif_lib.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace sarad::render {

int frame_delay_centiseconds(int frame_index, int frames_per_second) {
  const auto at = [&](int k) { return static_cast<int>(std::lround(100.0 * k / frames_per_second)); };
  return at(frame_index + 1) - at(frame_index);
}

int GifEncoder::write(GifFileType* gif, const unsigned char* bytes, int length) {
  static_cast<GifEncoder*>(gif->UserData)->out_.append(reinterpret_cast<const char*>(bytes), static_cast<size_t>(length));
  return length;
}

void GifEncoder::check(int result, const char* call) const {
  if (result != GIF_OK) throw std::runtime_error(std::string("giflib: ") + call + ": " + GifErrorString(gif_->Error));
}

GifEncoder::GifEncoder(int width, int height) : width_(width), height_(height) {
  int error = 0;
  gif_ = EGifOpen(this, &GifEncoder::write, &error);
  if (gif_ == nullptr) throw std::runtime_error(std::string("giflib: EGifOpen: ") + GifErrorString(error));
  EGifSetGifVersion(gif_, true);  // GIF89a: delays and the loop
  std::vector<GifColorType> colours;
  for (const sim::Rgb& c : sim::palette()) colours.push_back({c.r, c.g, c.b});
  ColorMapObject* map = GifMakeMapObject(sim::kPaletteSize, colours.data());
  const int described = EGifPutScreenDesc(gif_, width, height, 8, 0, map);
  GifFreeMapObject(map);
  check(described, "EGifPutScreenDesc");
  // loop forever (the NETSCAPE2.0 application extension)
  check(EGifPutExtensionLeader(gif_, APPLICATION_EXT_FUNC_CODE), "EGifPutExtensionLeader");
  check(EGifPutExtensionBlock(gif_, 11, "NETSCAPE2.0"), "EGifPutExtensionBlock");
  const unsigned char loop[3] = {1, 0, 0};
  check(EGifPutExtensionBlock(gif_, 3, loop), "EGifPutExtensionBlock");
  check(EGifPutExtensionTrailer(gif_), "EGifPutExtensionTrailer");
}

GifEncoder::~GifEncoder() {
  if (gif_ != nullptr) EGifCloseFile(gif_, nullptr);
}

void GifEncoder::add_frame(const sim::Image& frame, int delay_centiseconds) {
  GraphicsControlBlock control{};
  control.DisposalMode = DISPOSE_DO_NOT;
  control.UserInputFlag = false;
  control.DelayTime = delay_centiseconds;
  control.TransparentColor = NO_TRANSPARENT_COLOR;
  GifByteType extension[4];
  const size_t length = EGifGCBToExtension(&control, extension);
  check(EGifPutExtension(gif_, GRAPHICS_EXT_FUNC_CODE, static_cast<int>(length), extension), "EGifPutExtension");
  check(EGifPutImageDesc(gif_, 0, 0, width_, height_, false, nullptr), "EGifPutImageDesc");
  std::vector<GifPixelType> row(static_cast<size_t>(width_));
  for (int y = 0; y < height_; ++y) {
    const uint8_t* pixels = frame.pixels.data() + static_cast<size_t>(y) * width_;
    row.assign(pixels, pixels + width_);
    check(EGifPutLine(gif_, row.data(), width_), "EGifPutLine");
  }
}

std::string GifEncoder::finish() {
  int error = 0;
  const int closed = EGifCloseFile(gif_, &error);
  gif_ = nullptr;
  if (closed != GIF_OK) throw std::runtime_error(std::string("giflib: EGifCloseFile: ") + GifErrorString(error));
  return std::move(out_);
}

}  // namespace sarad::render
