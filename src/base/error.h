// Errors that reach the user.
//
// InputError: something the user supplied (a config key, a value, a file, a CLI
// argument) is wrong. The message is one line and names the offending file, key
// or value. The CLI prints it and exits with status 2.
#pragma once

#include <stdexcept>
#include <string>

namespace sarad {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace sarad
