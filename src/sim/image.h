// Palette images: the renderer draws with a fixed palette of highway-env's
// colours, so a frame goes to GIF and PNG as it is and to video as RGB.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sarad::sim {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

// Palette indices. The colours are highway-env's (graphics.py, road/graphics.py):
// the road GREY, WHITE markings, the vehicles' dark outline, the ego GREEN,
// other (IDM) vehicles BLUE, the LinearVehicle family YELLOW, crashed vehicles
// RED, headlights lightened, road objects (obstacles) YELLOW.
enum Colour : uint8_t {
  kRoad,
  kMarking,
  kOutline,
  kEgo,
  kEgoLight,
  kOther,
  kOtherLight,
  kCrashed,
  kCrashedLight,
  kObstacle,
  kLinear,
  kLinearLight,
};
constexpr int kPaletteSize = 16;  // a power of two for GIF; unused entries are black
const std::array<Rgb, kPaletteSize>& palette();

// Row-major palette indices, (0, 0) top left.
struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;

  // w x h pixels, all road colour.
  void resize(int w, int h) {
    width = w;
    height = h;
    pixels.assign(static_cast<size_t>(w) * h, kRoad);
  }
  uint8_t at(int x, int y) const { return pixels[static_cast<size_t>(y) * width + x]; }
  // 3 bytes per pixel, row-major, appended to `out`.
  void append_rgb(std::vector<uint8_t>* out) const;
};

// Row-major RGB (what PNG files decode to).
struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  Rgb at(int x, int y) const {
    const size_t i = 3 * (static_cast<size_t>(y) * width + x);
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

RgbImage to_rgb(const Image& image);

}  // namespace sarad::sim
