#include "sim/image.h"

namespace sarad::sim {

namespace {

// VehicleGraphics.lighten: each channel / 0.68, capped at 255.
constexpr Rgb lighten(Rgb c) {
  const auto up = [](uint8_t v) { return static_cast<uint8_t>(v / 0.68 > 255 ? 255 : v / 0.68); };
  return {up(c.r), up(c.g), up(c.b)};
}

constexpr Rgb kGrey{100, 100, 100}, kWhite{255, 255, 255}, kBlack{60, 60, 60};
constexpr Rgb kGreen{50, 200, 0}, kBlue{100, 200, 255}, kRed{255, 100, 100}, kYellow{200, 200, 0};

}  // namespace

const std::array<Rgb, kPaletteSize>& palette() {
  static const std::array<Rgb, kPaletteSize> colours = {
      kGrey, kWhite, kBlack, kGreen, lighten(kGreen), kBlue, lighten(kBlue), kRed, lighten(kRed), kYellow, kYellow, lighten(kYellow)};
  return colours;
}

void Image::append_rgb(std::vector<uint8_t>* out) const {
  const auto& p = palette();
  out->reserve(out->size() + 3 * pixels.size());
  for (uint8_t index : pixels) {
    out->push_back(p[index].r);
    out->push_back(p[index].g);
    out->push_back(p[index].b);
  }
}

RgbImage to_rgb(const Image& image) {
  RgbImage rgb{image.width, image.height, {}};
  image.append_rgb(&rgb.rgb);
  return rgb;
}

}  // namespace sarad::sim
