// Subcommand registry of the `armenv` tool. Each subcommand lives in its own file under
// tools/armenv/ and registers itself:
//
//   ARMENV_COMMAND("model table", "print the DH table, transforms and link inertias", RunTable);
//
// Names may have one or two words; `armenv model table ...` finds "model table" first, then
// "model". The function receives argc/argv with argv[0] = "armenv" and `first` = the index of
// the first argument after the command words, and returns the process exit code.
#pragma once

#include <string>
#include <vector>

namespace armenv::cli {

using CommandFn = int (*)(int argc, char** argv, int first);

struct Command {
  std::string name;
  std::string summary;
  CommandFn run;
};

// all registered commands, sorted by name
std::vector<Command> RegisteredCommands();

struct CommandRegistrar {
  CommandRegistrar(const char* name, const char* summary, CommandFn fn);
};

}  // namespace armenv::cli

#define ARMENV_CONCAT_INNER(a, b) a##b
#define ARMENV_CONCAT(a, b) ARMENV_CONCAT_INNER(a, b)
#define ARMENV_COMMAND(name, summary, fn) \
  static ::armenv::cli::CommandRegistrar ARMENV_CONCAT(armenv_command_, __LINE__)(name, summary, fn)
