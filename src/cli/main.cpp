// ibrac: remote rendering with IBRAC. This file only dispatches to the subcommands.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "base/version.h"
#include "cli/command.h"

namespace ibrac::cli {
namespace {

std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}

}  // namespace

bool register_command(Command command) {
  registry().push_back(std::move(command));
  return true;
}

int report(const Status& status, int exit_code) {
  if (status.ok()) return kExitOk;
  std::fprintf(stderr, "ibrac: %s\n", status.message().c_str());
  return exit_code;
}

}  // namespace ibrac::cli

int main(int argc, char** argv) {
  using namespace ibrac::cli;
  CLI::App app{
      "ibrac: remote rendering with IBRAC (image-based rendering acceleration and compression).\n"
      "The server ray-casts a volume or mesh; an image-based renderer shared by server and\n"
      "client predicts each new view from a reference image, so only the pixels it cannot\n"
      "predict are rendered and sent.",
      "ibrac"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("ibrac ") + ibrac::kIbracVersion);
  std::sort(registry().begin(), registry().end(),
            [](const Command& a, const Command& b) { return a.order < b.order; });
  std::vector<std::pair<CLI::App*, std::function<int()>>> runners;
  for (Command& c : registry()) {
    const size_t before = app.get_subcommands({}).size();
    std::function<int()> run = c.install(app);
    auto subs = app.get_subcommands({});
    if (subs.size() > before) runners.emplace_back(subs.back(), std::move(run));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // One line in the house style, like every other error.
    std::string message = e.what();
    if (argc > 1 && argv[1][0] != '-') {
      bool known = false;
      std::string names;
      for (CLI::App* sub : app.get_subcommands({})) {
        known = known || sub->get_name() == argv[1];
        names += (names.empty() ? "" : ", ") + sub->get_name();
      }
      if (!known) message = "unknown subcommand '" + std::string(argv[1]) + "' (" + names + ")";
    }
    std::fprintf(stderr, "ibrac: %s (see ibrac --help)\n", message.c_str());
    return kExitUsage;
  }
  try {
    for (auto& [sub, run] : runners) {
      if (sub->parsed()) return run();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ibrac: %s\n", e.what());
    return kExitFailure;
  }
  return kExitUsage;
}
