// File helpers that never leave a half-written file behind.
#pragma once

#include <string>

namespace sarad {

// Writes `content` to `path` through a temp file in the same directory and a
// rename, so readers see the old file or the new one, never a partial one.
// Throws InputError naming the path when it cannot be written.
void write_file_atomic(const std::string& path, const std::string& content);

// The whole file; throws InputError naming the path when it cannot be read.
std::string read_file(const std::string& path);

}  // namespace sarad
