// A small command-line flag parser shared by every armenv tool, so that all of them agree:
// `--name value` or `--name=value`, `--flag` for booleans, positionals in order, `-h/--help`.
// A usage error prints one line naming the flag plus the usage text, and the tool exits 2.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace armenv::cli {

// exit codes shared by every tool
inline constexpr int kExitOk = 0;
inline constexpr int kExitInvalidInput = 1;
inline constexpr int kExitUsage = 2;

class FlagParser {
 public:
  // `program` is what error lines start with ("armenv model table"); `synopsis` is the usage line.
  FlagParser(std::string program, std::string synopsis);

  // option registration; `out` keeps its value when the flag is absent (that is the default).
  void AddString(const std::string& name, std::string* out, const std::string& help);
  void AddInt(const std::string& name, int* out, const std::string& help);
  void AddInt64(const std::string& name, long long* out, const std::string& help);
  void AddDouble(const std::string& name, double* out, const std::string& help);
  // comma/space separated numbers ("0,0.5,1")
  void AddDoubleList(const std::string& name, std::vector<double>* out, const std::string& help);
  void AddBool(const std::string& name, bool* out, const std::string& help);
  // repeated flag: every occurrence is appended
  void AddRepeated(const std::string& name, std::vector<std::string>* out, const std::string& help);
  // a required positional argument, in order of registration
  void AddPositional(const std::string& name, std::string* out, const std::string& help);
  // an optional positional (only after all required ones)
  void AddOptionalPositional(const std::string& name, std::string* out, const std::string& help);

  // (argv[first..argc)) => flags filled. Returns true when the tool should go on; otherwise it
  // has printed the error (or the help text for -h/--help) and `*exit_code` is what main returns
  // (kExitUsage, or kExitOk after help):   int rc; if (!p.Parse(argc, argv, first, &rc)) return rc;
  [[nodiscard]] bool Parse(int argc, char** argv, int first, int* exit_code);

  // whether a flag was given explicitly on the command line
  bool Given(const std::string& name) const;

  // print "program: message" + a hint to stderr and return kExitUsage
  int UsageError(const std::string& message) const;
  std::string HelpText() const;
  const std::string& program() const { return program_; }

 private:
  struct Option {
    std::string name;
    std::string help;
    bool takes_value = true;
    bool given = false;
    std::function<bool(const std::string&, std::string*)> set;  // (text) => ok, error
  };
  struct Positional {
    std::string name;
    std::string help;
    std::string* out;
    bool required;
  };
  Option* Find(const std::string& name);

  std::string program_;
  std::string synopsis_;
  std::vector<Option> options_;
  std::vector<Positional> positionals_;
};

}  // namespace armenv::cli
