#include "tools/common/flags.h"

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>

#include "base/io/text_io.h"

namespace armenv::cli {

FlagParser::FlagParser(std::string program, std::string synopsis)
    : program_(std::move(program)), synopsis_(std::move(synopsis)) {}

void FlagParser::AddString(const std::string& name, std::string* out, const std::string& help) {
  options_.push_back({name, help, true, false, [out](const std::string& v, std::string*) {
                        *out = v;
                        return true;
                      }});
}

namespace {
bool ParseInteger(const std::string& v, long long* out, std::string* err) {
  errno = 0;
  char* end = nullptr;
  long long x = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno == ERANGE) {
    *err = "'" + v + "' is not an integer";
    return false;
  }
  *out = x;
  return true;
}
}  // namespace

void FlagParser::AddInt(const std::string& name, int* out, const std::string& help) {
  options_.push_back({name, help, true, false, [out](const std::string& v, std::string* err) {
                        long long x = 0;
                        if (!ParseInteger(v, &x, err)) return false;
                        if (x < INT_MIN || x > INT_MAX) {
                          *err = "'" + v + "' is out of range";
                          return false;
                        }
                        *out = static_cast<int>(x);
                        return true;
                      }});
}

void FlagParser::AddInt64(const std::string& name, long long* out, const std::string& help) {
  options_.push_back({name, help, true, false, [out](const std::string& v, std::string* err) {
                        return ParseInteger(v, out, err);
                      }});
}

void FlagParser::AddDouble(const std::string& name, double* out, const std::string& help) {
  options_.push_back({name, help, true, false, [out](const std::string& v, std::string* err) {
                        if (!ParseDouble(v, out)) {
                          *err = "'" + v + "' is not a number";
                          return false;
                        }
                        return true;
                      }});
}

void FlagParser::AddDoubleList(const std::string& name, std::vector<double>* out,
                               const std::string& help) {
  options_.push_back({name, help, true, false, [out](const std::string& v, std::string* err) {
                        return ParseDoubleList(v, out, err);
                      }});
}

void FlagParser::AddBool(const std::string& name, bool* out, const std::string& help) {
  options_.push_back({name, help, false, false, [out](const std::string&, std::string*) {
                        *out = true;
                        return true;
                      }});
}

void FlagParser::AddRepeated(const std::string& name, std::vector<std::string>* out,
                             const std::string& help) {
  options_.push_back({name, help, true, false, [out](const std::string& v, std::string*) {
                        out->push_back(v);
                        return true;
                      }});
}

void FlagParser::AddPositional(const std::string& name, std::string* out, const std::string& help) {
  positionals_.push_back({name, help, out, true});
}

void FlagParser::AddOptionalPositional(const std::string& name, std::string* out,
                                       const std::string& help) {
  positionals_.push_back({name, help, out, false});
}

FlagParser::Option* FlagParser::Find(const std::string& name) {
  for (auto& o : options_) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

bool FlagParser::Given(const std::string& name) const {
  for (const auto& o : options_) {
    if (o.name == name) return o.given;
  }
  return false;
}

std::string FlagParser::HelpText() const {
  std::string text = "usage: " + synopsis_ + "\n";
  for (const auto& p : positionals_) {
    text += "  " + p.name + (p.required ? "" : " (optional)") + "\n      " + p.help + "\n";
  }
  for (const auto& o : options_) {
    text += "  --" + o.name + (o.takes_value ? " VALUE" : "") + "\n      " + o.help + "\n";
  }
  return text;
}

int FlagParser::UsageError(const std::string& message) const {
  std::fprintf(stderr, "%s: %s\nusage: %s (try --help)\n", program_.c_str(), message.c_str(),
               synopsis_.c_str());
  return kExitUsage;
}

bool FlagParser::Parse(int argc, char** argv, int first, int* exit_code) {
  size_t next_positional = 0;
  bool only_positionals = false;
  for (int i = first; i < argc; ++i) {
    std::string arg = argv[i];
    // help
    if (!only_positionals && (arg == "-h" || arg == "--help")) {
      std::fputs(HelpText().c_str(), stdout);
      *exit_code = kExitOk;
      return false;
    }
    if (!only_positionals && arg == "--") {
      only_positionals = true;
      continue;
    }
    // options: --name value, --name=value
    if (!only_positionals && arg.size() > 2 && arg.compare(0, 2, "--") == 0) {
      std::string name = arg.substr(2);
      std::string value;
      bool has_inline = false;
      if (auto eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        has_inline = true;
      }
      Option* o = Find(name);
      if (!o) {
        *exit_code = UsageError("unknown option --" + name);
        return false;
      }
      if (o->takes_value && !has_inline) {
        if (i + 1 >= argc) {
          *exit_code = UsageError("option --" + name + " needs a value");
          return false;
        }
        value = argv[++i];
      } else if (!o->takes_value && has_inline) {
        *exit_code = UsageError("option --" + name + " takes no value");
        return false;
      }
      std::string err;
      if (!o->set(value, &err)) {
        *exit_code = UsageError("--" + name + ": " + err);
        return false;
      }
      o->given = true;
      continue;
    }
    // single-dash short forms are not supported except "-o" as an alias of "--out"/"--output"
    if (!only_positionals && arg == "-o") {
      Option* o = Find("out");
      if (!o) o = Find("output");
      if (!o || i + 1 >= argc) {
        *exit_code = UsageError(o ? "option -o needs a value" : "unknown option -o");
        return false;
      }
      std::string err;
      if (!o->set(argv[++i], &err)) {
        *exit_code = UsageError("-o: " + err);
        return false;
      }
      o->given = true;
      continue;
    }
    if (!only_positionals && arg.size() > 1 && arg[0] == '-' && !(arg[1] >= '0' && arg[1] <= '9')) {
      *exit_code = UsageError("unknown option " + arg);
      return false;
    }
    // positionals
    if (next_positional >= positionals_.size()) {
      *exit_code = UsageError("unexpected argument '" + arg + "'");
      return false;
    }
    *positionals_[next_positional++].out = arg;
  }
  // required positionals present?
  for (size_t k = next_positional; k < positionals_.size(); ++k) {
    if (positionals_[k].required) {
      *exit_code = UsageError("missing argument " + positionals_[k].name);
      return false;
    }
  }
  *exit_code = kExitOk;
  return true;
}

}  // namespace armenv::cli
