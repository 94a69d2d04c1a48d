// File helpers that never leave a half-written file or line behind.
//
// Errors: a path in a directory that does not exist is the input's fault
// (InputError); any other failed write (a full disk, a file-size limit, a
// read-only or unwritable directory, an I/O error) is the environment's
// (EnvironmentError). Both name the path and the system's reason.
#pragma once

#include <string>

namespace sarad {

// Writes `content` to `path` through a temp file in the same directory and a
// rename, so readers see the old file or the new one, never a partial one.
void write_file_atomic(const std::string& path, const std::string& content);

// Appends `text` (whole lines) to `path`, creating it. Opened per call, so a
// process killed later keeps every line appended before. A failed write
// truncates the file back to its old size (no partial line) and throws.
void append_file(const std::string& path, const std::string& text);

// The whole file; throws InputError naming the path when it cannot be read.
std::string read_file(const std::string& path);

}  // namespace sarad
