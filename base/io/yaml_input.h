// Reading YAML config files safely: every YAML armenv reads (robot spec, spec draws, ros_control
// controllers, env config, randomisation file) is parsed through here. yaml-cpp 0.7 keeps the
// last of two equal keys without a word and builds its tree at several hundred bytes per node,
// so a file is checked on its parser events before any tree is built: a duplicate key in any
// map, at any depth, is an error naming the key and both lines; the text's size, its node count
// (an alias counts as the nodes it repeats) and its nesting depth are bounded. docs/input_limits.md
// documents the limits.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace armenv {

// the largest YAML config file armenv reads, bytes (1 MiB; the paper arm's spec is 7 kB)
constexpr uint64_t kMaxConfigFileBytes = uint64_t{1} << 20;
// the most YAML nodes (scalars, sequences, maps) a config file may hold, aliases expanded
// (yaml-cpp 0.7 costs about 0.5 kB per node: ~50 MB at the limit)
constexpr int64_t kMaxConfigNodes = 100000;
// the deepest nesting of sequences and maps a config file may have
constexpr int kMaxConfigDepth = 64;

struct YamlLimits {
  uint64_t max_bytes = kMaxConfigFileBytes;
  int64_t max_nodes = kMaxConfigNodes;
  int max_depth = kMaxConfigDepth;
};

// what LoadYaml refuses: where (source, 1-based line and column; 0 = the whole text) and why;
// what() is "SOURCE:LINE: MESSAGE" ("SOURCE: MESSAGE" for line 0)
class YamlError : public std::invalid_argument {
 public:
  YamlError(const std::string& source, int line, int column, const std::string& message);
  const std::string& source() const { return source_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& message() const { return message_; }

 private:
  std::string source_;
  int line_, column_;
  std::string message_;
};

// (YAML text, its name for messages (a path), limits) => the root node of its one document (a
// null node for an empty text). Throws YamlError for: text over max_bytes; a syntax error
// (yaml-cpp's message); more than max_nodes nodes; nesting deeper than max_depth; a key given
// twice in one map ("duplicate key 'mass' in randomize (first at line 2)"); a map key that is
// not a scalar; a second document.
YAML::Node LoadYaml(const std::string& text, const std::string& source,
                    const YamlLimits& limits = {});

}  // namespace armenv
