// Running another program and reading what it prints.
#pragma once

#include <string>
#include <vector>

namespace sarad {

struct CommandResult {
  int status = -1;     // exit status; 128 + N when signal N ended it; -1 when it could not start
  std::string output;  // stdout and stderr together
};

// Runs argv[0] (searched on PATH) with its arguments and waits for it.
CommandResult run_command(const std::vector<std::string>& argv);

// The full path of `program` on PATH, or "" when it is not there.
std::string find_on_path(const std::string& program);

}  // namespace sarad
