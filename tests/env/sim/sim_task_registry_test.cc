// The task registry (task.h): tasks by name, each checking its own config section with one
// error naming the file, the line and the key; the written config reads back to itself.
#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

#include "env/sim/env_config.h"
#include "env/sim/task.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

// (YAML, source) => the message ParseEnvConfigYaml throws ("" if it accepts the text)
std::string ParseError(const std::string& yaml, const std::string& source = "cfg.yaml") {
  try {
    (void)ParseEnvConfigYaml(yaml, source);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(SimTaskRegistry, ListsTheBuiltInTasksByName) {
  std::set<std::string> names;
  for (const TaskDef* def : TaskRegistry()) {
    ASSERT_NE(def, nullptr);
    EXPECT_TRUE(names.insert(def->name).second) << "twice: " << def->name;
    EXPECT_EQ(FindTask(def->name), def);
    EXPECT_NE(def->make, nullptr);
    EXPECT_NE(def->write, nullptr);
    EXPECT_GT(std::string(def->summary).size(), 0u);
  }
  EXPECT_EQ(names, (std::set<std::string>{"none", "reach", "track", "push", "pick_place", "lift"}));
  EXPECT_EQ(FindTask("stack"), nullptr);
  EXPECT_EQ(TaskNames(), "none, reach, track, push, pick_place, lift");
}

TEST(SimTaskRegistry, TheSpecNamesTheTaskTheConfigNames) {
  for (const char* yaml : {"task: {kind: none}", "task: {kind: reach}",
                           "task: {kind: track, steps: [{time: 0.1, q: [0, 0, 0, 0, 0]}]}"}) {
    SCOPED_TRACE(yaml);
    const EnvConfig c = ParseEnvConfigYaml(yaml, "cfg.yaml");
    auto arm = testing::TestArm(c, true);
    EXPECT_EQ(arm->task().name(), c.task.name);
  }
}

TEST(SimTaskRegistry, AKeyOfAnotherTaskNamesFileLineAndTheTaskItBelongsTo) {
  const std::string e = ParseError(
      "max_episode_steps: 10\ntask:\n  kind: track\n  success_threshold: 0.1\n"
      "  steps: [{time: 0.1, q: [0, 0, 0, 0, 0]}]\n");
  EXPECT_EQ(e,
            "cfg.yaml:4: task.success_threshold is a key of task reach, not of task track (its "
            "keys: steps, trajectory_file)");
  // the task named after the key is checked the same way
  EXPECT_EQ(ParseError("task:\n  steps: [{time: 0.1, q: [0]}]\n  kind: reach\n").substr(0, 64),
            "cfg.yaml:2: task.steps is a key of task track, not of task reach");
  // none has no keys of its own
  EXPECT_NE(ParseError("task: {kind: none, terminate_on_success: false}")
                .find("cfg.yaml:1: task.terminate_on_success is a key of task reach, not of "
                      "task none (its keys: none)"),
            std::string::npos);
}

TEST(SimTaskRegistry, UnknownKeysAndTasksNameFileAndLine) {
  EXPECT_EQ(ParseError("task:\n  kind: reach\n  sucess_threshold: 1\n"),
            "cfg.yaml:3: unknown key 'task.sucess_threshold' (task reach's keys: "
            "success_threshold, terminate_on_success, collision_free_targets, success_reward, "
            "observe_offset, reward, target_region; "
            "every task's: control_cost_weight, progress_weight, progress_gamma)");
  EXPECT_EQ(ParseError("timestep: 0.001\ntask:\n  kind: stack\n"),
            "cfg.yaml:3: task.kind must be one of none, reach, track, push, pick_place, lift, got "
            "'stack'");
}

TEST(SimTaskRegistry, TheTaskChecksItsOwnValuesWithTheirLines) {
  EXPECT_EQ(ParseError("task:\n  kind: reach\n  success_threshold: -1\n"),
            "cfg.yaml:3: task.success_threshold must be >= 0, got -1");
  EXPECT_EQ(ParseError("task:\n  kind: reach\n  terminate_on_success: maybe\n"),
            "cfg.yaml:3: task.terminate_on_success must be true or false");
  // a track step: the line of the offending entry, its index in the key's path
  EXPECT_EQ(ParseError("task:\n  kind: track\n  steps:\n    - {time: 0.5, q: [0, 0, 0, 0, 0]}\n"
                       "    - {time: 0.2, q: [0, 0, 0, 0, 0]}\n"),
            "cfg.yaml:5: task.steps[1].time: times must increase");
  EXPECT_EQ(ParseError("task:\n  kind: track\n  steps:\n    - {time: 0.5, q: [0, 0], dt: 1}\n"),
            "cfg.yaml:4: task.steps[0]: unknown key 'dt'");
  EXPECT_EQ(ParseError("task: {kind: track}"),
            "cfg.yaml: task track needs exactly one of task.steps and task.trajectory_file");
}

TEST(SimTaskRegistry, ConfigsBuiltInCodeAreCheckedWhenTheModelIsBuilt) {
  EnvConfig c;
  c.task.name = "track";
  c.task.params.SetNode("steps", StepSequenceNode({{0.1, {0, 0, 0, 0, 0}}}));
  c.task.params.Set("success_threshold", 0.1);
  try {
    (void)testing::TestArm(c, true);
    FAIL() << "accepted a key of another task";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).substr(0, 69),
              "config: task.success_threshold is a key of task reach, not of task tr");
  }
  c.task.name = "lift";
  EXPECT_THROW((void)testing::TestArm(c, true), std::invalid_argument);
}

TEST(SimTaskRegistry, WrittenConfigsReadBackToThemselves) {
  for (const char* yaml :
       {"task: {kind: none, control_cost_weight: 0.5}",
        "task: {kind: reach, success_threshold: 0.1, collision_free_targets: true, "
        "success_reward: 3, progress_weight: 2}",
        "task: {kind: track, trajectory_file: \"a b.csv\"}",
        "task: {kind: track, steps: [{time: 0.1, q: [0.1, 0.2, 0.3, 0.4, 0.123456789012345]}]}",
        "task: {kind: push, goal_min_distance: 0.1, start_height: 0.2}",
        "task: {kind: pick_place, reward: dense, air_probability: 0.3, goal_height: 0.15}",
        "cartesian: {hold_orientation: true}\n"
        "task: {kind: lift, lift_height: 0.08, terminate_on_success: true, success_threshold: "
        "0.03}"}) {
    SCOPED_TRACE(yaml);
    const std::string once = WriteEnvConfigYaml(ParseEnvConfigYaml(yaml, "cfg.yaml"));
    EXPECT_EQ(WriteEnvConfigYaml(ParseEnvConfigYaml(once, "written")), once);
  }
}

TEST(SimTaskRegistry, RecommendedConfigsComeFromTheTask) {
  const EnvConfig reach = RecommendedConfig("reach");
  EXPECT_EQ(reach.task.name, "reach");
  EXPECT_EQ(reach.control_period, 0.04);
  EXPECT_EQ(reach.max_episode_steps, 250);
  EXPECT_TRUE(reach.gravity_compensation);
  EXPECT_EQ(reach.task.progress_weight, 20.0);
  const std::string text = WriteEnvConfigYaml(reach);
  EXPECT_NE(text.find("  success_threshold: 0.05\n  terminate_on_success: true\n"
                      "  collision_free_targets: true\n  success_reward: 10\n"
                      "  observe_offset: true\n"),
            std::string::npos)
      << text;
  // a task without recommendations: the defaults with that task
  const EnvConfig none = RecommendedConfig("none");
  EXPECT_EQ(none.task.name, "none");
  EXPECT_EQ(none.control_period, EnvConfig().control_period);
  EXPECT_THROW((void)RecommendedConfig("stack"), std::invalid_argument);
}

// the goal reward's one definition: sparse is 0 strictly inside the threshold and -1 on it
// and beyond, dense the negative distance; the kinds' names round-trip
TEST(SimTaskRegistry, GoalRewardsFollowFetchsConvention) {
  const double a[3] = {0.3, -0.2, 0.5}, inside[3] = {0.3, -0.2, 0.549};
  const double edge[3] = {0.3, -0.2, 0.55}, far[3] = {0.0, 0.2, 0.5};
  EXPECT_EQ(GoalRewardValue(GoalReward::kSparse, 0.05, a, inside, 3), 0.0);
  EXPECT_EQ(GoalRewardValue(GoalReward::kSparse, 0.05, a, far, 3), -1.0);
  // 0.55 - 0.5 is 0.05000000000000004 in doubles: not inside
  EXPECT_EQ(GoalRewardValue(GoalReward::kSparse, 0.05, a, edge, 3), -1.0);
  EXPECT_DOUBLE_EQ(GoalRewardValue(GoalReward::kDense, 0.05, a, far, 3), -0.5);
  EXPECT_EQ(GoalDistance(a, a, 3), 0.0);
  for (GoalReward k : {GoalReward::kTask, GoalReward::kSparse, GoalReward::kDense}) {
    GoalReward back = GoalReward::kTask;
    ASSERT_TRUE(ParseGoalReward(GoalRewardName(k), &back));
    EXPECT_EQ(back, k);
  }
  GoalReward unused;
  EXPECT_FALSE(ParseGoalReward("shaped", &unused));
}

}  // namespace
}  // namespace armenv::sim
