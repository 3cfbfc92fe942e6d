// The `ibrac` subcommands register themselves here, one file per subcommand (cmd_*.cpp), so
// main.cpp stays a dispatcher. Exit codes, for every subcommand:
//   0 success, 1 the work failed (bad data file, damaged stream, I/O), 2 bad command line.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

#include "base/status.h"

namespace ibrac::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

struct Command {
  int order;  // position in `ibrac --help`
  // Adds the subcommand to `app` and returns the function that runs it once parsed.
  std::function<std::function<int()>(CLI::App& app)> install;
};

// Called from a static object in each cmd_*.cpp.
bool register_command(Command command);

// Prints "ibrac: <message>" on one line to stderr and returns the exit code it deserves.
int report(const Status& status);

}  // namespace ibrac::cli
