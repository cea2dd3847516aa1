// TaskConfig::collision_free_targets: reach targets come only from contact-free configurations.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "env/sim/env_config.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

const std::string kPaperArm = testing::SourcePath("mjcf/models/paper_arm5.xml");
constexpr int kEpisodes = 400;

// the paper arm's base is the box |x|, |y| < 0.5, 0 < z < 1 (mjcf/models/paper_arm5.yaml): a
// tool point inside it belongs to a configuration whose last link is in the base
bool InsideBase(const double* p) {
  return std::abs(p[0]) < 0.5 && std::abs(p[1]) < 0.5 && p[2] > 0 && p[2] < 1.0;
}

// (collision_free_targets) => how many of kEpisodes targets lie inside the base
int TargetsInsideBase(bool collision_free) {
  EnvConfig c;
  c.task.name = "reach";
  c.task.params.SetBool("collision_free_targets", collision_free);
  Env env(ArmModel::Load(kPaperArm, "", c));
  int inside = 0;
  for (int s = 0; s < kEpisodes; ++s) {
    env.Reset(s);
    inside += InsideBase(env.target());
  }
  return inside;
}

TEST(SimReachTargets, CollisionFreeTargetsAvoidTheBaseAndAreSeeded) {
  ASSERT_TRUE(std::ifstream(kPaperArm).good())
      << kPaperArm << " is committed: missing means a broken checkout";
  const int off = TargetsInsideBase(false), on = TargetsInsideBase(true);
  std::printf("targets inside the base: %d of %d as drawn, %d collision-free\n", off, kEpisodes,
              on);
  EXPECT_GT(off, 0);  // the plain draw does put targets where only a colliding arm can be
  EXPECT_EQ(on, 0);
  // the same seed gives the same target; the option is read and written
  EnvConfig c;
  c.task.name = "reach";
  c.task.params.SetBool("collision_free_targets", true);
  auto arm = ArmModel::Load(kPaperArm, "", c);
  Env a(arm), b(arm);
  a.Reset(7);
  b.Reset(7);
  EXPECT_EQ(std::vector<double>(a.target(), a.target() + 3),
            std::vector<double>(b.target(), b.target() + 3));
  EXPECT_EQ(ParseEnvConfigYaml(WriteEnvConfigYaml(c))
                .task.params.Find("collision_free_targets")
                ->Scalar(),
            "true");
  EXPECT_EQ(WriteEnvConfigYaml(EnvConfig()).find("collision_free_targets"), std::string::npos);
}

}  // namespace
}  // namespace armenv::sim
