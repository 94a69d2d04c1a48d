#include "render/png.h"

#include <png.h>

#include <stdexcept>
#include <vector>

#include "base/error.h"
#include "base/files.h"

namespace sarad::render {

std::string encode_png(const sim::Image& image) {
  std::vector<uint8_t> colours;
  for (const sim::Rgb& c : sim::palette()) colours.insert(colours.end(), {c.r, c.g, c.b});
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB_COLORMAP;
  png.colormap_entries = sim::kPaletteSize;
  png_alloc_size_t size = 0;
  // the first call measures, the second writes
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.pixels.data(), image.width, colours.data()))
    throw std::runtime_error(std::string("libpng: ") + png.message);
  std::string out(size, '\0');
  if (!png_image_write_to_memory(&png, out.data(), &size, 0, image.pixels.data(), image.width, colours.data()))
    throw std::runtime_error(std::string("libpng: ") + png.message);
  out.resize(size);
  return out;
}

sim::RgbImage decode_png(const std::string& data, const std::string& what) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  const auto fail = [&] {
    const std::string why = png.message[0] ? png.message : "unreadable";
    png_image_free(&png);
    return InputError(what + ": not a readable PNG (" + why + ")");
  };
  if (!png_image_begin_read_from_memory(&png, data.data(), data.size())) throw fail();
  png.format = PNG_FORMAT_RGB;
  sim::RgbImage out;
  out.width = static_cast<int>(png.width);
  out.height = static_cast<int>(png.height);
  out.rgb.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, out.rgb.data(), 0, nullptr)) throw fail();
  return out;
}

sim::RgbImage read_png(const std::string& path) { return decode_png(read_file(path), path); }

}  // namespace sarad::render
