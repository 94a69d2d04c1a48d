// Errors that reach the user, in two kinds the CLI tells apart.
//
// InputError: something the user supplied (a config key, a value, a file, a CLI
// argument) is wrong. The message is one line and names the offending file, key
// or value. The CLI prints it and exits with status 2.
//
// EnvironmentError: the machine failed, not the input (a full disk, a directory
// that cannot be written, a database that is busy or fails its I/O, a cluster
// command). The message is one line and says what failed on which file or
// command. The CLI prints it and exits with status 1.
#pragma once

#include <stdexcept>
#include <string>

namespace sarad {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// An input file that does not exist (Python: FileNotFoundError).
class MissingFile : public InputError {
 public:
  using InputError::InputError;
};

class EnvironmentError : public std::runtime_error {
 public:
  explicit EnvironmentError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace sarad
