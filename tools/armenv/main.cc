// armenv: one command with subcommands (model, rollout, tune, serve, agent, render, bench, ...).
// This file only dispatches; each subcommand registers itself with ARMENV_COMMAND.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "tools/common/command.h"
#include "tools/common/flags.h"

namespace {

void PrintCommands(std::FILE* out) {
  std::fprintf(out, "usage: armenv COMMAND [ARGS...]   (armenv COMMAND --help for its flags)\n\n");
  for (const auto& c : armenv::cli::RegisteredCommands()) {
    std::fprintf(out, "  %-18s %s\n", c.name.c_str(), c.summary.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  using armenv::cli::kExitUsage;
  if (argc < 2) {
    PrintCommands(stderr);
    return kExitUsage;
  }
  if (!std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "--help") ||
      !std::strcmp(argv[1], "help")) {
    PrintCommands(stdout);
    return 0;
  }
  // longest match: two words first, then one
  const auto commands = armenv::cli::RegisteredCommands();
  const armenv::cli::Command* found = nullptr;
  int first = 2;
  if (argc >= 3) {
    std::string two = std::string(argv[1]) + " " + argv[2];
    for (const auto& c : commands) {
      if (c.name == two) {
        found = &c;
        first = 3;
      }
    }
  }
  if (!found) {
    for (const auto& c : commands) {
      if (c.name == argv[1]) found = &c;
    }
  }
  if (!found) {
    // a known group with an unknown or missing second word
    std::string group = argv[1];
    bool is_group = false;
    for (const auto& c : commands) is_group |= c.name.rfind(group + " ", 0) == 0;
    if (is_group) {
      std::fprintf(stderr, "armenv %s: %s\n", group.c_str(),
                   argc >= 3 ? ("unknown subcommand '" + std::string(argv[2]) + "'").c_str()
                             : "missing subcommand");
    } else {
      std::fprintf(stderr, "armenv: unknown command '%s'\n", argv[1]);
    }
    PrintCommands(stderr);
    return kExitUsage;
  }
  // no exception ever escapes as a crash: it becomes one error line and exit code 1
  try {
    return found->run(argc, argv, first);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armenv %s: error: %s\n", found->name.c_str(), e.what());
    return armenv::cli::kExitInvalidInput;
  }
}
