// The object tasks (push, pick_place, lift; task_object.h) on the shipped gripper arms: the
// table and cube fitted to each arm, the start pose, seeded goal draws, Fetch's goal reward
// computed from exactly the observed fields, success and its threshold, reset options placing
// the object and the goal, and the bad input as one error naming the file, line and key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "env/sim/env.h"
#include "env/sim/env_config.h"
#include "env/sim/task.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

const std::string kDeskArm = testing::SourcePath("mjcf/models/desk_arm6_gripper.xml");
const std::string kPaperArm = testing::SourcePath("mjcf/models/paper_arm5_gripper.xml");
const char* const kTasks[] = {"push", "pick_place", "lift"};

// the start pose's tool points down to this, rad (the IK's residual is far below)
constexpr double kDownTolerance = 1e-3;
// the start pose's tool is where the task puts it to this, m
constexpr double kStartTolerance = 1e-4;
// an object resting on the fitted table: within this of the table top plus half its height, m
constexpr double kRestTolerance = 2e-3;
// pick_place: the fraction of air goals over kAirEpisodes episodes is 0.5 within this (5
// standard deviations of a binomial with p = 0.5 over 400 draws: 0.125)
constexpr int kAirEpisodes = 400;
constexpr double kAirFractionTolerance = 0.125;
// ee_delta_pos with the orientation held keeps the tool's z axis within this of down, rad
constexpr double kHoldTolerance = 0.02;
// the push: the tool moves this many cube sizes on from behind the cube; the cube follows by at
// least this fraction of the tool's travel beyond the gap, and moves sideways less than this
// many cube sizes
constexpr double kPushTravel = 2.5;
constexpr double kPushFollow = 0.8;
constexpr double kPushSideways = 0.5;
// an upright cube's middle is within this many cube sizes of its resting height (one tipped onto
// an edge is 0.21 higher)
constexpr double kUpright = 0.1;
// each move to the push ends within this many cube sizes of its goal, or after this many steps
constexpr double kPushArrived = 0.05;
constexpr int kPushSteps = 60;
constexpr double kGravity = 9.81;  // m/s^2
// the push itself has this fraction of the recommended episode's steps (desk arm 20, paper 40)
constexpr double kPushBudget = 0.4;

std::shared_ptr<const ArmModel> Recommended(const std::string& model, const std::string& task) {
  return ArmModel::Load(model, "", RecommendedConfig(task));
}

// (env, field) => its values in the current observation
std::vector<double> Field(const Env& env, const char* name) {
  const ObservationField* f = env.model().observation_spec().Find(name);
  EXPECT_NE(f, nullptr) << name;
  const std::vector<double> obs = env.Observe();
  return std::vector<double>(obs.begin() + f->offset, obs.begin() + f->offset + f->size);
}

// (env) => the angle between the tool's z axis and -z world, rad
double AngleFromDown(const Env& env) {
  const double* r = env.data()->site_xmat + 9 * env.model().site_id();
  return std::acos(std::clamp(-r[8], -1.0, 1.0));
}

// (env, action (4: dx, dy, dz, gripper), steps) => the results of that many ee_delta_pos steps
std::vector<StepResult> Steps(Env* env, std::vector<double> action, int steps) {
  std::vector<StepResult> out;
  for (int k = 0; k < steps; ++k) out.push_back(env->Step(ActionMode::kEeDeltaPos, action));
  return out;
}

// (yaml) => the message loading the desk arm with it throws ("" when it loads)
std::string LoadError(const std::string& yaml, const std::string& model = kDeskArm) {
  try {
    (void)ArmModel::Load(model, "", ParseEnvConfigYaml(yaml, "cfg.yaml"));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(SimTaskObject, TheSceneIsFittedToEachArmAndItsGripper) {
  // the desk arm at Fetch's scale: a 5 cm cube, a 0.05 m threshold; the paper arm's 0.24 m
  // stroke takes a 0.15 m cube
  // with Fetch's 50-step episodes on the desk arm, 100 on the paper arm (2.9 m from shoulder
  // to tool: 50 x sqrt(2.9 / 0.8) rounded up to 25)
  struct Case {
    std::string model;
    double cube;
    int steps;
    double base_extent;  // m along +x from the waist axis
  };
  for (const Case& k : {Case{kDeskArm, 0.05, 50, 0.08}, Case{kPaperArm, 0.15, 100, 0.5}}) {
    const std::string& model = k.model;
    const double cube = k.cube;
    for (const char* task : kTasks) {
      SCOPED_TRACE(model + " " + task);
      auto arm = Recommended(model, task);
      const SceneConfig& s = arm->config().scene;
      ASSERT_TRUE(s.table.given);
      // the table reaches back to the base (no gap a cube could fall or wedge into): the
      // desk arm's base is a 0.08 m puck, the paper arm's a 1 m box
      EXPECT_NEAR(s.table.position[0] - s.table.size[0] / 2, k.base_extent + 0.001, 1e-9);
      ASSERT_EQ(s.objects.size(), 1u);
      EXPECT_NEAR(s.objects[0].solid.size[0], cube, 1e-12);
      EXPECT_NEAR(arm->task().goal().threshold, cube, 1e-12);
      EXPECT_EQ(arm->task().goal().achieved, "object_pos");
      EXPECT_EQ(arm->task().goal().desired, "target");
      EXPECT_EQ(arm->task().goal().size, 3);
      EXPECT_EQ(arm->task().goal().reward, GoalReward::kSparse);
      EXPECT_EQ(arm->config().control_period, 0.04);
      EXPECT_EQ(arm->config().max_episode_steps, k.steps);
      EXPECT_TRUE(arm->config().cartesian.hold_orientation);
      // the start: the tool pointing down above the middle of the object's region
      Env env(arm);
      env.Reset(3);
      EXPECT_LT(AngleFromDown(env), kDownTolerance);
      const SceneObject& o = s.objects[0];
      const std::vector<double> tool = Field(env, "ee_pos");
      EXPECT_NEAR(tool[0], 0.5 * (o.low[0] + o.high[0]), kStartTolerance);
      EXPECT_NEAR(tool[1], 0.5 * (o.low[1] + o.high[1]), kStartTolerance);
      EXPECT_NEAR(tool[2], o.low[2] + 2.5 * cube, kStartTolerance);
      // held still (open gripper) for a second: the cube rests on the table, the tool stays
      // pointing down
      (void)Steps(&env, {0, 0, 0, 1}, 25);
      EXPECT_NEAR(Field(env, "object_pos")[2], s.table.height + cube / 2, kRestTolerance);
      EXPECT_LT(AngleFromDown(env), kHoldTolerance);
    }
  }
}

TEST(SimTaskObject, TheClosedFingersPushTheFittedCubeAlongTheTable) {
  // the push as the scripted policy makes it (docs/env.md "Solvability"): the closed gripper
  // at the cube's middle height behind it, then moved on at up to half a cube per step. The fingers
  // are longer than the cube and the wrist gives under the push (the tips trail), so they
  // touch the cube at its top edge; there the high-friction pads press it down, and on a
  // table of friction 1 it jams (the cube stays, the arm stalls); on the fitted scene's it
  // slides along with the tool, upright
  for (const std::string& model : {kDeskArm, kPaperArm}) {
    auto arm = Recommended(model, "push");
    const SceneObject& o = arm->config().scene.objects[0];
    const double c = o.solid.size[0];
    const double step = arm->cartesian().ee_step;
    // along +x and +y from the region's near side (the fingers side by side, then one behind
    // the other); the table reaches 1.5 cubes past the region
    for (int axis : {0, 1}) {
      SCOPED_TRACE(model + (axis == 0 ? " along x" : " along y"));
      double from[2] = {0.5 * (o.low[0] + o.high[0]), 0.5 * (o.low[1] + o.high[1])};
      from[axis] = o.low[axis];
      Env env(arm);
      ResetOptions options;
      options.objects = {from[0], from[1], o.low[2], 1, 0, 0, 0};
      options.objects[axis] += 1.5 * c;
      env.Reset(1, options);
      (void)Steps(&env, {0, 0, 0, -1}, 10);  // the cube settles, the gripper closes
      const std::vector<double> start = Field(env, "object_pos");
      // (goal, fraction of ee_step) => the tool moved there (the heavy paper arm's tool lags
      // its goal: at most kPushSteps steps)
      auto go = [&](const std::vector<double>& goal, double speed, int steps) {
        for (int k = 0; k < steps; ++k) {
          const std::vector<double> tool = Field(env, "ee_pos");
          std::vector<double> a = {0, 0, 0, -1};
          double off = 0;
          for (int i = 0; i < 3; ++i) {
            a[i] = std::clamp((goal[i] - tool[i]) / step, -speed, speed);
            off = std::max(off, std::abs(goal[i] - tool[i]));
          }
          if (off < kPushArrived * c) return;
          (void)env.Step(ActionMode::kEeDeltaPos, a);
        }
      };
      const std::vector<double> tool = Field(env, "ee_pos");
      go({from[0], from[1], tool[2]}, 1.0,
         kPushSteps);  // above the point behind the cube, then down
      const std::vector<double> behind = {from[0], from[1], start[2]};
      go(behind, 1.0, kPushSteps);
      std::vector<double> goal = behind;
      goal[axis] += kPushTravel * c;
      // at half a cube per step, or slower where the cube would slide more than a cube on
      // when the tool stops (v^2 / (2 mu g); the paper arm's tool, with the IK reference,
      // reaches the 1.9 m/s of half its 0.15 m cube a step and the cube slid off the table)
      const double slide = std::sqrt(2 * o.solid.friction * kGravity * c);
      const double speed = std::min(0.5 * c, slide * arm->config().control_period);
      go(goal, speed / step, static_cast<int>(kPushBudget * arm->config().max_episode_steps));
      const std::vector<double> end = Field(env, "object_pos");
      // the cube went on with the tool (the tool's travel less the gap it closed first)
      EXPECT_GT(end[axis] - start[axis], kPushFollow * (kPushTravel - 1.0) * c);
      EXPECT_LT(std::abs(end[1 - axis] - start[1 - axis]), kPushSideways * c);
      EXPECT_NEAR(end[2], start[2], kUpright * c);  // upright: not tipped against the tool
    }
  }
}

TEST(SimTaskObject, GoalDrawsAreSeededAndFollowTheTasksRules) {
  for (const char* task : kTasks) {
    SCOPED_TRACE(task);
    auto arm = Recommended(kDeskArm, task);
    const SceneObject& o = arm->config().scene.objects[0];
    const double h = o.solid.size[2];
    Env a(arm), b(arm);
    int air = 0;
    std::vector<double> first_target;
    for (int episode = 0; episode < kAirEpisodes; ++episode) {
      a.Reset(100 + episode);
      b.Reset(100 + episode);
      // the same seed, the same episode start, bit for bit
      ASSERT_EQ(a.Observe(), b.Observe());
      const std::vector<double> object = Field(a, "object_pos"), target = Field(a, "target");
      if (episode == 0) first_target = target;
      if (episode == 1) {
        EXPECT_NE(target, first_target);
      }
      if (std::string(task) == "lift") {
        EXPECT_EQ(target[0], object[0]);
        EXPECT_EQ(target[1], object[1]);
        EXPECT_EQ(target[2], object[2] + 2 * h);
        continue;
      }
      // in the object's region, at least 2 h (twice the threshold) from the object
      EXPECT_GE(target[0], o.low[0]);
      EXPECT_LE(target[0], o.high[0]);
      EXPECT_GE(target[1], o.low[1]);
      EXPECT_LE(target[1], o.high[1]);
      EXPECT_GE(std::hypot(target[0] - object[0], target[1] - object[1]), 2 * h);
      if (target[2] > object[2]) {
        ++air;
        EXPECT_LE(target[2], object[2] + 4 * h);
      } else {
        EXPECT_EQ(target[2], object[2]);
      }
    }
    if (std::string(task) == "push") {
      EXPECT_EQ(air, 0);
    }
    if (std::string(task) == "pick_place") {
      EXPECT_NEAR(air / static_cast<double>(kAirEpisodes), 0.5, kAirFractionTolerance);
    }
  }
}

TEST(SimTaskObject, TheRewardIsTheGoalRewardOfTheObservedFields) {
  for (const char* task : kTasks) {
    for (const char* reward : {"sparse", "dense"}) {
      SCOPED_TRACE(std::string(task) + " " + reward);
      EnvConfig c = RecommendedConfig(task);
      c.task.params.SetText("reward", reward);
      c.max_episode_steps = 30;
      auto arm = ArmModel::Load(kDeskArm, "", c);
      const GoalDecl g = arm->task().goal();
      Env env(arm);
      env.Reset(5);
      std::mt19937_64 rng(9);
      std::uniform_real_distribution<double> u(-1, 1);
      for (int k = 0; k < 60; ++k) {
        // a random walk of the tool and the gripper
        const StepResult r = env.Step(ActionMode::kEeDeltaPos, {u(rng), u(rng), u(rng), u(rng)});
        if (r.step_type == StepType::kFirst) continue;
        const std::vector<double> achieved = Field(env, g.achieved.c_str());
        const std::vector<double> desired = Field(env, g.desired.c_str());
        EXPECT_EQ(r.reward,
                  GoalRewardValue(g.reward, g.threshold, achieved.data(), desired.data(), 3));
        EXPECT_EQ(r.success, GoalDistance(achieved.data(), desired.data(), 3) < g.threshold);
      }
    }
  }
}

// the goal declaration says whether success ends the episode (the wire's goal_terminates, a
// client's compute_terminated): off by default (Fetch's), on with terminate_on_success
TEST(SimTaskObject, TheGoalSaysWhetherSuccessTerminates) {
  for (const char* task : kTasks) {
    for (const bool terminates : {false, true}) {
      SCOPED_TRACE(std::string(task) + (terminates ? " terminating" : ""));
      EnvConfig c = RecommendedConfig(task);
      if (terminates) c.task.params.SetBool("terminate_on_success", true);
      EXPECT_EQ(ArmModel::Load(kDeskArm, "", c)->task().goal().terminates, terminates);
    }
  }
}

TEST(SimTaskObject, ResetOptionsPlaceTheObjectAndTheGoalAndSuccessIsStrictlyInside) {
  for (const char* task : kTasks) {
    SCOPED_TRACE(task);
    EnvConfig c = RecommendedConfig(task);
    c.task.params.SetBool("terminate_on_success", true);
    auto arm = ArmModel::Load(kDeskArm, "", c);
    const SceneObject& o = arm->config().scene.objects[0];
    const double threshold = arm->task().goal().threshold;
    const double z = o.low[2];
    Env env(arm);
    // the object where the options put it, the goal where they put it: 2 mm from the object's
    // resting place, a success at the first step (the object settles by ~1 mm)
    ResetOptions options;
    options.objects = {0.45, 0.05, z, 1, 0, 0, 0};
    options.target = {0.45, 0.05, z - 0.002};
    env.Reset(1, options);
    EXPECT_EQ(Field(env, "object_pos"), (std::vector<double>{0.45, 0.05, z}));
    EXPECT_EQ(Field(env, "target"), options.target);
    StepResult r = env.Step(ActionMode::kEeDeltaPos, {0, 0, 0, 1});
    EXPECT_TRUE(r.success);
    EXPECT_TRUE(r.terminated);
    EXPECT_EQ(r.reward, 0.0);
    // the goal a threshold and a half away: no success, -1
    options.target = {0.45 + 1.5 * threshold, 0.05, z};
    env.Reset(1, options);
    r = env.Step(ActionMode::kEeDeltaPos, {0, 0, 0, 1});
    EXPECT_FALSE(r.success);
    EXPECT_FALSE(r.terminated);
    EXPECT_EQ(r.reward, -1.0);
  }
}

TEST(SimTaskObject, TheOrientationIsHeldOnlyWhenAsked) {
  // the same moves with and without cartesian.hold_orientation on the desk arm: held, the tool
  // stays pointing down; free, the IK lets it turn
  for (bool hold : {true, false}) {
    EnvConfig c = RecommendedConfig("push");
    c.cartesian.hold_orientation = hold;
    Env env(ArmModel::Load(kDeskArm, "", c));
    env.Reset(2);
    (void)Steps(&env, {1, 0.5, -0.5, 1}, 4);
    (void)Steps(&env, {-1, -1, 0.5, -1}, 4);
    (void)Steps(&env, {0, 0, 0, -1}, 10);  // settled
    if (hold) {
      EXPECT_LT(AngleFromDown(env), kHoldTolerance);
    } else {
      EXPECT_GT(AngleFromDown(env), kHoldTolerance);
    }
  }
}

TEST(SimTaskObject, TheIkReferenceIsOnWhereThePidAloneIsSlow) {
  // the paper arm's PID takes seconds to settle (its base: a 1.8 s time constant, 46 control
  // periods), the desk arm's a fraction of a period more than one (1.6)
  for (const char* task : kTasks) {
    SCOPED_TRACE(task);
    const auto paper = Recommended(kPaperArm, task);
    EXPECT_EQ(paper->config().cartesian.ik_bandwidth, kFittedIkBandwidth);
    EXPECT_EQ(paper->cartesian().ik_bandwidth, kFittedIkBandwidth);
    EXPECT_EQ(Recommended(kDeskArm, task)->config().cartesian.ik_bandwidth, 0);
    // the served config carries the fitted value and reads back to it
    const std::string written = WriteEnvConfigYaml(paper->config());
    EXPECT_NE(written.find("  ik_bandwidth: 15\n"), std::string::npos) << written;
    EXPECT_EQ(ParseEnvConfigYaml(written, "served.yaml").cartesian.ik_bandwidth,
              kFittedIkBandwidth);
    // a given value is kept on either arm
    EnvConfig given = RecommendedConfig(task);
    given.cartesian.ik_bandwidth = 7;
    EXPECT_EQ(ArmModel::Load(kDeskArm, "", given)->cartesian().ik_bandwidth, 7);
    given.cartesian.ik_bandwidth = 0;
    EXPECT_EQ(ArmModel::Load(kPaperArm, "", given)->cartesian().ik_bandwidth, 0);
  }
  // reach's recommended config is not an object task's: unchanged
  EXPECT_EQ(Recommended(kPaperArm, "reach")->cartesian().ik_bandwidth, 0);
}

TEST(SimTaskObject, ACubeAtRestWhereMuJoCosBoxColliderHasPhantomsStaysThere) {
  // the pose where the paper arm's push threw a resting cube at 10 m/s (scene.h,
  // DropPhantomBoxContacts; sim_scene_test.cc has the collider's contacts)
  constexpr double kPose[7] = {1.2661797893537556, 0.10201980670886773,     0.19498633793199782,
                               0.9647745292469565, -7.9750602907316734e-17, 7.6848332708518716e-16,
                               0.26307813994384543};
  constexpr double kRestSpeed = 1e-2;  // m/s
  Env env(Recommended(kPaperArm, "push"));
  ResetOptions options;
  options.objects.assign(kPose, kPose + 7);
  env.Reset(7, options);
  (void)Steps(&env, {0, 0, 0, -1}, 1);
  const std::vector<double> v = Field(env, "object_linvel");
  EXPECT_LT(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), kRestSpeed);
}

TEST(SimTaskObject, KeysOfAnotherTaskAndBadValuesNameFileLineAndKey) {
  EXPECT_EQ(LoadError("task:\n  kind: push\n  lift_height: 0.1\n"),
            "cfg.yaml:3: task.lift_height is a key of task lift, not of task push (its keys: "
            "success_threshold, reward, terminate_on_success, goal_min_distance, start_height)");
  EXPECT_EQ(LoadError("task:\n  kind: lift\n  air_probability: 0.1\n"),
            "cfg.yaml:3: task.air_probability is a key of task pick_place, not of task lift (its "
            "keys: success_threshold, reward, terminate_on_success, lift_height, start_height)");
  EXPECT_EQ(LoadError("task:\n  kind: push\n  collision_free_targets: true\n").substr(0, 72),
            "cfg.yaml:3: task.collision_free_targets is a key of task reach, not of t");
  EXPECT_EQ(LoadError("task:\n  kind: pick_place\n  reward: task\n"),
            "cfg.yaml:3: task.reward must be sparse or dense, got 'task'");
  EXPECT_EQ(LoadError("task:\n  kind: pick_place\n  air_probability: 1.5\n"),
            "cfg.yaml:3: task.air_probability must be in [0, 1], got 1.5");
  EXPECT_EQ(LoadError("task:\n  kind: lift\n  lift_height: 0\n"),
            "cfg.yaml:3: task.lift_height must be > 0, got 0");
  EXPECT_NE(LoadError("task:\n  kind: push\n  goal_min_distance: 5\n")
                .find("cfg.yaml:3: task.goal_min_distance 5 m is more than the object's region "
                      "allows"),
            std::string::npos);
  // a start pose out of reach names the key
  const std::string far = LoadError("task:\n  kind: lift\n  start_height: 3\n");
  EXPECT_NE(far.find("task lift: the arm cannot put its tool 3 m above"), std::string::npos) << far;
  EXPECT_NE(far.find("task.start_height"), std::string::npos) << far;
}

// a scene given in the config: the task's one object; placed outside the workspace or into
// the arm, or two objects, it is refused with the line
const std::string kUserScene =
    "task: {kind: push}\n"
    "scene:\n"
    "  table: {size: [0.5, 0.6], height: 0.1, position: [0.45, 0]}\n"
    "  objects:\n"
    "    - name: box\n"
    "      shape: box\n"
    "      size: [0.04, 0.04, 0.04]\n"
    "      region: {low: [0.35, -0.1], high: [0.55, 0.1]}\n";

TEST(SimTaskObject, AGivenSceneIsTheTasksAndItsBadPlacementsAreRefused) {
  EXPECT_EQ(LoadError(kUserScene), "");
  {
    Env env(ArmModel::Load(kDeskArm, "", ParseEnvConfigYaml(kUserScene, "cfg.yaml")));
    env.Reset(4);
    // the threshold defaults to the object's height; the start pose is above its region
    EXPECT_NEAR(env.model().task().goal().threshold, 0.04, 1e-12);
    EXPECT_LT(AngleFromDown(env), kDownTolerance);
  }
  // outside the workspace (the desk arm's reach radius box)
  std::string outside = kUserScene;
  outside.replace(outside.find("{low: [0.35, -0.1], high: [0.55, 0.1]}"), 38,
                  "{low: [0.35, -0.1, 0.3], high: [5.5, 0.1, 0.3]}");
  std::string e = LoadError(outside);
  EXPECT_NE(e.find("cfg.yaml:8: scene.objects[0].region"), std::string::npos) << e;
  EXPECT_NE(e.find("outside the workspace"), std::string::npos) << e;
  // overlapping the arm at reset: a region around the base
  std::string base = kUserScene;
  base.replace(base.find("region: {low: [0.35, -0.1], high: [0.55, 0.1]}"), 46,
               "region: {low: [-0.05, -0.05, 0.1], high: [0.05, 0.05, 0.1]}");
  e = LoadError(base);
  EXPECT_NE(e.find("cfg.yaml:8: scene.objects[0].region: the object at"), std::string::npos) << e;
  EXPECT_NE(e.find("overlaps the arm's"), std::string::npos) << e;
  // two objects: the task needs its one
  e = LoadError(kUserScene +
                "    - {name: ball, shape: sphere, size: [0.02], region: {low: [0.4, 0], high: "
                "[0.4, 0]}}\n");
  EXPECT_NE(e.find("cfg.yaml: task push: needs exactly one scene object"), std::string::npos) << e;
}

}  // namespace
}  // namespace armenv::sim
