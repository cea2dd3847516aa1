#include "env/net/spec_document.h"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "env/net/wire.h"

namespace armenv::net {
namespace {

// (number) => YAML scalar that reads back to the same double in yaml-cpp and in PyYAML (whose
// YAML 1.1 floats need a '.' and a signed exponent): shortest round-trip digits, ".inf",
// "-.inf", ".nan"
std::string FormatNumber(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char text[64];
  const auto end = std::to_chars(text, text + sizeof(text), v).ptr;
  std::string s(text, end);
  const size_t e = s.find('e');
  std::string mantissa = e == std::string::npos ? s : s.substr(0, e);
  std::string exponent = e == std::string::npos ? "" : s.substr(e + 1);
  if (mantissa.find('.') == std::string::npos) mantissa += ".0";
  if (!exponent.empty() && exponent[0] != '-' && exponent[0] != '+') exponent = "+" + exponent;
  return exponent.empty() ? mantissa : mantissa + "e" + exponent;
}

// (text) => a YAML double-quoted scalar: backslash, quote and control bytes escaped, UTF-8 as is
std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof(hex), "\\x%02x", c);
      out += hex;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

// writes each visited entry: "key: value" lines at the top, "  - {key: value, ...}" rows
class Writer {
 public:
  static constexpr bool kReads = false;
  void Text(const char* key, std::string& v) { Put(key, Quote(v)); }
  void Number(const char* key, double& v) { Put(key, FormatNumber(v)); }
  void Int(const char* key, int& v) { Put(key, std::to_string(v)); }
  void Flag(const char* key, bool& v) { Put(key, v ? "true" : "false"); }
  void Id(const char* key, int8_t& v) { Put(key, std::to_string(v)); }
  void Numbers(const char* key, std::vector<double>& v) {
    List(key, v, [](double x) { return FormatNumber(x); });
  }
  void Texts(const char* key, std::vector<std::string>& v) { List(key, v, Quote); }
  void Flags(const char* key, std::vector<int8_t>& v) {
    List(key, v, [](int8_t x) { return std::to_string(x); });
  }
  void Triple(const char* key, double* v) {
    std::vector<double> values(v, v + 3);
    Numbers(key, values);
  }
  // (key, rows, visit(visitor, row)) => "key:" and one flow map per row
  template <class T, class Visit>
  void Table(const char* key, std::vector<T>& rows, Visit visit) {
    text_ += std::string(key) + (rows.empty() ? ": []\n" : ":\n");
    for (T& row : rows) {
      text_ += "  - {";
      in_row_ = true;
      first_ = true;
      visit(*this, row);
      in_row_ = false;
      text_ += "}\n";
    }
  }
  const std::string& text() const { return text_; }

 private:
  template <class T, class Format>
  void List(const char* key, const std::vector<T>& v, Format format) {
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + format(v[i]);
    Put(key, s + "]");
  }
  void Put(const char* key, const std::string& value) {
    if (in_row_) {
      text_ += (first_ ? "" : ", ") + std::string(key) + ": " + value;
      first_ = false;
    } else {
      text_ += std::string(key) + ": " + value + "\n";
    }
  }
  std::string text_;
  bool in_row_ = false;
  bool first_ = true;
};

// reads each visited entry from a map node, checking its type and spending the value budget
class Reader {
 public:
  static constexpr bool kReads = true;
  Reader(const YAML::Node& map, std::string path, int* budget)
      : map_(map), path_(std::move(path)), budget_(budget) {}

  void Text(const char* key, std::string& v) { v = Scalar(key, Get(key), "a text").Scalar(); }
  void Number(const char* key, double& v) { v = ToNumber(key, Get(key)); }
  void Int(const char* key, int& v) {
    const YAML::Node n = Scalar(key, Get(key), "an integer");
    long long x = 0;
    if (!YAML::convert<long long>::decode(n, x) || x < std::numeric_limits<int32_t>::min() ||
        x > std::numeric_limits<int32_t>::max()) {
      Fail(key, "is not a 32-bit integer: '" + n.Scalar() + "'");
    }
    v = static_cast<int>(x);
  }
  void Flag(const char* key, bool& v) {
    const YAML::Node n = Scalar(key, Get(key), "true or false");
    if (!YAML::convert<bool>::decode(n, v)) Fail(key, "is not true or false: '" + n.Scalar() + "'");
  }
  void Id(const char* key, int8_t& v) {
    int x = 0;
    Int(key, x);
    if (x < -128 || x > 127) Fail(key, "is not an 8-bit integer: " + std::to_string(x));
    v = static_cast<int8_t>(x);
  }
  void Numbers(const char* key, std::vector<double>& v) {
    const YAML::Node n = Sequence(key);
    v.clear();
    for (size_t i = 0; i < n.size(); ++i) v.push_back(ToNumber(key, n[i], i));
  }
  void Texts(const char* key, std::vector<std::string>& v) {
    const YAML::Node n = Sequence(key);
    v.clear();
    for (size_t i = 0; i < n.size(); ++i) {
      v.push_back(Scalar((std::string(key) + "[" + std::to_string(i) + "]").c_str(), n[i], "a text")
                      .Scalar());
    }
  }
  void Flags(const char* key, std::vector<int8_t>& v) {
    const YAML::Node n = Sequence(key);
    v.clear();
    for (size_t i = 0; i < n.size(); ++i) {
      const std::string item = std::string(key) + "[" + std::to_string(i) + "]";
      int x = -1;
      if (!n[i].IsScalar() || !YAML::convert<int>::decode(n[i], x) || (x != 0 && x != 1)) {
        Fail(item.c_str(), "is not 0 or 1");
      }
      v.push_back(static_cast<int8_t>(x));
    }
  }
  void Triple(const char* key, double* v) {
    std::vector<double> values;
    Numbers(key, values);
    if (values.size() != 3) Fail(key, "has " + std::to_string(values.size()) + " values, not 3");
    for (int i = 0; i < 3; ++i) v[i] = values[i];
  }
  template <class T, class Visit>
  void Table(const char* key, std::vector<T>& rows, Visit visit) {
    const YAML::Node n = Sequence(key);
    rows.assign(n.size(), T());
    for (size_t i = 0; i < n.size(); ++i) {
      const std::string item = Name(key) + "[" + std::to_string(i) + "]";
      if (!n[i].IsMap()) throw SpecDocumentError("spec document: " + item + ": is not a map");
      Reader row(n[i], item + ".", budget_);
      visit(row, rows[i]);
    }
  }

 private:
  std::string Name(const char* key) const { return path_ + key; }
  [[noreturn]] void Fail(const char* key, const std::string& what) const {
    throw SpecDocumentError("spec document: " + Name(key) + ": " + what);
  }
  void Spend(size_t values, const char* key) {
    if (values > static_cast<size_t>(*budget_)) {
      Fail(key, "the document holds more than " + std::to_string(kMaxSpecValues) + " values");
    }
    *budget_ -= static_cast<int>(values);
  }
  YAML::Node Get(const char* key) {
    const YAML::Node& map = map_;  // const: a lookup never adds the key
    const YAML::Node n = map[key];
    if (!n.IsDefined() || n.IsNull()) Fail(key, "missing");
    Spend(1, key);
    return n;
  }
  YAML::Node Scalar(const char* key, const YAML::Node& n, const char* kind) const {
    if (!n.IsScalar()) Fail(key, std::string("is not ") + kind);
    return n;
  }
  YAML::Node Sequence(const char* key) {
    const YAML::Node n = Get(key);
    if (!n.IsSequence()) Fail(key, "is not a list");
    Spend(n.size(), key);
    return n;
  }
  double ToNumber(const char* key, const YAML::Node& n, size_t index = SIZE_MAX) const {
    const std::string item =
        index == SIZE_MAX ? std::string(key) : std::string(key) + "[" + std::to_string(index) + "]";
    double x = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, x)) {
      Fail(item.c_str(), "is not a number" + (n.IsScalar() ? ": '" + n.Scalar() + "'" : ""));
    }
    return x;
  }

  YAML::Node map_;
  std::string path_;
  int* budget_;
};

// one declared observation field or reset option, as a table row
template <class V>
void VisitField(V& v, sim::FieldDecl& f) {
  v.Text("name", f.name);
  v.Text("unit", f.unit);
  v.Numbers("low", f.low);
  v.Numbers("high", f.high);
}
template <class V>
void VisitOption(V& v, sim::OptionDecl& o) {
  v.Text("name", o.name);
  v.Text("unit", o.unit);
  v.Number("low", o.low);
  v.Number("high", o.high);
}
template <class V>
void VisitMode(V& v, ModeSpec& m) {
  v.Id("id", m.id);
  v.Text("name", m.name);
  v.Text("unit", m.unit);
  v.Numbers("low", m.low);
  v.Numbers("high", m.high);
}

// THE list of the document's entries: the writer and the reader both walk it, so an entry is
// named once. What each means is said at EnvSpec (backend.h).
template <class V>
void VisitEnvSpec(V& v, EnvSpec& s) {
  v.Text("model_name", s.model_name);
  v.Text("task", s.task);
  v.Number("physics_timestep", s.physics_timestep);
  v.Number("control_timestep", s.control_timestep);
  v.Int("max_episode_steps", s.max_episode_steps);
  v.Texts("joint_names", s.joint_names);
  v.Flags("position_limited", s.position_limited);
  v.Numbers("position_lower", s.position_lower);
  v.Numbers("position_upper", s.position_upper);
  v.Numbers("velocity_limit", s.velocity_limit);
  v.Numbers("effort_limit", s.effort_limit);
  v.Table("modes", s.modes, [](auto& row, ModeSpec& m) { VisitMode(row, m); });
  v.Number("ee_step", s.ee_step);
  v.Number("ee_rot_step", s.ee_rot_step);
  v.Triple("workspace_low", s.workspace_low);
  v.Triple("workspace_high", s.workspace_high);
  // the observation's fields in order: each one's offset is the sizes before it
  std::vector<sim::FieldDecl> fields;
  if (!V::kReads) {
    for (const sim::ObservationField& f : s.observation.fields) {
      fields.push_back({f.name, f.unit, f.low, f.high});
    }
  }
  v.Table("observation", fields, [](auto& row, sim::FieldDecl& f) { VisitField(row, f); });
  if (V::kReads) {
    s.observation = sim::ObservationSpec();
    for (sim::FieldDecl& f : fields) s.observation.Append(std::move(f));
    s.obs_dim = s.observation.size;
    s.action_dim = static_cast<int>(s.joint_names.size());
  }
  v.Table("reset_options", s.reset_options,
          [](auto& row, sim::OptionDecl& o) { VisitOption(row, o); });
  v.Int("image_width", s.image_width);
  v.Int("image_height", s.image_height);
  v.Text("camera", s.camera);
  v.Text("goal_achieved_field", s.goal_achieved_field);
  v.Text("goal_desired_field", s.goal_desired_field);
  v.Text("goal_reward", s.goal_reward);
  v.Number("goal_threshold", s.goal_threshold);
  v.Flag("goal_terminates", s.goal_terminates);
}

// (node) => its entries as "path: value" lines in document order, for DescribeSpecDifferences
void Flatten(const YAML::Node& n, const std::string& path,
             std::vector<std::pair<std::string, std::string>>* out) {
  if (n.IsMap()) {
    for (const auto& kv : n) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      Flatten(kv.second, path.empty() ? key : path + "." + key, out);
    }
  } else if (n.IsSequence()) {
    out->push_back({path, std::to_string(n.size()) + " entries"});
    for (size_t i = 0; i < n.size(); ++i) Flatten(n[i], path + "[" + std::to_string(i) + "]", out);
  } else {
    out->push_back({path, n.IsScalar() ? n.Scalar() : "null"});
  }
}

}  // namespace

std::string EncodeSpecDocument(const EnvSpec& spec) {
  Writer w;
  VisitEnvSpec(w, const_cast<EnvSpec&>(spec));  // the writer only reads
  return w.text();
}

EnvSpec DecodeSpecDocument(const std::string& text) {
  if (text.size() > static_cast<size_t>(kMaxMessageBytes)) {
    throw SpecDocumentError("spec document: " + std::to_string(text.size()) +
                            " bytes, more than a message holds");
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw SpecDocumentError("spec document: not YAML: " + e.msg + " (line " +
                            std::to_string(e.mark.line + 1) + ")");
  }
  if (!root.IsMap()) throw SpecDocumentError("spec document: not a map of entries");
  EnvSpec spec;
  int budget = kMaxSpecValues;
  try {
    Reader r(root, "", &budget);
    VisitEnvSpec(r, spec);
  } catch (const YAML::Exception& e) {
    throw SpecDocumentError("spec document: " + e.msg);
  }
  const std::string problem = CheckEnvSpec(spec);
  if (!problem.empty()) throw SpecDocumentError("spec document: " + problem);
  return spec;
}

std::string CheckEnvSpec(const EnvSpec& s) {
  const size_t joints = s.joint_names.size();
  auto joint_list = [&](size_t got, const char* what) -> std::string {
    if (got == joints) return "";
    return std::string(what) + " has " + std::to_string(got) + " entries, joint_names " +
           std::to_string(joints);
  };
  for (const std::string& p : {joint_list(s.position_limited.size(), "position_limited"),
                               joint_list(s.position_lower.size(), "position_lower"),
                               joint_list(s.position_upper.size(), "position_upper"),
                               joint_list(s.velocity_limit.size(), "velocity_limit"),
                               joint_list(s.effort_limit.size(), "effort_limit")}) {
    if (!p.empty()) return p;
  }
  if (!(std::isfinite(s.physics_timestep) && s.physics_timestep > 0 &&
        std::isfinite(s.control_timestep) && s.control_timestep >= s.physics_timestep)) {
    return "timesteps " + FormatNumber(s.physics_timestep) + " / " +
           FormatNumber(s.control_timestep) + " (finite, > 0, control >= physics)";
  }
  if (s.max_episode_steps < 0) return "max_episode_steps " + std::to_string(s.max_episode_steps);
  if (s.modes.empty()) return "no action mode";
  for (const ModeSpec& m : s.modes) {
    if (m.size() < 1 || m.size() > kMaxMessageBytes / 8 || m.high.size() != m.low.size()) {
      return "mode '" + m.name + "' has " + std::to_string(m.low.size()) + " lower and " +
             std::to_string(m.high.size()) + " upper bounds";
    }
    for (size_t k = 0; k < m.low.size(); ++k) {
      if (!(std::isfinite(m.low[k]) && std::isfinite(m.high[k]) && m.low[k] <= m.high[k])) {
        return "mode '" + m.name + "' bound " + std::to_string(k) + " not finite or not ordered";
      }
    }
    for (const ModeSpec& other : s.modes) {
      if (&other != &m && (other.id == m.id || other.name == m.name)) {
        return "mode '" + m.name + "' listed twice";
      }
    }
  }
  if (s.observation.size < 1) return "an observation of no values";
  for (const sim::ObservationField& f : s.observation.fields) {
    if (f.low.size() != f.high.size()) {
      return "observation field '" + f.name + "' has " + std::to_string(f.low.size()) +
             " lower and " + std::to_string(f.high.size()) + " upper bounds";
    }
    for (size_t k = 0; k < f.low.size(); ++k) {
      if (std::isnan(f.low[k]) || std::isnan(f.high[k]) || f.low[k] > f.high[k]) {
        return "observation field '" + f.name + "' bound " + std::to_string(k) + " not ordered";
      }
    }
    if (s.observation.Find(f.name) != &f) return "observation field '" + f.name + "' twice";
  }
  if (s.obs_dim != s.observation.size) return "obs_dim is not the fields' sizes";
  for (const sim::OptionDecl& o : s.reset_options) {
    if (!(std::isfinite(o.low) && std::isfinite(o.high) && o.low <= o.high)) {
      return "reset option '" + o.name + "' range not finite or not ordered";
    }
    if (s.FindResetOption(o.name) != &o) return "reset option '" + o.name + "' twice";
  }
  // a goal names two observation fields of one size, and a known reward kind
  if (s.goal_reward != "task" && s.goal_reward != "sparse" && s.goal_reward != "dense") {
    return "goal reward '" + s.goal_reward + "' is not task, sparse or dense";
  }
  if (!s.goal_achieved_field.empty() || !s.goal_desired_field.empty()) {
    const sim::ObservationField* a = s.observation.Find(s.goal_achieved_field);
    const sim::ObservationField* d = s.observation.Find(s.goal_desired_field);
    if (!a || !d || a->size != d->size || a->size < 1) {
      return "goal fields '" + s.goal_achieved_field + "' and '" + s.goal_desired_field +
             "' are not two observation fields of one size";
    }
  } else if (s.goal_reward != "task") {
    return "a " + s.goal_reward + " goal reward without goal fields";
  }
  if (!(std::isfinite(s.goal_threshold) && s.goal_threshold >= 0)) {
    return "goal threshold not finite and >= 0";
  }
  if (s.image_width < 0 || s.image_height < 0) return "negative image size";
  for (int i = 0; i < 3; ++i) {
    if (!(std::isfinite(s.workspace_low[i]) && std::isfinite(s.workspace_high[i]) &&
          s.workspace_low[i] <= s.workspace_high[i])) {
      return "workspace box not finite or not ordered";
    }
  }
  return "";
}

ServedSpec ReadSpecReply(const armenv_msgs::spec_reply_t& r) {
  ServedSpec s;
  static_cast<EnvSpec&>(s) = DecodeSpecDocument(r.spec);
  s.num_envs = r.num_envs;
  s.utime = r.utime;
  s.protocol_version = r.protocol_version;
  s.server_name = r.server_name;
  s.spec_hash = r.spec_hash;
  s.incarnation_id = r.incarnation_id;
  s.max_envs_per_request = r.max_envs_per_request;
  s.document = r.spec;
  return s;
}

std::string DescribeSpecDifferences(const std::string& a, const std::string& b, int max_entries) {
  if (a == b) return "";
  std::vector<std::pair<std::string, std::string>> fa, fb;
  try {
    Flatten(YAML::Load(a), "", &fa);
    Flatten(YAML::Load(b), "", &fb);
  } catch (const YAML::Exception&) {
    return "the documents differ (one is not YAML)";
  }
  std::map<std::string, std::string> in_b(fb.begin(), fb.end());
  std::map<std::string, std::string> in_a(fa.begin(), fa.end());
  std::string out;
  int named = 0;
  std::vector<std::string> resized;  // lists of other lengths: their elements are not named
  auto inside_resized = [&](const std::string& path) {
    for (const std::string& list : resized) {
      if (path.compare(0, list.size() + 1, list + "[") == 0) return true;
    }
    return false;
  };
  auto name = [&](const std::string& what) {
    out += (out.empty() ? "" : "; ") + what;
    ++named;
  };
  for (const auto& [path, value] : fa) {
    if (named >= max_entries) break;
    if (inside_resized(path)) continue;
    const auto it = in_b.find(path);
    if (it == in_b.end()) {
      name(path + ": only in the first");
    } else if (it->second != value) {
      name(path + ": " + value + " vs " + it->second);
      if (value.find(" entries") != std::string::npos) resized.push_back(path);
    }
  }
  for (const auto& [path, value] : fb) {
    if (named >= max_entries) break;
    if (!inside_resized(path) && in_a.count(path) == 0) name(path + ": only in the second");
  }
  return out.empty() ? "the documents differ in their text only" : out;
}

}  // namespace armenv::net
