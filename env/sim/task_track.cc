// Task "track": follow a joint reference.
//
// The reference (nu values, rad or m) comes from exactly one of task.steps (piecewise constant:
// from each step's time on its q, before the first step the episode's initial positions) and
// task.trajectory_file ("t,q1,...,qn" rows, an optional header line and # comments, linearly
// interpolated, the first row before its time, the last after its time); either way clamped to
// the joint ranges as the PID clamps its targets. The target is the reference at the current
// time. Reward -|q - q_ref| - control_cost_weight * ControlCost; never terminates.
//
//   task: {kind: track, steps: [{time: 0.5, q: [0, 0, 0, 0.5, 0]}]}   # or
//   task: {kind: track, trajectory_file: ref.csv}
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "env/sim/task.h"

namespace armenv::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

constexpr const char* kTrackKeys[] = {"steps", "trajectory_file", nullptr};

// the track task's own keys, read and checked (without the model: sizes are checked by the
// task, which knows nu)
struct TrackSettings {
  std::vector<TrackStep> steps;  // sorted by time, finite
  std::string trajectory_file;
  double control_cost_weight = 1e-3;  // TaskConfig's (shared)
};

// (config) => its steps (empty when not given); throws naming source, line and key
std::vector<TrackStep> ReadSteps(const TaskParamReader& r) {
  std::vector<TrackStep> steps;
  const YAML::Node* node = r.Find("steps");
  if (!node) return steps;
  if (!node->IsSequence()) r.Fail("steps", "must be a list of {time, q}");
  for (size_t i = 0; i < node->size(); ++i) {
    const YAML::Node s = (*node)[i];
    const std::string at = "[" + std::to_string(i) + "]";
    if (!s.IsMap() || !s["time"] || !s["q"] || !s["q"].IsSequence()) {
      r.FailAt(s, "steps", at + ": entries are {time: T, q: [q1, ...]}");
    }
    for (auto it = s.begin(); it != s.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (key != "time" && key != "q")
        r.FailAt(it->first, "steps", at + ": unknown key '" + key + "'");
    }
    TrackStep step;
    const YAML::Node time = s["time"];
    if (!time.IsScalar() || !ParseDouble(time.Scalar(), &step.time) || !std::isfinite(step.time)) {
      r.FailAt(time, "steps", at + ".time: must be a finite number");
    }
    for (const auto& q : s["q"]) {
      double v = 0;
      if (!q.IsScalar() || !ParseDouble(q.Scalar(), &v) || !std::isfinite(v)) {
        r.FailAt(q, "steps", at + ".q: values must be finite numbers");
      }
      step.q.push_back(v);
    }
    if (!steps.empty() && step.time <= steps.back().time) {
      r.FailAt(time, "steps", at + ".time: times must increase");
    }
    steps.push_back(std::move(step));
  }
  return steps;
}

TrackSettings ReadTrack(const TaskConfig& config) {
  const TaskParamReader r(config);
  TrackSettings s;
  s.steps = ReadSteps(r);
  s.trajectory_file = r.Text("trajectory_file", "");
  if (s.steps.empty() == s.trajectory_file.empty()) {
    throw std::invalid_argument(config.source +
                                ": task track needs exactly one of task.steps and "
                                "task.trajectory_file");
  }
  s.control_cost_weight = config.control_cost_weight;
  return s;
}

class TrackTask : public Task {
 public:
  TrackTask(const TrackSettings& config, const ArmPhysics& physics)
      : config_(config), nu_(physics.nu()) {
    if (!config.steps.empty()) {
      TakeSteps();
    } else {
      ReadFile();
    }
    // the PID clamps targets to the joint ranges; the reference is clamped the same way
    for (size_t r = 0; r < times_.size(); ++r) {
      for (int k = 0; k < nu_; ++k) {
        const ActuatedJoint& aj = physics.joints[k];
        if (aj.limited) {
          double& v = values_[r * nu_ + k];
          v = std::clamp(v, aj.range[0], aj.range[1]);
        }
      }
    }
  }

  const char* name() const override { return "track"; }
  int target_size() const override { return nu_; }

  std::vector<FieldDecl> ObservationFields(const ArmPhysics& physics) const override {
    FieldDecl f{"target", "rad|m", {}, {}};
    for (const auto& aj : physics.joints) {
      f.low.push_back(aj.limited ? aj.range[0] : -kInf);
      f.high.push_back(aj.limited ? aj.range[1] : kInf);
    }
    return {f};
  }

  void UpdateTarget(double time, const double* q0, double* target) const override {
    JointReference(time, q0, target);
  }

  bool JointReference(double time, const double* q0, double* q_ref) const override {
    const size_t n = times_.size();
    // before the first sample: the initial positions (steps) or the first row (file)
    if (n == 0 || time < times_[0]) {
      const double* src = (n == 0 || !interpolate_) ? q0 : values_.data();
      std::copy(src, src + nu_, q_ref);
      return true;
    }
    // the last sample at or before `time`
    const size_t r = static_cast<size_t>(std::upper_bound(times_.begin(), times_.end(), time) -
                                         times_.begin() - 1);
    const double* a = values_.data() + r * nu_;
    if (!interpolate_ || r + 1 == n) {
      std::copy(a, a + nu_, q_ref);
      return true;
    }
    // linear interpolation between rows r and r + 1
    const double* b = a + nu_;
    const double w = (time - times_[r]) / (times_[r + 1] - times_[r]);
    for (int k = 0; k < nu_; ++k) q_ref[k] = a[k] + w * (b[k] - a[k]);
    return true;
  }

  TaskOutcome Evaluate(const ArmPhysics& physics, const mjData* d, const double* effort,
                       const double* target) const override {
    const double cost = ControlCost(physics, effort);
    double distance = 0;
    for (int k = 0; k < nu_; ++k) {
      const double e = d->qpos[physics.joints[k].qpos_adr] - target[k];
      distance += e * e;
    }
    distance = std::sqrt(distance);
    TaskOutcome out;
    out.reward = -distance - config_.control_cost_weight * cost;
    return out;
  }

 private:
  // the steps (finite, increasing: ReadTrack checked) with nu values each
  void TakeSteps() {
    for (size_t s = 0; s < config_.steps.size(); ++s) {
      const TrackStep& st = config_.steps[s];
      if (static_cast<int>(st.q.size()) != nu_) {
        throw std::invalid_argument("config: task.steps[" + std::to_string(s) + "].q: expected " +
                                    std::to_string(nu_) + " values, got " +
                                    std::to_string(st.q.size()));
      }
      times_.push_back(st.time);
      values_.insert(values_.end(), st.q.begin(), st.q.end());
    }
  }

  void ReadFile() {
    interpolate_ = true;
    const std::string& path = config_.trajectory_file;
    std::string text;
    if (std::string e = ReadInputFile(path, &text); !e.empty()) {
      throw std::invalid_argument(path + ": cannot read the trajectory file: " + e);
    }
    std::istringstream lines(text);
    std::string line;
    int line_no = 0;
    while (std::getline(lines, line)) {
      ++line_no;
      const std::string where = path + ":" + std::to_string(line_no) + ": ";
      if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
      std::vector<double> row;
      std::string error;
      if (!ParseDoubleList(line, &row, &error)) {
        // a header line is allowed first
        if (times_.empty() && line_no == 1) continue;
        throw std::invalid_argument(where + "not a number: '" + error + "'");
      }
      if (static_cast<int>(row.size()) != nu_ + 1) {
        throw std::invalid_argument(where + "expected " + std::to_string(nu_ + 1) +
                                    " values (t, q1..q" + std::to_string(nu_) + "), got " +
                                    std::to_string(row.size()));
      }
      for (double v : row) {
        if (!std::isfinite(v)) throw std::invalid_argument(where + "values must be finite");
      }
      if (!times_.empty() && row[0] <= times_.back()) {
        throw std::invalid_argument(where + "times must increase");
      }
      times_.push_back(row[0]);
      values_.insert(values_.end(), row.begin() + 1, row.end());
    }
    if (times_.empty()) throw std::invalid_argument(path + ": no trajectory rows");
  }

  TrackSettings config_;
  int nu_ = 0;
  // reference samples: times (n) and values (n x nu); from the config's steps or the file
  std::vector<double> times_;
  std::vector<double> values_;
  bool interpolate_ = false;  // trajectory file: linear; steps: piecewise constant
};

void CheckTrack(const TaskConfig& config) { (void)ReadTrack(config); }

std::unique_ptr<const Task> MakeTrack(const TaskConfig& config, const ArmPhysics& physics) {
  return std::make_unique<TrackTask>(ReadTrack(config), physics);
}

std::string WriteTrack(const TaskConfig& config) {
  const TrackSettings s = ReadTrack(config);
  std::string out;
  if (!s.trajectory_file.empty())
    out += "  trajectory_file: " + QuotedYaml(s.trajectory_file) + "\n";
  if (!s.steps.empty()) {
    out += "  steps:\n";
    for (const auto& st : s.steps) {
      out +=
          "    - {time: " + FormatDouble(st.time) + ", q: [" + FormatDoubles(st.q, ", ") + "]}\n";
    }
  }
  return out;
}

}  // namespace

extern const TaskDef kTrackTaskDef;
const TaskDef kTrackTaskDef = {"track",    "follow a joint reference (steps or a trajectory file)",
                               kTrackKeys, CheckTrack,
                               MakeTrack,  WriteTrack,
                               nullptr};

YAML::Node StepSequenceNode(const std::vector<TrackStep>& steps) {
  YAML::Node list(YAML::NodeType::Sequence);
  for (const TrackStep& st : steps) {
    YAML::Node entry(YAML::NodeType::Map);
    entry["time"] = FormatDouble(st.time);
    YAML::Node q(YAML::NodeType::Sequence);
    for (double v : st.q) q.push_back(FormatDouble(v));
    entry["q"] = q;
    list.push_back(entry);
  }
  return list;
}

std::vector<TrackStep> StepSequenceOf(const TaskConfig& config) {
  return ReadSteps(TaskParamReader(config));
}

}  // namespace armenv::sim
