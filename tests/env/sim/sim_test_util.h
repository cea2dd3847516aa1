// Shared helpers for the env tests: the test arm, state snapshots for "unchanged" checks.
#pragma once

#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "env/sim/arm_model.h"
#include "env/sim/env.h"

namespace armenv::sim::testing {

inline std::string SourcePath(const std::string& relative) {
  return std::string(ARMENV_SOURCE_DIR) + "/" + relative;
}
inline const std::string kTestArm = SourcePath("tests/testdata/env_arm5.xml");
inline const std::string kTestArmYaml = SourcePath("tests/testdata/env_arm5_controllers.yaml");

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// (config, use the YAML gains) => the test arm
inline std::shared_ptr<const ArmModel> TestArm(const EnvConfig& config = {}, bool yaml = false) {
  return ArmModel::Load(kTestArm, yaml ? kTestArmYaml : "", config);
}

// the test arm's MJCF text with every `from` replaced by `to` (to build variants)
inline std::string TestArmXml(const std::string& from = "", const std::string& to = "") {
  std::string xml = ReadText(kTestArm);
  if (from.empty()) return xml;
  // replace every occurrence
  size_t at = xml.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  while (at != std::string::npos) {
    xml.replace(at, from.size(), to);
    at = xml.find(from, at + to.size());
  }
  return xml;
}

// everything an env step can change, for bit-exact comparisons
struct Snapshot {
  std::vector<double> obs, qpos, qvel, act, ctrl, qacc_warmstart;
  double time = 0;
  std::vector<double> pid;  // p_error_last, p_error, d_error, i_error, command per joint
  int episode_step = 0;
  bool episode_over = false;
  bool operator==(const Snapshot& o) const {
    return obs == o.obs && qpos == o.qpos && qvel == o.qvel && act == o.act && ctrl == o.ctrl &&
           qacc_warmstart == o.qacc_warmstart && time == o.time && pid == o.pid &&
           episode_step == o.episode_step && episode_over == o.episode_over;
  }
};

inline Snapshot Snap(const Env& env) {
  Snapshot s;
  const mjModel* m = env.model().mj();
  const mjData* d = env.data();
  s.obs = env.Observe();
  s.qpos.assign(d->qpos, d->qpos + m->nq);
  s.qvel.assign(d->qvel, d->qvel + m->nv);
  s.act.assign(d->act, d->act + m->na);
  s.ctrl.assign(d->ctrl, d->ctrl + m->nu);
  s.qacc_warmstart.assign(d->qacc_warmstart, d->qacc_warmstart + m->nv);
  s.time = d->time;
  for (const auto& p : env.pid_states()) {
    s.pid.insert(s.pid.end(), {p.p_error_last, p.p_error, p.d_error, p.i_error, p.command});
  }
  s.episode_step = env.episode_step();
  s.episode_over = env.episode_over();
  return s;
}

}  // namespace armenv::sim::testing
