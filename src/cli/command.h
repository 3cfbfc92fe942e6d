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

// Prints "ibrac: <message>" on one line to stderr and returns `exit_code`; kExitOk when ok.
//
// The exit code follows where an error came from, never its StatusCode: the same
// kInvalidArgument is a bad command line from an option check and failed work from a .tf
// file's parser. So every subcommand first checks its options without touching data (an error
// exits kExitUsage) and only then does the work (an error exits kExitFailure):
//   if (Status s = check_x_cli(*cli); !s.ok()) return report(s, kExitUsage);
//   return report(run_x(*cli), kExitFailure);
int report(const Status& status, int exit_code);

}  // namespace ibrac::cli
