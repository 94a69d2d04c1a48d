// A file of named binary sections with a checksum (checkpoints, datasets).
//
// Layout: magic, format version, section count, then per section its name
// and bytes (length-prefixed), then an FNV-1a-64 checksum of everything
// before it. Written atomically (temp file + rename).
#pragma once

#include <map>
#include <string>

namespace sarad {

using Sections = std::map<std::string, std::string>;

// Throws InputError naming the path when it cannot be written.
void write_sections(const std::string& path, const std::string& magic, const Sections& sections);
// Throws InputError naming the path when it is missing, of another kind
// (magic), truncated or fails its checksum.
Sections read_sections(const std::string& path, const std::string& magic);

}  // namespace sarad
