#include "base/blob_file.h"

#include <sstream>

#include "base/binary_io.h"
#include "base/error.h"
#include "base/files.h"

namespace sarad {
namespace {

constexpr uint32_t kFormatVersion = 1;

uint64_t fnv1a(const std::string& bytes) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

}  // namespace

void write_sections(const std::string& path, const std::string& magic, const Sections& sections) {
  std::ostringstream out;
  out << magic;
  write_pod(out, kFormatVersion);
  write_pod<uint32_t>(out, static_cast<uint32_t>(sections.size()));
  for (const auto& [name, bytes] : sections) {
    write_string(out, name);
    write_string(out, bytes);
  }
  std::string content = out.str();
  const uint64_t checksum = fnv1a(content);
  content.append(reinterpret_cast<const char*>(&checksum), sizeof checksum);
  write_file_atomic(path, content);
}

Sections read_sections(const std::string& path, const std::string& magic) {
  const std::string content = read_file(path);
  if (content.size() < magic.size() + 16 || content.compare(0, magic.size(), magic) != 0)
    throw InputError(path + ": not a " + magic + " file");
  const std::string body = content.substr(0, content.size() - sizeof(uint64_t));
  uint64_t checksum;
  content.copy(reinterpret_cast<char*>(&checksum), sizeof checksum, body.size());
  if (checksum != fnv1a(body)) throw InputError(path + ": corrupt (checksum mismatch)");
  std::istringstream in(body);
  in.seekg(static_cast<std::streamoff>(magic.size()));
  try {
    if (read_pod<uint32_t>(in) != kFormatVersion) throw InputError(path + ": unsupported format version");
    const uint32_t count = read_pod<uint32_t>(in);
    Sections sections;
    for (uint32_t k = 0; k < count; ++k) {
      std::string name = read_string(in, 1 << 10);
      sections[name] = read_string(in);
    }
    return sections;
  } catch (const CorruptData& e) {
    throw InputError(path + ": corrupt (" + e.what() + ")");
  }
}

}  // namespace sarad
