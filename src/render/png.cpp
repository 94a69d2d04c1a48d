#include "render/png.h"

#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <cstdlib>

#include "base/error.h"
#include "base/files.h"

namespace sarad::render {

namespace {

constexpr char kSignature[] = "\x89PNG\r\n\x1a\n";
constexpr size_t kSignatureSize = 8;

void put_u32(std::string* out, uint32_t v) {
  const char bytes[4] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                         static_cast<char>(v)};
  out->append(bytes, 4);
}

uint32_t get_u32(const std::string& data, size_t at) {
  const auto b = [&](size_t i) { return static_cast<uint32_t>(static_cast<uint8_t>(data[at + i])); };
  return b(0) << 24 | b(1) << 16 | b(2) << 8 | b(3);
}

void put_chunk(std::string* out, const char type[4], const std::string& body) {
  put_u32(out, static_cast<uint32_t>(body.size()));
  const size_t start = out->size();
  out->append(type, 4);
  out->append(body);
  const auto* bytes = reinterpret_cast<const Bytef*>(out->data() + start);
  put_u32(out, static_cast<uint32_t>(crc32(0, bytes, static_cast<uInt>(out->size() - start))));
}

// Paeth predictor of the PNG specification (s.9.4).
uint8_t paeth(uint8_t a, uint8_t b, uint8_t c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

}  // namespace

std::string encode_png(const Image& image) {
  std::string png(kSignature, kSignatureSize);
  std::string header;
  put_u32(&header, static_cast<uint32_t>(image.width));
  put_u32(&header, static_cast<uint32_t>(image.height));
  header += std::string("\x08\x03\x00\x00\x00", 5);  // bit depth 8, palette, deflate, filter set 0, no interlace
  put_chunk(&png, "IHDR", header);
  std::string colours;
  for (const Rgb& c : palette()) colours += {static_cast<char>(c.r), static_cast<char>(c.g), static_cast<char>(c.b)};
  put_chunk(&png, "PLTE", colours);
  // Filter type 0 on every row: palette indices do not predict well.
  std::string raw;
  raw.reserve(static_cast<size_t>(image.height) * (image.width + 1));
  for (int y = 0; y < image.height; ++y) {
    raw += '\0';
    raw.append(reinterpret_cast<const char*>(image.pixels.data()) + static_cast<size_t>(y) * image.width, image.width);
  }
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string deflated(size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(deflated.data()), &size, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), 6) != Z_OK) {
    throw std::runtime_error("zlib compress2 failed");
  }
  deflated.resize(size);
  put_chunk(&png, "IDAT", deflated);
  put_chunk(&png, "IEND", "");
  return png;
}

RgbImage decode_png(const std::string& data, const std::string& what) {
  const auto fail = [&](const std::string& why) { return InputError(what + ": not a supported PNG (" + why + ")"); };
  if (data.size() < kSignatureSize || data.compare(0, kSignatureSize, kSignature, kSignatureSize) != 0)
    throw fail("no PNG signature");
  int width = 0, height = 0, colour_type = -1;
  std::string deflated, colours;
  for (size_t at = kSignatureSize; at + 12 <= data.size();) {
    const uint32_t length = get_u32(data, at);
    if (at + 12 + static_cast<size_t>(length) > data.size()) throw fail("truncated chunk");
    const std::string type = data.substr(at + 4, 4);
    const std::string body = data.substr(at + 8, length);
    at += 12 + length;
    if (type == "IHDR") {
      if (body.size() != 13) throw fail("bad IHDR");
      width = static_cast<int>(get_u32(body, 0));
      height = static_cast<int>(get_u32(body, 4));
      colour_type = static_cast<uint8_t>(body[9]);
      if (body[8] != 8) throw fail("bit depth " + std::to_string(static_cast<uint8_t>(body[8])) + ", only 8 is read");
      if (body[12] != 0) throw fail("interlaced");
    } else if (type == "PLTE") {
      colours = body;
    } else if (type == "IDAT") {
      deflated += body;
    } else if (type == "IEND") {
      break;
    }
  }
  int channels = 0;
  switch (colour_type) {
    case 0: channels = 1; break;
    case 2: channels = 3; break;
    case 3: channels = 1; break;
    case 4: channels = 2; break;
    case 6: channels = 4; break;
    default: throw fail("no IHDR or colour type " + std::to_string(colour_type));
  }
  if (width <= 0 || height <= 0 || width > 1 << 15 || height > 1 << 15) throw fail("bad size");
  const size_t stride = static_cast<size_t>(width) * channels;
  std::string raw(static_cast<size_t>(height) * (stride + 1), '\0');
  uLongf raw_size = static_cast<uLongf>(raw.size());
  if (uncompress(reinterpret_cast<Bytef*>(raw.data()), &raw_size, reinterpret_cast<const Bytef*>(deflated.data()),
                 static_cast<uLong>(deflated.size())) != Z_OK ||
      raw_size != raw.size()) {
    throw fail("bad image data");
  }
  std::vector<uint8_t> rows(static_cast<size_t>(height) * stride);
  for (int y = 0; y < height; ++y) {
    const auto* in = reinterpret_cast<const uint8_t*>(raw.data()) + static_cast<size_t>(y) * (stride + 1);
    uint8_t* row = rows.data() + static_cast<size_t>(y) * stride;
    const uint8_t* up = y > 0 ? row - stride : nullptr;
    const uint8_t filter = in[0];
    for (size_t i = 0; i < stride; ++i) {
      const uint8_t a = i >= static_cast<size_t>(channels) ? row[i - channels] : 0;
      const uint8_t b = up ? up[i] : 0;
      const uint8_t c = up && i >= static_cast<size_t>(channels) ? up[i - channels] : 0;
      uint8_t predicted = 0;
      switch (filter) {
        case 0: break;
        case 1: predicted = a; break;
        case 2: predicted = b; break;
        case 3: predicted = static_cast<uint8_t>((a + b) / 2); break;
        case 4: predicted = paeth(a, b, c); break;
        default: throw fail("filter type " + std::to_string(filter));
      }
      row[i] = static_cast<uint8_t>(in[1 + i] + predicted);
    }
  }
  RgbImage image{width, height, std::vector<uint8_t>(static_cast<size_t>(width) * height * 3)};
  for (size_t p = 0; p < static_cast<size_t>(width) * height; ++p) {
    const uint8_t* px = rows.data() + p * channels;
    uint8_t* out = image.rgb.data() + 3 * p;
    if (colour_type == 3) {
      if (3 * static_cast<size_t>(px[0]) + 2 >= colours.size()) throw fail("palette index out of range");
      std::memcpy(out, colours.data() + 3 * px[0], 3);
    } else if (channels <= 2) {
      out[0] = out[1] = out[2] = px[0];
    } else {
      std::memcpy(out, px, 3);
    }
  }
  return image;
}

RgbImage read_png(const std::string& path) { return decode_png(read_file(path), path); }

}  // namespace sarad::render
