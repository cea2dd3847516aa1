#include "env/sim/arm_model.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "mjcf/controllers/ros_controllers.h"
#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "base/vocab/fnv1a.h"

namespace armenv::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// relative tolerance for "control_period is a whole number of timesteps"
constexpr double kSubstepTolerance = 1e-9;

// (path) => file bytes (a regular file within the input limit); throws std::invalid_argument
// naming the file
std::string ReadFile(const std::string& path, const char* what) {
  std::string text;
  if (std::string e = ReadInputFile(path, &text); !e.empty()) {
    throw std::invalid_argument(path + ": cannot read the " + what + ": " + e);
  }
  return text;
}

std::string Hex16(uint64_t v) {
  static const char kDigits[] = "0123456789abcdef";
  std::string out(16, '0');
  for (int k = 15; k >= 0; --k, v >>= 4) out[k] = kDigits[v & 15];
  return out;
}

double Norm3(const double* v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

void CheckFinite(double v, const std::string& what) {
  if (!std::isfinite(v)) throw std::invalid_argument("config: " + what + " must be finite");
}

// (config) => nothing; throws std::invalid_argument for values that cannot work
void ValidateConfig(const EnvConfig& c) {
  CheckFinite(c.timestep, "timestep");
  CheckFinite(c.control_period, "control_period");
  if (c.timestep <= 0) throw std::invalid_argument("config: timestep must be > 0");
  if (c.control_period <= 0) throw std::invalid_argument("config: control_period must be > 0");
  if (c.max_episode_steps <= 0) {
    throw std::invalid_argument("config: max_episode_steps must be > 0");
  }
  CheckFinite(c.reset_noise, "reset_noise");
  if (c.reset_noise < 0) throw std::invalid_argument("config: reset_noise must be >= 0");
  CheckFinite(c.divergence_reward, "divergence_reward");
  CheckFinite(c.task.control_cost_weight, "task.control_cost_weight");
  CheckFinite(c.task.success_threshold, "task.success_threshold");
  if (c.task.control_cost_weight < 0) {
    throw std::invalid_argument("config: task.control_cost_weight must be >= 0");
  }
  if (c.task.success_threshold < 0) {
    throw std::invalid_argument("config: task.success_threshold must be >= 0");
  }
}

// (model, joint) => "hinge"/"slide"/... for messages
const char* JointTypeName(int type) {
  switch (type) {
    case mjJNT_FREE:
      return "free";
    case mjJNT_BALL:
      return "ball";
    case mjJNT_SLIDE:
      return "slide";
    default:
      return "hinge";
  }
}

std::string NameOf(const mjModel* m, int type, int id) {
  const char* name = mj_id2name(m, type, id);
  return name ? name : "#" + std::to_string(id);
}

}  // namespace

const ObservationField* ObservationSpec::Find(const std::string& name) const {
  for (const auto& f : fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

std::shared_ptr<const ArmModel> ArmModel::Load(const std::string& mjcf_path,
                                               const std::string& controllers_path,
                                               const EnvConfig& config) {
  return LoadWithDisabled(mjcf_path, controllers_path, config, 0);
}

std::shared_ptr<const ArmModel> ArmModel::LoadWithDisabled(const std::string& mjcf_path,
                                                           const std::string& controllers_path,
                                                           const EnvConfig& config,
                                                           int mj_disable) {
  // the file bytes feed the model hash; MuJoCo loads from the path so relative assets resolve
  const std::string xml = ReadFile(mjcf_path, "MJCF file");
  ModelPtr model = LoadModelFile(mjcf_path);
  std::string yaml;
  if (!controllers_path.empty()) {
    yaml = ReadFile(controllers_path, "controllers file");
    // an empty file is a mistake, never "no gains given" (that is leaving the flag out)
    if (yaml.empty()) {
      throw ControllersError(controllers_path +
                             ": empty controllers file (leave --controllers out to use the "
                             "model's own gains)");
    }
  }
  std::string hash_input = xml + '\0' + yaml;
  if (mj_disable != 0) {
    model->opt.disableflags |= mj_disable;
    hash_input += '\0';
    hash_input += "disableflags " + std::to_string(mj_disable);
  }
  std::shared_ptr<ArmModel> arm(new ArmModel());
  arm->Build(std::move(model), yaml, controllers_path, config, hash_input);
  return arm;
}

std::shared_ptr<const ArmModel> ArmModel::FromStrings(const std::string& mjcf_xml,
                                                      const std::string& controllers_yaml,
                                                      const EnvConfig& config,
                                                      const std::string& mjcf_name,
                                                      const std::string& controllers_name) {
  ModelPtr model = LoadModelString(mjcf_xml, mjcf_name);
  std::shared_ptr<ArmModel> arm(new ArmModel());
  arm->Build(std::move(model), controllers_yaml, controllers_yaml.empty() ? "" : controllers_name,
             config, mjcf_xml + '\0' + controllers_yaml);
  return arm;
}

void ArmModel::Build(ModelPtr model, const std::string& controllers_yaml,
                     const std::string& controllers_name, const EnvConfig& config,
                     const std::string& hash_input) {
  ValidateConfig(config);
  model_ = std::move(model);
  config_ = config;
  mjModel* m = model_.get();
  model_hash_ = Hex16(Fnv1a64(hash_input));

  // timing: the env's timestep replaces the MJCF's; the control period must divide exactly
  m->opt.timestep = config.timestep;
  const double ratio = config.control_period / config.timestep;
  substeps_ = static_cast<int>(std::llround(ratio));
  if (substeps_ < 1 || std::abs(substeps_ * config.timestep - config.control_period) >
                           kSubstepTolerance * config.control_period) {
    throw std::invalid_argument("config: control_period " + FormatDouble(config.control_period) +
                                " s is not a whole number of timesteps " +
                                FormatDouble(config.timestep) + " s");
  }

  // joints: hinge or slide only
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] != mjJNT_HINGE && m->jnt_type[j] != mjJNT_SLIDE) {
      throw std::invalid_argument("model: joint '" + NameOf(m, mjOBJ_JOINT, j) + "' is a " +
                                  JointTypeName(m->jnt_type[j]) +
                                  " joint; armenv supports hinge and slide joints only");
    }
  }
  if (m->nu == 0) throw std::invalid_argument("model: no actuators");

  // actuators: plain motors on one joint each, in actuator order
  joints_.clear();
  for (int a = 0; a < m->nu; ++a) {
    const std::string aname = NameOf(m, mjOBJ_ACTUATOR, a);
    if (m->actuator_trntype[a] != mjTRN_JOINT) {
      throw std::invalid_argument("model: actuator '" + aname + "' does not act on a joint");
    }
    if (m->actuator_dyntype[a] != mjDYN_NONE || m->actuator_gaintype[a] != mjGAIN_FIXED ||
        m->actuator_biastype[a] != mjBIAS_NONE || m->actuator_gainprm[a * mjNGAIN] != 1 ||
        m->actuator_gear[a * 6] != 1) {
      throw std::invalid_argument("model: actuator '" + aname +
                                  "' must be a <motor> with gear 1 (armenv writes joint efforts "
                                  "to ctrl)");
    }
    ActuatedJoint aj;
    aj.joint_id = m->actuator_trnid[2 * a];
    aj.actuator_id = a;
    aj.name = NameOf(m, mjOBJ_JOINT, aj.joint_id);
    for (const auto& other : joints_) {
      if (other.joint_id == aj.joint_id) {
        throw std::invalid_argument("model: joint '" + aj.name + "' has two actuators");
      }
    }
    aj.qpos_adr = m->jnt_qposadr[aj.joint_id];
    aj.dof_adr = m->jnt_dofadr[aj.joint_id];
    aj.slide = m->jnt_type[aj.joint_id] == mjJNT_SLIDE;
    aj.limited = m->jnt_limited[aj.joint_id] != 0;
    aj.range[0] = m->jnt_range[2 * aj.joint_id];
    aj.range[1] = m->jnt_range[2 * aj.joint_id + 1];
    // effort limits: ctrlrange, then forcerange (gear is 1)
    aj.effort_low = -kInf;
    aj.effort_high = kInf;
    if (m->actuator_ctrllimited[a]) {
      aj.effort_low = m->actuator_ctrlrange[2 * a];
      aj.effort_high = m->actuator_ctrlrange[2 * a + 1];
    }
    if (m->actuator_forcelimited[a]) {
      aj.effort_low = std::max(aj.effort_low, m->actuator_forcerange[2 * a]);
      aj.effort_high = std::min(aj.effort_high, m->actuator_forcerange[2 * a + 1]);
    }
    if (!(aj.effort_low <= 0 && 0 <= aj.effort_high)) {
      throw std::invalid_argument("model: actuator '" + aname + "' effort range must contain 0");
    }
    joints_.push_back(aj);
  }

  // end-effector site
  site_id_ = mj_name2id(m, mjOBJ_SITE, config.site.c_str());
  if (site_id_ < 0) {
    throw std::invalid_argument("model: end-effector site '" + config.site +
                                "' not found (config: site)");
  }

  // gains: controllers YAML, else MJCF numerics, else none
  warnings_.clear();
  has_gains_ = false;
  gains_source_ = "none";
  if (!controllers_yaml.empty()) {
    ControllersConfig cc = ParseControllersYaml(controllers_yaml, controllers_name);
    std::vector<std::string> names;
    for (int j = 0; j < m->njnt; ++j) names.push_back(NameOf(m, mjOBJ_JOINT, j));
    CheckControllerJoints(cc, names);
    for (const auto& pc : cc.position_controllers) {
      bool actuated = false;
      for (const auto& aj : joints_) actuated |= aj.name == pc.joint;
      if (!actuated) {
        throw ControllersError(controllers_name + ":" + std::to_string(pc.line) + ": " + pc.name +
                               ": joint '" + pc.joint + "' has no actuator in the model");
      }
    }
    for (auto& aj : joints_) {
      const JointPositionControllerConfig* pc = cc.FindJoint(aj.name);
      if (!pc) {
        throw ControllersError(controllers_name + ": no JointPositionController for joint '" +
                               aj.name + "'");
      }
      CheckPidGains(pc->pid, controllers_name + ": " + pc->name);
      aj.gains = pc->pid;
      aj.has_gains = true;
    }
    warnings_ = cc.warnings;
    has_gains_ = true;
    gains_source_ = "controllers YAML " + controllers_name;
  } else {
    int with = 0;
    for (auto& aj : joints_) {
      const std::string key = "armenv_pid_" + aj.name;
      const int id = mj_name2id(m, mjOBJ_NUMERIC, key.c_str());
      if (id < 0) continue;
      if (m->numeric_size[id] != 6) {
        throw std::invalid_argument("model: numeric '" + key + "' must have size 6 (p i d " +
                                    "i_clamp_min i_clamp_max antiwindup), has " +
                                    std::to_string(m->numeric_size[id]));
      }
      const double* v = m->numeric_data + m->numeric_adr[id];
      aj.gains.p = v[0];
      aj.gains.i = v[1];
      aj.gains.d = v[2];
      aj.gains.i_clamp_min = v[3];
      aj.gains.i_clamp_max = v[4];
      aj.gains.antiwindup = v[5] != 0;
      aj.gains.has_i_clamp = true;
      CheckPidGains(aj.gains, "model: numeric '" + key + "'");
      aj.has_gains = true;
      ++with;
    }
    if (with > 0 && with < static_cast<int>(joints_.size())) {
      for (const auto& aj : joints_) {
        if (!aj.has_gains) {
          throw std::invalid_argument("model: numeric 'armenv_pid_" + aj.name +
                                      "' missing (other joints have PID gains)");
        }
      }
    }
    has_gains_ = with > 0;
    if (has_gains_) gains_source_ = "MJCF numerics";
  }

  // reach radius: the site's chain of body offsets, joint-axis offsets and slide travel
  reach_radius_ = Norm3(m->site_pos + 3 * site_id_);
  for (int b = m->site_bodyid[site_id_]; b > 0; b = m->body_parentid[b]) {
    reach_radius_ += Norm3(m->body_pos + 3 * b);
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      if (m->jnt_type[j] == mjJNT_SLIDE) {
        reach_radius_ += m->jnt_limited[j] ? std::max(std::abs(m->jnt_range[2 * j]),
                                                      std::abs(m->jnt_range[2 * j + 1]))
                                           : kInf;
      } else {
        reach_radius_ += 2 * Norm3(m->jnt_pos + 3 * j);
      }
    }
  }

  // track reference
  const int nu = m->nu;
  track_times_.clear();
  track_values_.clear();
  track_interpolate_ = false;
  const TaskConfig& task = config.task;
  if (task.kind == TaskKind::kTrack) {
    if (task.steps.empty() == task.trajectory_file.empty()) {
      throw std::invalid_argument(
          "config: task track needs exactly one of task.steps and task.trajectory_file");
    }
    if (!task.steps.empty()) {
      for (size_t s = 0; s < task.steps.size(); ++s) {
        const TrackStep& st = task.steps[s];
        const std::string what = "config: task.steps[" + std::to_string(s) + "]";
        if (static_cast<int>(st.q.size()) != nu) {
          throw std::invalid_argument(what + ".q: expected " + std::to_string(nu) +
                                      " values, got " + std::to_string(st.q.size()));
        }
        CheckFinite(st.time, "task.steps[" + std::to_string(s) + "].time");
        for (double q : st.q) CheckFinite(q, "task.steps[" + std::to_string(s) + "].q");
        if (!track_times_.empty() && st.time <= track_times_.back()) {
          throw std::invalid_argument(what + ".time: times must increase");
        }
        track_times_.push_back(st.time);
        track_values_.insert(track_values_.end(), st.q.begin(), st.q.end());
      }
    } else {
      track_interpolate_ = true;
      std::istringstream lines(ReadFile(task.trajectory_file, "trajectory file"));
      std::string line;
      int line_no = 0;
      while (std::getline(lines, line)) {
        ++line_no;
        const std::string where = task.trajectory_file + ":" + std::to_string(line_no) + ": ";
        if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
        std::vector<double> row;
        std::string error;
        if (!ParseDoubleList(line, &row, &error)) {
          // a header line is allowed first
          if (track_times_.empty() && line_no == 1) continue;
          throw std::invalid_argument(where + "not a number: '" + error + "'");
        }
        if (static_cast<int>(row.size()) != nu + 1) {
          throw std::invalid_argument(where + "expected " + std::to_string(nu + 1) +
                                      " values (t, q1..q" + std::to_string(nu) + "), got " +
                                      std::to_string(row.size()));
        }
        for (double v : row) {
          if (!std::isfinite(v)) throw std::invalid_argument(where + "values must be finite");
        }
        if (!track_times_.empty() && row[0] <= track_times_.back()) {
          throw std::invalid_argument(where + "times must increase");
        }
        track_times_.push_back(row[0]);
        track_values_.insert(track_values_.end(), row.begin() + 1, row.end());
      }
      if (track_times_.empty()) {
        throw std::invalid_argument(task.trajectory_file + ": no trajectory rows");
      }
    }
    // the PID clamps targets to the joint ranges; the reference is clamped the same way
    for (size_t r = 0; r < track_times_.size(); ++r) {
      for (int k = 0; k < nu; ++k) {
        const ActuatedJoint& aj = joints_[k];
        if (aj.limited) {
          double& v = track_values_[r * nu + k];
          v = std::clamp(v, aj.range[0], aj.range[1]);
        }
      }
    }
  }
  target_size_ = task.kind == TaskKind::kReach ? 3 : task.kind == TaskKind::kTrack ? nu : 0;

  // action specs: finite position bounds for every joint (unlimited hinge: one turn, unlimited
  // slide: the reach radius), [-1, 1] for the normalized modes
  effort_limited_ = true;
  for (const auto& aj : joints_) {
    effort_limited_ &= std::isfinite(aj.effort_low) && std::isfinite(aj.effort_high);
  }
  for (ActionSpec* spec :
       {&torque_spec_, &position_spec_, &normalized_torque_spec_, &normalized_position_spec_}) {
    spec->mode = spec == &torque_spec_              ? ActionMode::kTorque
                 : spec == &position_spec_          ? ActionMode::kPosition
                 : spec == &normalized_torque_spec_ ? ActionMode::kNormalizedTorque
                                                    : ActionMode::kNormalizedPosition;
    spec->size = nu;
    spec->names.clear();
    spec->low.clear();
    spec->high.clear();
    for (const auto& aj : joints_) {
      spec->names.push_back(aj.name);
      if (IsNormalizedMode(spec->mode)) {
        spec->low.push_back(-1.0);
        spec->high.push_back(1.0);
      } else if (spec->mode == ActionMode::kTorque) {
        spec->low.push_back(aj.effort_low);
        spec->high.push_back(aj.effort_high);
      } else {
        const double half = aj.slide ? reach_radius_ : M_PI;
        spec->low.push_back(aj.limited ? aj.range[0] : -half);
        spec->high.push_back(aj.limited ? aj.range[1] : half);
      }
    }
  }

  // observation spec
  obs_spec_ = ObservationSpec();
  auto add = [this](const std::string& name, const std::string& unit, std::vector<double> low,
                    std::vector<double> high) {
    ObservationField f;
    f.name = name;
    f.offset = obs_spec_.size;
    f.size = static_cast<int>(low.size());
    f.low = std::move(low);
    f.high = std::move(high);
    f.unit = unit;
    obs_spec_.size += f.size;
    obs_spec_.fields.push_back(std::move(f));
  };
  std::vector<double> lo, hi;
  for (int j = 0; j < m->njnt; ++j) {
    const bool limited = m->jnt_limited[j] != 0;
    lo.push_back(limited ? m->jnt_range[2 * j] - kJointRangeSlack : -kInf);
    hi.push_back(limited ? m->jnt_range[2 * j + 1] + kJointRangeSlack : kInf);
  }
  add("qpos", "rad|m", lo, hi);
  add("qvel", "rad/s|m/s", std::vector<double>(m->nv, -kInf), std::vector<double>(m->nv, kInf));
  lo.clear();
  hi.clear();
  for (const auto& aj : joints_) {
    lo.push_back(aj.effort_low);
    hi.push_back(aj.effort_high);
  }
  add("effort", "N·m|N", lo, hi);
  lo.clear();
  hi.clear();
  for (const auto& aj : joints_) {
    double bound = kInf;
    if (aj.limited) {
      bound = aj.range[1] - aj.range[0] + kJointRangeSlack;
      if (!aj.slide) bound = std::max(bound, M_PI);
    } else if (!aj.slide) {
      bound = M_PI;
    }
    lo.push_back(-bound);
    hi.push_back(bound);
  }
  add("pid_error", "rad|m", lo, hi);
  add("ee_pos", "m", std::vector<double>(3, -reach_radius_), std::vector<double>(3, reach_radius_));
  lo.clear();
  hi.clear();
  if (task.kind == TaskKind::kReach) {
    lo.assign(3, -reach_radius_);
    hi.assign(3, reach_radius_);
  } else if (task.kind == TaskKind::kTrack) {
    for (const auto& aj : joints_) {
      lo.push_back(aj.limited ? aj.range[0] : -kInf);
      hi.push_back(aj.limited ? aj.range[1] : kInf);
    }
  }
  add("target", task.kind == TaskKind::kReach ? "m" : "rad|m", lo, hi);
  add("time", "s", {0.0}, {config.max_episode_steps * config.control_period + config.timestep});
  add("episode_step", "steps", {0.0}, {static_cast<double>(config.max_episode_steps)});
}

void ArmModel::TrackReference(double time, const double* q0, double* q_ref) const {
  const int nu = model_->nu;
  const size_t n = track_times_.size();
  // before the first sample: the initial positions (steps) or the first row (file)
  if (n == 0 || time < track_times_[0]) {
    const double* src = (n == 0 || !track_interpolate_) ? q0 : track_values_.data();
    std::copy(src, src + nu, q_ref);
    return;
  }
  // the last sample at or before `time`
  const size_t r = static_cast<size_t>(
      std::upper_bound(track_times_.begin(), track_times_.end(), time) - track_times_.begin() - 1);
  const double* a = track_values_.data() + r * nu;
  if (!track_interpolate_ || r + 1 == n) {
    std::copy(a, a + nu, q_ref);
    return;
  }
  // linear interpolation between rows r and r + 1
  const double* b = a + nu;
  const double w = (time - track_times_[r]) / (track_times_[r + 1] - track_times_[r]);
  for (int k = 0; k < nu; ++k) q_ref[k] = a[k] + w * (b[k] - a[k]);
}

}  // namespace armenv::sim
