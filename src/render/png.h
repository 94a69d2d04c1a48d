// PNG files (ISO/IEC 15948) through zlib: palette images out, 8-bit images in.
#pragma once

#include <string>

#include "render/image.h"

namespace sarad::render {

// An 8-bit palette PNG of `image` (the renderer's palette).
std::string encode_png(const Image& image);

// Decodes 8-bit greyscale, RGB, palette and RGBA PNGs (non-interlaced; all
// five filters); alpha is dropped. Throws InputError naming `what` when the
// data is not such a PNG.
RgbImage decode_png(const std::string& data, const std::string& what);
RgbImage read_png(const std::string& path);

}  // namespace sarad::render
