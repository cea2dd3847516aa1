#include "mjcf/model/spec_draw.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "base/io/input_file.h"
#include "base/io/yaml_input.h"

namespace armenv::model {
namespace {

struct TargetKey {
  SpecDrawTarget target;
  const char* key;
  const char* elements;  // "joints" or "links"
};
constexpr TargetKey kKeys[] = {
    {SpecDrawTarget::kDhA, "dh_a", "joints"},
    {SpecDrawTarget::kDhD, "dh_d", "joints"},
    {SpecDrawTarget::kShapeSize, "shape_size", "links"},
    {SpecDrawTarget::kDensity, "density", "links"},
};

const TargetKey& Key(SpecDrawTarget t) {
  for (const auto& k : kKeys) {
    if (k.target == t) return k;
  }
  return kKeys[0];
}

bool HasSize(const ShapeSpec& s) { return s.kind != ShapeKind::kInertial; }

}  // namespace

SpecDraws ParseSpecDraws(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = LoadYaml(text, source);
  } catch (const YamlError& e) {
    throw std::invalid_argument(e.what());
  }
  SpecDraws out;
  out.source = source;
  if (!root || root.IsNull()) return out;
  if (!root.IsMap())
    YamlFail(source, root, "expected a map of draws (dh_a, dh_d, shape_size, density)");
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = it->first.Scalar();
    const TargetKey* tk = nullptr;
    for (const auto& k : kKeys) {
      if (key == k.key) tk = &k;
    }
    if (!tk)
      YamlFail(source, it->first,
               "unknown key '" + key + "' (known: dh_a, dh_d, shape_size, density)");
    SpecDrawEntry e;
    e.target = tk->target;
    e.line = it->first.Mark().line + 1;
    const DrawEntryBody body = ReadDrawEntry(source, it->second, key, tk->elements, {}, key);
    e.op = body.op;
    e.dist = body.dist;
    e.names = body.names;
    e.shared = body.shared;
    out.entries.push_back(e);
  }
  std::stable_sort(
      out.entries.begin(), out.entries.end(),
      [](const SpecDrawEntry& x, const SpecDrawEntry& y) { return x.target < y.target; });
  return out;
}

SpecDraws LoadSpecDrawsFile(const std::string& path) {
  std::string text;
  if (std::string e = ReadInputFile(path, &text, kMaxConfigFileBytes); !e.empty()) {
    throw std::invalid_argument(path + ": cannot read the draws file: " + e);
  }
  return ParseSpecDraws(text, path);
}

RobotSpec DrawSpec(const RobotSpec& spec, const SpecDraws& draws, uint64_t seed,
                   std::vector<DrawnValue>* drawn) {
  RobotSpec out = spec;
  std::mt19937_64 rng(seed);
  for (const SpecDrawEntry& e : draws.entries) {
    const TargetKey& tk = Key(e.target);
    const std::string where =
        draws.source + ":" + std::to_string(e.line) + ": " + std::string(tk.key);
    // the selected elements, in spec order
    std::vector<int> ids;
    const bool joints = e.target == SpecDrawTarget::kDhA || e.target == SpecDrawTarget::kDhD;
    const int count =
        joints ? static_cast<int>(out.joints.size()) : static_cast<int>(out.links.size());
    for (const std::string& n : e.names) {
      int found = -1;
      for (int i = 0; i < count; ++i) {
        if ((joints ? out.joints[i].name : out.links[i].name) == n) found = i;
      }
      if (found < 0) {
        throw std::invalid_argument(where + ": unknown " + (joints ? "joint" : "link") + " '" + n +
                                    "'");
      }
    }
    for (int i = 0; i < count; ++i) {
      const std::string& name = joints ? out.joints[i].name : out.links[i].name;
      const bool selected =
          e.names.empty() || std::find(e.names.begin(), e.names.end(), name) != e.names.end();
      if (!selected) continue;
      if (!joints) {
        bool any = false;
        for (const auto& s : out.links[i].shapes) any |= HasSize(s);
        if (!any) continue;
      }
      ids.push_back(i);
    }
    const double shared = e.shared ? Draw(e.dist, &rng) : 0;
    auto next = [&]() { return e.shared ? shared : Draw(e.dist, &rng); };
    auto positive = [&](double v, double nominal, const std::string& what) {
      if (!(v > 0) && !(nominal == 0 && v == 0)) {
        throw std::invalid_argument(where + ": " + what + " drawn as " + std::to_string(v) +
                                    ", must be > 0");
      }
      return v;
    };
    for (int i : ids) {
      const double x = next();
      if (joints) {
        DhParams& dh = out.joints[i].dh;
        const std::string what = "joints[" + std::to_string(i) + "].dh." +
                                 (e.target == SpecDrawTarget::kDhA ? "a" : "d");
        double& v = e.target == SpecDrawTarget::kDhA ? dh.a : dh.d;
        const double nominal = v;
        v = ApplyDraw(e.op, nominal, x);
        // a length may be negative in DH (a direction); only a nominal zero stays zero-able
        if (!std::isfinite(v)) throw std::invalid_argument(where + ": " + what + " not finite");
        (void)nominal;
        if (drawn) drawn->emplace_back(what, v);
        continue;
      }
      LinkSpec& link = out.links[i];
      for (size_t s = 0; s < link.shapes.size(); ++s) {
        ShapeSpec& shape = link.shapes[s];
        if (!HasSize(shape)) continue;
        const std::string what =
            "links[" + std::to_string(i) + "].shapes[" + std::to_string(s) + "]";
        if (e.target == SpecDrawTarget::kShapeSize) {
          const double k = positive(ApplyDraw(e.op, 1.0, x), 1.0, what + ".size_scale");
          shape.radius *= k;
          shape.height *= k;
          shape.size *= k;
          // a shape given by mass keeps its mass; one given by density keeps its density
          if (drawn) drawn->emplace_back(what + ".size_scale", k);
        } else if (shape.density) {
          shape.density =
              positive(ApplyDraw(e.op, *shape.density, x), *shape.density, what + ".density");
          if (drawn) drawn->emplace_back(what + ".density", *shape.density);
        } else if (shape.mass) {
          shape.mass = positive(ApplyDraw(e.op, *shape.mass, x), *shape.mass, what + ".mass");
          if (drawn) drawn->emplace_back(what + ".mass", *shape.mass);
        }
      }
    }
  }
  return out;
}

}  // namespace armenv::model
