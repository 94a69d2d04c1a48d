// A file of named binary sections with a checksum (checkpoints, datasets).
//
// Layout: magic, format version, section count, then per section its name
// and bytes (length-prefixed), then an FNV-1a-64 checksum of everything
// before it. Written atomically (temp file + rename).
#pragma once

#include <map>
#include <sstream>
#include <string>

#include "base/binary_io.h"

namespace sarad {

using Sections = std::map<std::string, std::string>;

// Throws InputError naming the path when it cannot be written.
void write_sections(const std::string& path, const std::string& magic, const Sections& sections);
// Throws InputError naming the path when it is missing, of another kind
// (magic), truncated or fails its checksum.
Sections read_sections(const std::string& path, const std::string& magic);

// A section holding one trivially copyable value (a part's counts).
template <typename T>
std::string pod_section(const T& value) {
  std::ostringstream out;
  write_pod(out, value);
  return out.str();
}

// The named section of `sections`; throws CorruptData when it is missing.
inline const std::string& section_of(const Sections& sections, const std::string& name) {
  const auto it = sections.find(name);
  if (it == sections.end()) throw CorruptData("no " + name + " section");
  return it->second;
}

// The value of a pod_section; throws CorruptData when missing or short.
template <typename T>
T read_pod_section(const Sections& sections, const std::string& name) {
  std::istringstream in(section_of(sections, name));
  return read_pod<T>(in);
}

}  // namespace sarad
