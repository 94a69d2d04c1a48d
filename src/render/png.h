// PNG files through libpng: palette images out, 8-bit images in.
#pragma once

#include <string>

#include "sim/image.h"

namespace sarad::render {

// A palette PNG of `image` (the renderer's palette).
std::string encode_png(const sim::Image& image);

// Decodes any PNG libpng reads (grey, RGB, palette, with or without alpha,
// 8 or 16 bits, interlaced or not) to 8-bit RGB; an alpha channel is
// composited over black (opaque images are unchanged). Throws InputError
// naming `what` when the data is not a readable PNG.
sim::RgbImage decode_png(const std::string& data, const std::string& what);
sim::RgbImage read_png(const std::string& path);

}  // namespace sarad::render
