#include "base/io/yaml_input.h"

#include <yaml-cpp/eventhandler.h>

#include <sstream>
#include <unordered_map>
#include <vector>

namespace armenv {

namespace {

// what a parse stopped for, thrown from inside the event handler (yaml-cpp lets it through)
struct Stop {
  int line, column;
  std::string message;
};

// checks a document on its parser events: node count (aliases expanded), depth, duplicate and
// non-scalar keys. Builds nothing but one frame per open collection.
class Checker : public YAML::EventHandler {
 public:
  explicit Checker(const YamlLimits& limits) : limits_(limits) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    static const std::string kNull = "~";
    Leaf(mark, anchor, 1, &kNull);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    auto it = sizes_.find(anchor);
    Leaf(mark, 0, it == sizes_.end() ? 1 : it->second, nullptr);
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                const std::string& value) override {
    Leaf(mark, anchor, 1, &value);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    Open(mark, anchor, false);
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    Open(mark, anchor, true);
  }
  void OnMapEnd() override { Close(); }

 private:
  struct Frame {
    bool is_map;
    bool at_key = true;                          // maps: the next node is a key
    YAML::anchor_t anchor;                       // 0 = none
    int64_t first_node;                          // nodes_ before this collection
    int64_t items = 0;                           // sequences: items so far
    std::string key;                             // maps: the key whose value is being read
    std::unordered_map<std::string, int> lines;  // maps: key => its 1-based line
  };

  [[noreturn]] static void Fail(const YAML::Mark& mark, const std::string& message) {
    throw Stop{mark.line + 1, mark.column + 1, message};
  }

  // => "randomize.mass.bodies[3]", where the current node is
  std::string Path() const {
    std::string path;
    for (const Frame& f : stack_) {
      if (f.is_map && !f.at_key) {
        path += (path.empty() ? "" : ".") + f.key;
      } else if (!f.is_map) {
        path += "[" + std::to_string(f.items) + "]";
      }
    }
    return path;
  }

  void Count(const YAML::Mark& mark, int64_t nodes) {
    nodes_ += nodes;
    if (nodes_ > limits_.max_nodes) {
      Fail(mark, "more than " + std::to_string(limits_.max_nodes) +
                     " YAML nodes (the config-file limit; an alias counts as the nodes it "
                     "repeats)");
    }
  }

  // (a node starts) => a key checked, or the parent told a value started
  void Enter(const YAML::Mark& mark, const std::string* key_text) {
    if (stack_.empty() || !stack_.back().is_map || !stack_.back().at_key) return;
    Frame& map = stack_.back();
    if (!key_text) Fail(mark, "a map key must be a scalar" + In());
    auto [it, fresh] = map.lines.emplace(*key_text, mark.line + 1);
    if (!fresh) {
      Fail(mark, "duplicate key '" + *key_text + "'" + In() + " (first at line " +
                     std::to_string(it->second) + ")");
    }
    map.key = *key_text;
  }

  // => " in randomize.mass" (the enclosing map's path), or ""
  std::string In() const {
    const std::string path = Path();
    return path.empty() ? "" : " in " + path;
  }

  // (a node ended) => the parent moves on to its next key or item
  void Done() {
    if (stack_.empty()) return;
    Frame& f = stack_.back();
    if (f.is_map) {
      f.at_key = !f.at_key;
    } else {
      ++f.items;
    }
  }

  void Leaf(const YAML::Mark& mark, YAML::anchor_t anchor, int64_t nodes,
            const std::string* key_text) {
    Count(mark, nodes);
    Enter(mark, key_text);
    if (anchor) sizes_[anchor] = nodes;
    Done();
  }

  void Open(const YAML::Mark& mark, YAML::anchor_t anchor, bool is_map) {
    Count(mark, 1);
    Enter(mark, nullptr);
    if (static_cast<int>(stack_.size()) >= limits_.max_depth) {
      Fail(mark, "nested deeper than " + std::to_string(limits_.max_depth) +
                     " levels (the config-file limit)");
    }
    Frame f;
    f.is_map = is_map;
    f.anchor = anchor;
    f.first_node = nodes_ - 1;
    stack_.push_back(std::move(f));
  }

  void Close() {
    const Frame& f = stack_.back();
    if (f.anchor) sizes_[f.anchor] = nodes_ - f.first_node;
    stack_.pop_back();
    Done();
  }

  YamlLimits limits_;
  int64_t nodes_ = 0;
  std::vector<Frame> stack_;
  std::unordered_map<YAML::anchor_t, int64_t> sizes_;  // anchor => the nodes it stands for
};

}  // namespace

YamlError::YamlError(const std::string& source, int line, int column, const std::string& message)
    : std::invalid_argument(source + (line > 0 ? ":" + std::to_string(line) : "") + ": " + message),
      source_(source),
      line_(line),
      column_(column),
      message_(message) {}

YAML::Node LoadYaml(const std::string& text, const std::string& source, const YamlLimits& limits) {
  if (text.size() > limits.max_bytes) {
    throw YamlError(source, 0, 0,
                    "is " + std::to_string(text.size()) + " bytes, over the " +
                        std::to_string(limits.max_bytes) + "-byte config-file limit");
  }
  // first the events: limits and keys checked, nothing built
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    Checker checker(limits);
    if (parser.HandleNextDocument(checker)) {
      // a second document: YAML::Load would silently ignore it
      Checker second(limits);
      if (parser.HandleNextDocument(second)) {
        throw YamlError(source, 0, 0,
                        "holds more than one YAML document (---); a config file is one");
      }
    }
  } catch (const Stop& s) {
    throw YamlError(source, s.line, s.column, s.message);
  } catch (const YAML::Exception& e) {
    throw YamlError(source, e.mark.line + 1, e.mark.column + 1, "YAML syntax error: " + e.msg);
  }
  // then the tree, known to be small
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw YamlError(source, e.mark.line + 1, e.mark.column + 1, "YAML syntax error: " + e.msg);
  }
}

}  // namespace armenv
