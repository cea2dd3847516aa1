// TaskConfig::collision_free_targets: reach targets come only from contact-free configurations.
#include <gtest/gtest.h>

#include <algorithm>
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

// target_region r draws each joint within the fraction r of its range around qpos0: the
// targets' spread shrinks with r (median distance from the start tool point, 400 targets), r = 1
// is the whole-range draw bit for bit, and r outside (0, 1] is refused naming the key
TEST(SimReachTargets, TargetRegionKeepsTargetsNearTheStartPose) {
  auto median_distance = [](double region, std::vector<double>* first) {
    EnvConfig c;
    c.task.name = "reach";
    if (region != 0) c.task.params.Set("target_region", region);
    auto arm = ArmModel::Load(kPaperArm, "", c);
    Env env(arm);
    std::vector<double> d;
    for (int s = 0; s < kEpisodes; ++s) {
      env.Reset(s);
      const auto obs = env.Observe();
      const int ee = arm->observation_spec().Find("ee_pos")->offset;
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += std::pow(env.target()[k] - obs[ee + k], 2);
      d.push_back(std::sqrt(d2));
      if (first && s < 20) first->insert(first->end(), env.target(), env.target() + 3);
    }
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
  };
  std::vector<double> plain, whole;
  const double none = median_distance(0, &plain), one = median_distance(1.0, &whole);
  const double fifth = median_distance(0.2, nullptr), tenth = median_distance(0.1, nullptr);
  std::printf(
      "median target distance from the start tool point: whole range %.3f m, 0.2: %.3f m, "
      "0.1: %.3f m\n",
      one, fifth, tenth);
  EXPECT_EQ(plain, whole);
  EXPECT_EQ(none, one);
  EXPECT_LT(fifth, 0.5 * one);
  EXPECT_LT(tenth, fifth);
  for (double bad : {0.0, -0.5, 1.5}) {
    EnvConfig c;
    c.task.name = "reach";
    c.task.params.Set("target_region", bad);
    try {
      (void)ArmModel::Load(kPaperArm, "", c);
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("task.target_region must be in (0, 1]"),
                std::string::npos)
          << e.what();
    }
  }
  EnvConfig c;
  c.task.name = "reach";
  c.task.params.Set("target_region", 0.25);
  EXPECT_NE(WriteEnvConfigYaml(c).find("target_region: 0.25"), std::string::npos);
}

}  // namespace
}  // namespace armenv::sim
