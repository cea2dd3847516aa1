// Goal tasks (issue 26 item 1): reach declares its goals (Task::goal), its `reward: sparse |
// dense` is GoalRewardValue of the observed goals and nothing else (so a client relabelling
// goals recomputes it bit for bit), and a config that would make it anything else is one error
// naming the file, line and key.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "env/sim/env.h"
#include "env/sim/env_config.h"
#include "env/sim/task.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

// steps driven per reward kind (autoresets included: the episodes are shorter)
constexpr int kGoalSteps = 400;
// the success threshold as a fraction of the reach radius: random targets are about a radius
// apart from the tool, so both outcomes of the sparse reward occur
constexpr double kThresholdOfRadius = 0.5;

// (config YAML, source) => the error ParseEnvConfigYaml or ArmModel::Load throws, "" if none
std::string LoadError(const std::string& yaml, const std::string& source = "goal.yaml") {
  try {
    (void)testing::TestArm(ParseEnvConfigYaml(yaml, source), true);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// (message, expected start) => whether the message starts with it
bool StartsWith(const std::string& message, const std::string& start) {
  return message.rfind(start, 0) == 0;
}

TEST(SimGoal, ReachDeclaresItsGoalsAndTheDefaultRewardIsTheTasks) {
  auto arm = testing::TestArm(ParseEnvConfigYaml("task: {kind: reach, success_threshold: 0.07}"));
  const GoalDecl g = arm->task().goal();
  EXPECT_EQ(g.achieved, "ee_pos");
  EXPECT_EQ(g.desired, "target");
  EXPECT_EQ(g.size, 3);
  EXPECT_EQ(g.threshold, 0.07);
  EXPECT_EQ(g.reward, GoalReward::kTask);
  EXPECT_TRUE(g.terminates);  // reach's terminate_on_success default
  for (const std::string& f : {g.achieved, g.desired}) {
    ASSERT_NE(arm->observation_spec().Find(f), nullptr) << f;
    EXPECT_EQ(arm->observation_spec().Find(f)->size, g.size) << f;
  }
  // tasks that are not goal tasks declare none
  EXPECT_TRUE(testing::TestArm(EnvConfig())->task().goal().achieved.empty());
  EXPECT_NE(GoalTaskNames().find("reach"), std::string::npos) << GoalTaskNames();
  EXPECT_EQ(GoalTaskNames().find("track"), std::string::npos) << GoalTaskNames();
}

// the served reward is GoalRewardValue of the observation's ee_pos and target after the step,
// bit for bit; success is the threshold test, and ends the episode only when configured
TEST(SimGoal, ReachGoalRewardIsTheObservedGoalsRewardBitForBit) {
  const double radius = testing::TestArm(EnvConfig())->reach_radius();
  for (const char* kind : {"sparse", "dense"}) {
    for (const bool terminates : {false, true}) {
      SCOPED_TRACE(std::string(kind) + (terminates ? " terminating" : ""));
      const std::string yaml =
          "max_episode_steps: 40\ntask:\n  kind: reach\n  reward: " + std::string(kind) +
          "\n  success_threshold: " + std::to_string(kThresholdOfRadius * radius) +
          "\n  terminate_on_success: " + (terminates ? "true" : "false") +
          "\n  control_cost_weight: 0.5\n";
      auto arm = testing::TestArm(ParseEnvConfigYaml(yaml, "goal"), true);
      const GoalDecl g = arm->task().goal();
      ASSERT_EQ(GoalRewardName(g.reward), std::string(kind));
      const int ee = arm->observation_spec().Find("ee_pos")->offset;
      const int target = arm->observation_spec().Find("target")->offset;
      Env env(arm);
      env.Reset(5);
      std::mt19937_64 rng(17);
      std::uniform_real_distribution<double> u(-1, 1);
      std::vector<double> action(arm->nu());
      int successes = 0, failures = 0, steps = 0;
      for (int k = 0; k < kGoalSteps; ++k) {
        for (double& a : action) a = u(rng);
        const StepResult r = env.Step(ActionMode::kNormalizedPosition, action);
        if (r.step_type == StepType::kFirst || r.diverged) continue;  // an autoreset
        const std::vector<double> obs = env.Observe();
        const double want =
            GoalRewardValue(g.reward, g.threshold, obs.data() + ee, obs.data() + target, 3);
        ASSERT_EQ(r.reward, want) << "step " << k;
        const bool success = GoalDistance(obs.data() + ee, obs.data() + target, 3) < g.threshold;
        ASSERT_EQ(r.success, success) << "step " << k;
        ASSERT_EQ(r.terminated, success && terminates) << "step " << k;
        (success ? successes : failures) += 1;
        ++steps;
      }
      EXPECT_GT(successes, 0);
      EXPECT_GT(failures, 0);
      EXPECT_GT(steps, kGoalSteps / 2);
    }
  }
}

TEST(SimGoal, AGoalRewardWithShapingIsOneErrorNamingFileLineAndKey) {
  // an unknown reward kind
  EXPECT_TRUE(StartsWith(LoadError("task:\n  kind: reach\n  reward: shaped\n"),
                         "goal.yaml:3: task.reward must be task, sparse or dense, got 'shaped'"))
      << LoadError("task:\n  kind: reach\n  reward: shaped\n");
  // the task's own shaping keys
  std::string e = LoadError("task:\n  kind: reach\n  reward: sparse\n  success_reward: 10\n");
  EXPECT_TRUE(StartsWith(e, "goal.yaml:4: task.success_reward 10 with the sparse goal reward"))
      << e;
  e = LoadError("task:\n  kind: reach\n  observe_offset: true\n  reward: dense\n");
  EXPECT_TRUE(StartsWith(e, "goal.yaml:3: task.observe_offset true with the dense goal reward"))
      << e;
  // the env's progress term
  e = LoadError("task:\n  kind: reach\n  reward: dense\n  progress_weight: 20\n");
  EXPECT_TRUE(StartsWith(e, "goal.yaml:4: task.progress_weight 20 with the dense goal reward"))
      << e;
  // noise on a goal field
  e = LoadError(
      "task: {kind: reach, reward: sparse}\nrandomize:\n  observation_noise:\n"
      "    target: {uniform: [-0.01, 0.01]}\n");
  EXPECT_NE(e.find("randomize.observation_noise.target with the sparse goal reward"),
            std::string::npos)
      << e;
  EXPECT_TRUE(StartsWith(e, "goal.yaml:4: ")) << e;
  // the same keys with the task's reward, and noise on other fields, are fine
  EXPECT_EQ(LoadError("task:\n  kind: reach\n  reward: task\n  success_reward: 10\n"
                      "  progress_weight: 20\n  observe_offset: true\n"),
            "");
  EXPECT_EQ(LoadError("task: {kind: reach, reward: sparse, success_reward: 0}\nrandomize:\n"
                      "  observation_noise:\n    qpos: {uniform: [-0.01, 0.01]}\n"),
            "");
  // a task that is not a goal task has no reward key
  e = LoadError("task:\n  kind: track\n  reward: sparse\n");
  EXPECT_TRUE(StartsWith(e, "goal.yaml:3: task.reward is a key of task reach, not of task track"))
      << e;
}

// `armenv serve --task reach --reward sparse` with no YAML: Fetch's reach (episodes that
// success does not end, their length fitted to the arm when it is loaded, no shaping), the
// recommended timing and targets otherwise
TEST(SimGoal, RecommendedGoalConfigsAreFetchsWithoutShaping) {
  const EnvConfig task = RecommendedConfig("reach");
  for (const char* kind : {"sparse", "dense"}) {
    SCOPED_TRACE(kind);
    const EnvConfig c = RecommendedConfig("reach", kind);
    EXPECT_EQ(c.max_episode_steps, 0);  // left to the fit (below)
    EXPECT_EQ(c.task.progress_weight, 0.0);
    EXPECT_FALSE(c.task.params.Has("success_reward"));
    EXPECT_FALSE(c.task.params.Has("observe_offset"));
    EXPECT_EQ(c.control_period, task.control_period);
    EXPECT_EQ(c.gravity_compensation, task.gravity_compensation);
    auto arm = testing::TestArm(c, true);
    const GoalDecl g = arm->task().goal();
    EXPECT_EQ(GoalRewardName(g.reward), std::string(kind));
    EXPECT_FALSE(g.terminates);
    EXPECT_EQ(g.threshold, 0.05);
    // the config text reads back to the same reward
    const EnvConfig back = ParseEnvConfigYaml(WriteEnvConfigYaml(c));
    EXPECT_EQ(ReadGoalReward(back.task), g.reward);
  }
  // the task reward's recommendation is unchanged, and its text has no reward key
  EXPECT_EQ(task.task.progress_weight, 20.0);
  EXPECT_EQ(task.max_episode_steps, 250);
  EXPECT_EQ(WriteEnvConfigYaml(task).find("\n  reward:"), std::string::npos);
  // sparse or dense for a task that is not a goal task, or an unknown kind
  try {
    (void)RecommendedConfig("track", "sparse");
    ADD_FAILURE() << "track served a sparse reward";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "task track is not a goal task: it has no sparse reward (goal "
              "tasks: " +
                  GoalTaskNames() + ")");
  }
  EXPECT_THROW((void)RecommendedConfig("reach", "shaped"), std::invalid_argument);
}

// the goal reach's episode length fitted to the arm as the object tasks' is: Fetch's 50 steps
// on the desk arm (Fetch's size), 100 on the paper arm (2.3 times its length: the square root,
// rounded up to 25); a length the config gives is kept, and the task reward's 250 is not fitted
TEST(SimGoal, TheGoalReachsEpisodeIsFittedToTheArm) {
  const std::string desk = testing::SourcePath("mjcf/models/desk_arm6_gripper.xml");
  const std::string paper = testing::SourcePath("mjcf/models/paper_arm5.xml");
  for (const auto& [model, steps] : {std::pair<std::string, int>{desk, 50}, {paper, 100}}) {
    SCOPED_TRACE(model);
    EXPECT_EQ(
        ArmModel::Load(model, "", RecommendedConfig("reach", "sparse"))->config().max_episode_steps,
        steps);
    EnvConfig given = RecommendedConfig("reach", "sparse");
    given.max_episode_steps = 70;
    EXPECT_EQ(ArmModel::Load(model, "", given)->config().max_episode_steps, 70);
    EXPECT_EQ(ArmModel::Load(model, "", RecommendedConfig("reach"))->config().max_episode_steps,
              250);
  }
}

}  // namespace
}  // namespace armenv::sim
