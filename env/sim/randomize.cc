#include "env/sim/randomize.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "base/io/yaml_input.h"
#include "env/sim/arm_physics.h"
#include "env/sim/controller.h"
#include "env/sim/random.h"

namespace armenv::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct TargetInfo {
  RandTarget target;
  const char* key;
  const char* unit;
  enum Elements { kBodies, kJoints, kOne, kField, kObjects } elements;
  bool scale, offset, value;  // the operations allowed
  bool non_negative;          // results clamped at 0
};

constexpr TargetInfo kTargets[] = {
    {RandTarget::kMass, "mass", "kg", TargetInfo::kBodies, true, true, true, true},
    {RandTarget::kCom, "com", "m", TargetInfo::kBodies, false, true, false, false},
    {RandTarget::kDamping, "damping", "N·m·s/rad|N·s/m", TargetInfo::kJoints, true, true, true,
     true},
    {RandTarget::kFrictionloss, "frictionloss", "N·m|N", TargetInfo::kJoints, true, true, true,
     true},
    {RandTarget::kArmature, "armature", "kg·m²|kg", TargetInfo::kJoints, true, true, true, true},
    {RandTarget::kPidP, "pid_p", "N·m/rad|N/m", TargetInfo::kJoints, true, true, true, true},
    {RandTarget::kPidI, "pid_i", "N·m/(rad·s)|N/(m·s)", TargetInfo::kJoints, true, true, true,
     true},
    {RandTarget::kPidD, "pid_d", "N·m·s/rad|N·s/m", TargetInfo::kJoints, true, true, true, true},
    {RandTarget::kEffortLimit, "effort_limit", "N·m|N", TargetInfo::kJoints, true, true, true,
     true},
    {RandTarget::kGravity, "gravity", "m/s²", TargetInfo::kOne, true, true, true, false},
    {RandTarget::kActuatorLag, "actuator_lag", "s", TargetInfo::kJoints, true, true, true, true},
    {RandTarget::kNoLoadSpeed, "no_load_speed", "rad/s|m/s", TargetInfo::kJoints, true, true, true,
     true},
    {RandTarget::kTargetRegion, "target_region", "1", TargetInfo::kOne, true, false, true, true},
    {RandTarget::kActionNoise, "action_noise", "1", TargetInfo::kJoints, false, false, true, true},
    {RandTarget::kObservationNoise, "observation_noise", "field", TargetInfo::kField, false, false,
     true, true},
    {RandTarget::kObjectSize, "object_size", "m", TargetInfo::kObjects, true, true, true, true},
    {RandTarget::kObjectFriction, "object_friction", "1", TargetInfo::kObjects, true, true, true,
     true},
};

// (elements) => the key of its name list in an entry
const char* NamesKey(TargetInfo::Elements elements) {
  switch (elements) {
    case TargetInfo::kBodies:
      return "bodies";
    case TargetInfo::kJoints:
      return "joints";
    case TargetInfo::kObjects:
      return "objects";
    default:
      break;
  }
  return "";
}

const TargetInfo& Info(RandTarget t) {
  for (const auto& i : kTargets) {
    if (i.target == t) return i;
  }
  return kTargets[0];
}

bool ParseTarget(const std::string& key, RandTarget* t) {
  for (const auto& i : kTargets) {
    if (key == i.key) {
      *t = i.target;
      return true;
    }
  }
  return false;
}

}  // namespace

const char* RandTargetName(RandTarget target) { return Info(target).key; }

void ReadRandomizeYaml(const std::string& source, const YAML::Node& node, RandomizeConfig* out) {
  out->source = source;
  out->entries.clear();
  if (!node.IsMap()) model::YamlFail(source, node, "randomize must be a map");
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    const std::string where = "randomize." + key;
    RandTarget target;
    if (!ParseTarget(key, &target)) {
      std::string known;
      for (const auto& i : kTargets) known += std::string(known.empty() ? "" : ", ") + i.key;
      model::YamlFail(source, it->first, "unknown key '" + where + "' (known: " + known + ")");
    }
    const TargetInfo& info = Info(target);
    const YAML::Node v = it->second;
    if (!v.IsMap()) model::YamlFail(source, v, where + " must be a map");
    if (target == RandTarget::kObservationNoise) {
      // one distribution of the noise's standard deviation per observation field
      for (auto f = v.begin(); f != v.end(); ++f) {
        RandEntry e;
        e.target = target;
        e.op = RandOp::kValue;
        e.field = f->first.Scalar();
        e.dist = ReadDistribution(source, f->second, where + "." + e.field);
        e.line = f->first.Mark().line + 1;
        for (const auto& other : out->entries) {
          if (other.target == target && other.field == e.field) {
            model::YamlFail(source, f->first, where + ": field '" + e.field + "' given twice");
          }
        }
        out->entries.push_back(e);
      }
      continue;
    }
    RandEntry e;
    e.target = target;
    e.line = it->first.Mark().line + 1;
    const std::string names_key = NamesKey(info.elements);
    const model::DrawEntryBody body = model::ReadDrawEntry(
        source, v, where, names_key, {info.scale, info.offset, info.value}, key);
    e.op = body.op;
    e.dist = body.dist;
    e.names = body.names;
    e.shared = body.shared;
    out->entries.push_back(e);
  }
  // the draw order: by target (stable: observation noise fields in the file's order)
  std::stable_sort(out->entries.begin(), out->entries.end(),
                   [](const RandEntry& x, const RandEntry& y) { return x.target < y.target; });
}

RandomizeConfig LoadRandomizeFile(const std::string& path) {
  std::string text;
  if (std::string e = ReadInputFile(path, &text, kMaxConfigFileBytes); !e.empty()) {
    throw std::invalid_argument(path + ": cannot read the randomisation file: " + e);
  }
  YAML::Node root;
  try {
    root = LoadYaml(text, path);
  } catch (const YamlError& e) {
    throw std::invalid_argument(e.what());
  }
  RandomizeConfig c;
  c.source = path;
  if (!root || root.IsNull()) return c;
  const YAML::Node& top = root;
  if (top.IsMap() && top.size() == 1 && top["randomize"]) {
    ReadRandomizeYaml(path, top["randomize"], &c);
  } else {
    ReadRandomizeYaml(path, root, &c);
  }
  return c;
}

std::string WriteRandomizeYaml(const RandomizeConfig& c) {
  if (c.empty()) return "";
  std::string out = "randomize:\n";
  bool noise_open = false;
  for (const RandEntry& e : c.entries) {
    if (e.target == RandTarget::kObservationNoise) {
      if (!noise_open) out += "  observation_noise:\n";
      noise_open = true;
      out += "    \"" + e.field + "\": " + WriteDistribution(e.dist) + "\n";
      continue;
    }
    out += std::string("  ") + RandTargetName(e.target) + ": {" + model::DrawOpName(e.op) + ": " +
           WriteDistribution(e.dist);
    if (!e.names.empty()) {
      out += std::string(", ") + NamesKey(Info(e.target).elements) + ": [";
      for (size_t k = 0; k < e.names.size(); ++k) {
        out += (k ? ", \"" : "\"") + e.names[k] + "\"";
      }
      out += "]";
    }
    if (e.shared) out += ", shared: true";
    out += "}\n";
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// the plan

namespace {

std::string EntryWhere(const RandomizeConfig& c, const RandEntry& e) {
  std::string key = std::string("randomize.") + RandTargetName(e.target);
  if (!e.field.empty()) key += "." + e.field;
  return c.source + ":" + std::to_string(e.line) + ": " + key;
}

// (nominal bounds lo..hi of the quantity, op, distribution, non-negative) => the drawn values'
// bounds
void DrawnBounds(RandOp op, double nominal, const Distribution& d, bool non_negative, double* lo,
                 double* hi) {
  const double a = DistributionLow(d), b = DistributionHigh(d);
  double x = model::ApplyDraw(op, nominal, a), y = model::ApplyDraw(op, nominal, b);
  if (op == RandOp::kScale && nominal == 0) x = y = 0;
  if (std::isnan(x)) x = -kInf;
  if (std::isnan(y)) y = kInf;
  *lo = std::min(x, y);
  *hi = std::max(x, y);
  if (non_negative) {
    *lo = std::max(*lo, 0.0);
    *hi = std::max(*hi, 0.0);
  }
}

// (model, an object's geom) => its first size value as the scene gives it, m: a box's x edge
// (twice MuJoCo's half size), a cylinder's or sphere's radius
double ObjectSizeOf(const mjModel* m, int geom) {
  const double s = m->geom_size[3 * geom];
  return m->geom_type[geom] == mjGEOM_BOX ? 2 * s : s;
}

}  // namespace

RandomizePlan::RandomizePlan(const RandomizeConfig& config, const ArmPhysics& physics,
                             bool has_gains, const ObservationSpec& spec) {
  const mjModel* m = physics.mj();
  const auto& joints = physics.joints;
  const int nu = static_cast<int>(joints.size());
  for (const RandEntry& e : config.entries) {
    const TargetInfo& info = Info(e.target);
    const std::string where = EntryWhere(config, e);
    Item item;
    item.entry = e;
    FieldDecl field;
    field.name = std::string("dr_") + info.key;
    field.unit = info.unit;
    switch (info.elements) {
      case TargetInfo::kBodies: {
        if (e.names.empty()) {
          for (int b = 1; b < m->nbody; ++b) {
            if (m->body_mass[b] > 0) item.ids.push_back(b);
          }
        } else {
          for (const std::string& n : e.names) {
            const int b = mj_name2id(m, mjOBJ_BODY, n.c_str());
            if (b <= 0) throw std::invalid_argument(where + ": unknown body '" + n + "'");
            if (!(m->body_mass[b] > 0)) {
              throw std::invalid_argument(where + ": body '" + n + "' has no mass");
            }
            item.ids.push_back(b);
          }
        }
        break;
      }
      case TargetInfo::kJoints: {
        if (e.names.empty()) {
          for (int k = 0; k < nu; ++k) item.ids.push_back(k);
        } else {
          for (const std::string& n : e.names) {
            int found = -1;
            for (int k = 0; k < nu; ++k) {
              if (joints[k].name == n) found = k;
            }
            if (found < 0)
              throw std::invalid_argument(where + ": unknown actuated joint '" + n + "'");
            item.ids.push_back(found);
          }
        }
        break;
      }
      case TargetInfo::kObjects: {
        const auto& objects = physics.objects;
        if (objects.empty()) throw std::invalid_argument(where + ": the scene has no objects");
        if (e.names.empty()) {
          for (size_t k = 0; k < objects.size(); ++k) item.ids.push_back(static_cast<int>(k));
        } else {
          for (const std::string& n : e.names) {
            int found = -1;
            for (size_t k = 0; k < objects.size(); ++k) {
              if (objects[k].name == n) found = static_cast<int>(k);
            }
            if (found < 0)
              throw std::invalid_argument(where + ": unknown scene object '" + n + "'");
            item.ids.push_back(found);
          }
        }
        break;
      }
      case TargetInfo::kOne:
        break;
      case TargetInfo::kField: {
        const ObservationField* f = nullptr;
        for (const auto& of : spec.fields) {
          if (of.name == e.field) f = &of;
        }
        if (!f)
          throw std::invalid_argument(where + ": unknown observation field '" + e.field + "'");
        item.obs_offset = f->offset;
        item.obs_size = f->size;
        field.name = "dr_observation_noise_" + e.field;
        field.unit = f->unit;
        break;
      }
    }
    // the drawn field's values and bounds
    auto add = [&field](double lo, double hi) {
      field.low.push_back(lo);
      field.high.push_back(hi);
    };
    double lo = 0, hi = 0;
    switch (e.target) {
      case RandTarget::kMass:
        for (int b : item.ids) {
          DrawnBounds(e.op, m->body_mass[b], e.dist, true, &lo, &hi);
          add(lo, hi);
        }
        changes_model_ = true;
        break;
      case RandTarget::kCom:
        for (int b : item.ids) {
          for (int a = 0; a < 3; ++a) {
            DrawnBounds(e.op, m->body_ipos[3 * b + a], e.dist, false, &lo, &hi);
            add(lo, hi);
          }
        }
        changes_model_ = true;
        break;
      case RandTarget::kDamping:
      case RandTarget::kFrictionloss:
      case RandTarget::kArmature: {
        const mjtNum* nominal = e.target == RandTarget::kDamping        ? m->dof_damping
                                : e.target == RandTarget::kFrictionloss ? m->dof_frictionloss
                                                                        : m->dof_armature;
        for (int k : item.ids) {
          DrawnBounds(e.op, nominal[joints[k].dof_adr], e.dist, true, &lo, &hi);
          add(lo, hi);
        }
        changes_model_ = true;
        break;
      }
      case RandTarget::kPidP:
      case RandTarget::kPidI:
      case RandTarget::kPidD:
        if (!has_gains) throw std::invalid_argument(where + ": the model has no PID gains");
        for (size_t k = 0; k < item.ids.size(); ++k) add(-kInf, kInf);  // gains known per env
        break;
      case RandTarget::kEffortLimit:
        for (int k : item.ids) {
          const ActuatedJoint& j = joints[k];
          if (!std::isfinite(j.effort_low) || !std::isfinite(j.effort_high)) {
            throw std::invalid_argument(where + ": joint '" + j.name +
                                        "' has no finite effort limit to randomise");
          }
          DrawnBounds(e.op, j.effort_high, e.dist, true, &lo, &hi);
          add(lo, hi);
        }
        changes_model_ = true;  // MuJoCo's ctrlrange follows the drawn limit
        break;
      case RandTarget::kGravity:
        for (int a = 0; a < 3; ++a) {
          DrawnBounds(e.op, m->opt.gravity[a], e.dist, false, &lo, &hi);
          add(lo, hi);
        }
        changes_model_ = true;
        break;
      case RandTarget::kActuatorLag:
      case RandTarget::kNoLoadSpeed:
        for (size_t k = 0; k < item.ids.size(); ++k) add(0, kInf);
        if (e.target == RandTarget::kNoLoadSpeed) {
          for (int k : item.ids) {
            if (!std::isfinite(joints[k].effort_low) || !std::isfinite(joints[k].effort_high)) {
              throw std::invalid_argument(where + ": joint '" + joints[k].name +
                                          "': a torque-speed limit needs finite effort limits");
            }
          }
        }
        break;
      case RandTarget::kTargetRegion:
        // the raw bounds: a negative region is refused like one above 1, never clamped to 0
        DrawnBounds(e.op, 1.0, e.dist, false, &lo, &hi);
        if (lo < 0 || hi > 1) {
          throw std::invalid_argument(where + ": the region is a fraction in [0, 1], drawn in [" +
                                      FormatDouble(lo) + ", " + FormatDouble(hi) + "]");
        }
        add(lo, hi);
        break;
      case RandTarget::kActionNoise:
        for (size_t k = 0; k < item.ids.size(); ++k) {
          DrawnBounds(e.op, 0, e.dist, true, &lo, &hi);
          add(lo, hi);
        }
        break;
      case RandTarget::kObjectSize:
      case RandTarget::kObjectFriction:
        for (int k : item.ids) {
          const int g = physics.objects[k].geom_id;
          const double nominal =
              e.target == RandTarget::kObjectSize ? ObjectSizeOf(m, g) : m->geom_friction[3 * g];
          DrawnBounds(e.op, nominal, e.dist, true, &lo, &hi);
          add(lo, hi);
        }
        changes_model_ = true;
        break;
      case RandTarget::kObservationNoise:
        if (e.field.rfind("dr_", 0) == 0) {
          throw std::invalid_argument(where + ": the drawn values themselves carry no noise");
        }
        DrawnBounds(e.op, 0, e.dist, true, &lo, &hi);
        add(lo, hi);
        break;
    }
    item.size = static_cast<int>(field.low.size());
    drawn_size_ += item.size;
    fields_.push_back(std::move(field));
    items_.push_back(std::move(item));
  }
}

// ---------------------------------------------------------------------------------------------
// one env's state

Randomizer::Randomizer(const RandomizePlan* plan, const ArmPhysics& physics, int observation_size)
    : plan_(plan) {
  const int nu = physics.nu();
  drawn_.assign(plan->drawn_size(), 0.0);
  obs_sigma_.assign(observation_size, 0.0);
  action_sigma_.assign(nu, 0.0);
  effort_low_.assign(nu, 0.0);
  effort_high_.assign(nu, 0.0);
  if (plan->changes_model()) {
    model_.reset(mj_copyModel(nullptr, physics.mj()));
    if (!model_) throw std::runtime_error("randomize: cannot copy the model");
  }
  scratch_ = MakeData(model(physics));
  object_scale_.assign(physics.objects.size(), 1.0);
  for (const auto& item : plan->items()) {
    draws_object_sizes_ |= item.entry.target == RandTarget::kObjectSize;
    has_obs_noise_ |= item.entry.target == RandTarget::kObservationNoise;
    has_action_noise_ |= item.entry.target == RandTarget::kActionNoise;
  }
}

ControllerParams Randomizer::Prepare(const ArmPhysics& physics, ControllerParams params) {
  const size_t nu = physics.joints.size();
  for (const auto& item : plan_->items()) {
    if (item.entry.target == RandTarget::kActuatorLag && params.actuator_lag.empty()) {
      params.actuator_lag.assign(nu, 0.0);
    }
    if (item.entry.target == RandTarget::kNoLoadSpeed && params.no_load_speed.empty()) {
      params.no_load_speed.assign(nu, 0.0);
    }
  }
  nominal_ = params;
  return params;
}

const mjModel* Randomizer::model(const ArmPhysics& physics) const {
  return model_ ? model_.get() : physics.mj();
}

void Randomizer::Draw(const ArmPhysics& physics, Controller* controller, std::mt19937_64* rng) {
  const mjModel* m0 = physics.mj();
  mjModel* m = model_.get();
  const auto& joints = physics.joints;
  ControllerParams& params = controller->mutable_params();
  bool body_changed = false, actuators_changed = false;
  std::fill(obs_sigma_.begin(), obs_sigma_.end(), 0.0);
  std::fill(action_sigma_.begin(), action_sigma_.end(), 0.0);
  target_region_ = 1;
  for (int k = 0; k < physics.nu(); ++k) {
    effort_low_[k] = joints[k].effort_low;
    effort_high_[k] = joints[k].effort_high;
  }
  // the objects whose size is drawn start from their nominal mass (a mass entry, drawn first,
  // or the size draw scales it)
  for (const RandomizePlan::Item& item : plan_->items()) {
    if (item.entry.target != RandTarget::kObjectSize) continue;
    for (int k : item.ids) {
      const int b = physics.objects[k].body_id;
      m->body_mass[b] = m0->body_mass[b];
      for (int a = 0; a < 3; ++a) m->body_inertia[3 * b + a] = m0->body_inertia[3 * b + a];
    }
  }
  double* out = drawn_.data();
  for (const RandomizePlan::Item& item : plan_->items()) {
    const RandEntry& e = item.entry;
    const bool non_negative = Info(e.target).non_negative;
    double shared_draw[3] = {0, 0, 0};
    if (e.shared) {
      for (double& s : shared_draw) s = model::Draw(e.dist, rng);
    }
    // (axis) => this element's draw: the shared one or a new one
    auto next = [&](int axis) { return e.shared ? shared_draw[axis] : model::Draw(e.dist, rng); };
    auto result = [&](double nominal, double draw) {
      const double v = model::ApplyDraw(e.op, nominal, draw);
      return non_negative ? std::max(v, 0.0) : v;
    };
    switch (e.target) {
      case RandTarget::kMass:
        for (int b : item.ids) {
          // a density scale: mass and the inertia about the CoM together
          const double mass = result(m0->body_mass[b], next(0));
          const double ratio = mass / m0->body_mass[b];
          m->body_mass[b] = mass;
          for (int a = 0; a < 3; ++a)
            m->body_inertia[3 * b + a] = m0->body_inertia[3 * b + a] * ratio;
          *out++ = mass;
        }
        body_changed = true;
        break;
      case RandTarget::kCom:
        for (int b : item.ids) {
          for (int a = 0; a < 3; ++a) {
            m->body_ipos[3 * b + a] = result(m0->body_ipos[3 * b + a], next(a));
            *out++ = m->body_ipos[3 * b + a];
          }
        }
        body_changed = true;
        break;
      case RandTarget::kDamping:
      case RandTarget::kFrictionloss:
      case RandTarget::kArmature: {
        const mjtNum* nominal = e.target == RandTarget::kDamping        ? m0->dof_damping
                                : e.target == RandTarget::kFrictionloss ? m0->dof_frictionloss
                                                                        : m0->dof_armature;
        mjtNum* field = e.target == RandTarget::kDamping        ? m->dof_damping
                        : e.target == RandTarget::kFrictionloss ? m->dof_frictionloss
                                                                : m->dof_armature;
        for (int k : item.ids) {
          const int dof = joints[k].dof_adr;
          field[dof] = result(nominal[dof], next(0));
          *out++ = field[dof];
        }
        // armature enters the mass matrix's constants
        body_changed |= e.target == RandTarget::kArmature;
        break;
      }
      case RandTarget::kPidP:
      case RandTarget::kPidI:
      case RandTarget::kPidD:
        for (int k : item.ids) {
          const PidGains& g0 = nominal_.gains[k];
          PidGains& g = params.gains[k];
          const double nominal = e.target == RandTarget::kPidP   ? g0.p
                                 : e.target == RandTarget::kPidI ? g0.i
                                                                 : g0.d;
          double& gain = e.target == RandTarget::kPidP   ? g.p
                         : e.target == RandTarget::kPidI ? g.i
                                                         : g.d;
          gain = result(nominal, next(0));
          *out++ = gain;
        }
        break;
      case RandTarget::kEffortLimit:
        for (int k : item.ids) {
          const ActuatedJoint& j = joints[k];
          const double high = result(j.effort_high, next(0));
          const double ratio = j.effort_high != 0 ? high / j.effort_high : 0;
          effort_high_[k] = high;
          effort_low_[k] = j.effort_low * ratio;
          const int a = j.actuator_id;
          for (int s = 0; s < 2; ++s) {
            m->actuator_ctrlrange[2 * a + s] = m0->actuator_ctrlrange[2 * a + s] * ratio;
            m->actuator_forcerange[2 * a + s] = m0->actuator_forcerange[2 * a + s] * ratio;
          }
          *out++ = high;
        }
        break;
      case RandTarget::kGravity:
        if (e.op == RandOp::kScale) {
          const double s = model::Draw(e.dist, rng);
          for (int a = 0; a < 3; ++a) m->opt.gravity[a] = m0->opt.gravity[a] * s;
        } else {
          for (int a = 0; a < 3; ++a) m->opt.gravity[a] = result(m0->opt.gravity[a], next(a));
        }
        for (int a = 0; a < 3; ++a) *out++ = m->opt.gravity[a];
        break;
      case RandTarget::kActuatorLag:
      case RandTarget::kNoLoadSpeed: {
        const bool lag = e.target == RandTarget::kActuatorLag;
        std::vector<double>& v = lag ? params.actuator_lag : params.no_load_speed;
        const std::vector<double>& v0 = lag ? nominal_.actuator_lag : nominal_.no_load_speed;
        for (int k : item.ids) {
          v[k] = result(v0[k], next(0));
          *out++ = v[k];
        }
        actuators_changed = true;
        break;
      }
      case RandTarget::kTargetRegion:
        target_region_ = std::min(result(1.0, next(0)), 1.0);
        *out++ = target_region_;
        break;
      case RandTarget::kActionNoise:
        for (int k : item.ids) {
          action_sigma_[k] = result(0.0, next(0));
          *out++ = action_sigma_[k];
        }
        break;
      case RandTarget::kObjectSize:
        for (int k : item.ids) {
          const SceneBody& o = physics.objects[k];
          const int g = o.geom_id, b = o.body_id;
          const double nominal = ObjectSizeOf(m0, g);
          const double size = result(nominal, next(0));
          const double ratio = size / nominal;
          object_scale_[k] = ratio;
          for (int a = 0; a < 3; ++a) m->geom_size[3 * g + a] = m0->geom_size[3 * g + a] * ratio;
          m->geom_rbound[g] = m0->geom_rbound[g] * ratio;
          // the same density: from this episode's mass (nominal, or a mass entry's draw)
          m->body_mass[b] *= ratio * ratio * ratio;
          for (int a = 0; a < 3; ++a) m->body_inertia[3 * b + a] *= std::pow(ratio, 5);
          *out++ = size;
        }
        body_changed = true;
        break;
      case RandTarget::kObjectFriction: {
        for (int k : item.ids) {
          const int g = physics.objects[k].geom_id;
          m->geom_friction[3 * g] = result(m0->geom_friction[3 * g], next(0));
          *out++ = m->geom_friction[3 * g];
        }
        // the pairs of objects: MuJoCo's rule for two geoms (scene.h), from the drawn frictions
        for (int p = 0; p < m->npair; ++p) {
          const int g1 = m->pair_geom1[p], g2 = m->pair_geom2[p];
          bool object = false;
          for (const SceneBody& o : physics.objects) object |= o.geom_id == g1 || o.geom_id == g2;
          if (!object || m->geom_priority[g1] != m->geom_priority[g2]) continue;
          const double f = std::max(m->geom_friction[3 * g1], m->geom_friction[3 * g2]);
          m->pair_friction[5 * p] = m->pair_friction[5 * p + 1] = f;
        }
        break;
      }
      case RandTarget::kObservationNoise: {
        const double sigma = result(0.0, next(0));
        std::fill(obs_sigma_.begin() + item.obs_offset,
                  obs_sigma_.begin() + item.obs_offset + item.obs_size, sigma);
        *out++ = sigma;
        break;
      }
    }
  }
  controller->SetEffortLimits(effort_low_.data(), effort_high_.data());
  if (actuators_changed) controller->Refresh(physics);
  // the constants MuJoCo derives from masses, inertias and armature (qpos0's mass matrix,
  // invweights, subtree masses)
  if (body_changed) mj_setConst(m, scratch_.get());
}

void Randomizer::DrawObservationNoise(std::mt19937_64* rng, double* out) const {
  for (size_t i = 0; i < obs_sigma_.size(); ++i) {
    out[i] = obs_sigma_[i] > 0 ? obs_sigma_[i] * StandardNormal(rng) : 0.0;
  }
}

void Randomizer::AddActionNoise(std::mt19937_64* rng, const double* low, const double* high,
                                double* command) const {
  for (size_t k = 0; k < action_sigma_.size(); ++k) {
    if (!(action_sigma_[k] > 0)) continue;
    const double half = 0.5 * (high[k] - low[k]);
    command[k] =
        std::clamp(command[k] + action_sigma_[k] * half * StandardNormal(rng), low[k], high[k]);
  }
}

}  // namespace armenv::sim
