// The scene (scene.h): a table, objects on free joints and obstacles composed into the test
// arm's model from the env config; the arm's bookkeeping with free joints; objects falling onto
// the table and resting; the object observation fields against mjData; seeded placements; and
// every bad input as one error naming file, line and field.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/io/text_io.h"
#include "base/mujoco/mujoco_handles.h"
#include "env/sim/env.h"
#include "env/sim/env_config.h"
#include "env/sim/scene.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

// an object at rest on the table: its centre within this of the table top plus half its
// height (MuJoCo's soft contacts let it sink a little), m
constexpr double kRestHeightTolerance = 1e-3;
// an object at rest moves slower than this, averaged over a second, m/s (issue 25 item 4:
// creep under 0.1 mm/s)
constexpr double kCreepTolerance = 1e-4;
// observation values computed here and by the env agree to this
constexpr double kFieldTolerance = 1e-12;
// velocities from mj_objectVelocity and from qvel agree to this (m/s, rad/s)
constexpr double kVelocityTolerance = 1e-9;

constexpr double kTableHeight = 0.3;
const std::string kScene =
    "max_episode_steps: 400\n"
    "scene:\n"
    "  table: {size: [0.5, 0.8], height: 0.3, position: [0.65, 0]}\n"
    "  objects:\n"
    "    - {name: cube, shape: box, size: [0.05, 0.05, 0.05], mass: 0.1,\n"
    "       region: {low: [0.5, -0.2], high: [0.8, 0.2], yaw: [-3.14, 3.14]}}\n"
    "    - {name: ball, shape: sphere, size: [0.03], density: 500,\n"
    "       region: {low: [0.5, -0.2], high: [0.8, 0.2]}}\n"
    "    - {name: can, shape: cylinder, size: [0.025, 0.08], mass: 0.2, friction: 0.8,\n"
    "       region: {low: [0.5, -0.2], high: [0.8, 0.2]}}\n"
    "  obstacles:\n"
    "    - {name: post, shape: box, size: [0.04, 0.04, 0.3], position: [-0.5, 0.5, 0.15]}\n";

std::shared_ptr<const ArmModel> SceneArm(const std::string& yaml = kScene) {
  return testing::TestArm(ParseEnvConfigYaml(yaml, "scene.yaml"), true);
}

// (yaml) => the message loading the test arm with it throws ("" when it loads)
std::string LoadError(const std::string& yaml) {
  try {
    (void)SceneArm(yaml);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// the position action that holds the arm where it starts (normalized: the middle of each range
// is not the start; use the raw position mode with q0)
std::vector<double> HoldStart(const Env& env) {
  std::vector<double> q(env.model().nu());
  for (int k = 0; k < env.model().nu(); ++k)
    q[k] = env.data()->qpos[env.model().joints()[k].qpos_adr];
  return q;
}

TEST(SimScene, ComposesIntoTheModelAndKeepsTheArmsBookkeeping) {
  auto plain = testing::TestArm({}, true);
  auto arm = SceneArm();
  const mjModel* m = arm->mj();
  // three free joints after the arm's five hinges: 7 qpos and 6 qvel each, no actuator
  EXPECT_EQ(m->nq, plain->nq() + 3 * 7);
  EXPECT_EQ(m->nv, plain->nv() + 3 * 6);
  EXPECT_EQ(m->nu, plain->nu());
  ASSERT_EQ(arm->joints().size(), plain->joints().size());
  for (size_t k = 0; k < arm->joints().size(); ++k) {
    EXPECT_EQ(arm->joints()[k].qpos_adr, plain->joints()[k].qpos_adr);
    EXPECT_EQ(arm->joints()[k].dof_adr, plain->joints()[k].dof_adr);
    EXPECT_EQ(arm->joints()[k].name, plain->joints()[k].name);
  }
  const auto& objects = arm->physics().objects;
  ASSERT_EQ(objects.size(), 3u);
  EXPECT_EQ(objects[0].name, "cube");
  EXPECT_EQ(objects[0].qpos_adr, plain->nq());
  EXPECT_EQ(objects[1].qpos_adr, plain->nq() + 7);
  EXPECT_EQ(objects[2].dof_adr, plain->nv() + 12);
  EXPECT_EQ(m->jnt_type[objects[0].joint_id], mjJNT_FREE);
  EXPECT_NEAR(m->body_mass[objects[0].body_id], 0.1, 1e-12);
  EXPECT_NEAR(m->body_mass[objects[1].body_id], 500 * 4.0 / 3.0 * M_PI * 0.03 * 0.03 * 0.03, 1e-12);
  EXPECT_GE(mj_name2id(m, mjOBJ_GEOM, "scene_table"), 0);
  EXPECT_GE(mj_name2id(m, mjOBJ_GEOM, "scene_obstacle_post"), 0);
  // the spec: qpos and qvel are MuJoCo's whole vectors; the objects' fields after ee_pos
  const ObservationSpec& spec = arm->observation_spec();
  EXPECT_EQ(spec.Find("qpos")->size, m->nq);
  EXPECT_EQ(spec.Find("qvel")->size, m->nv);
  const char* names[] = {"object_pos", "object_linvel", "object_angvel", "object_rel_pos"};
  for (const char* name : names) {
    ASSERT_NE(spec.Find(name), nullptr) << name;
    EXPECT_EQ(spec.Find(name)->size, 9) << name;
  }
  EXPECT_EQ(spec.Find("object_quat")->size, 12);
  EXPECT_EQ(spec.Find("object_pos")->offset, spec.Find("ee_pos")->offset + 3);
  EXPECT_EQ(spec.Find("target")->offset, spec.Find("object_rel_pos")->offset + 9);
  // without a scene nothing of it: the plain arm's spec has no object field
  EXPECT_EQ(plain->observation_spec().Find("object_pos"), nullptr);
}

// (MJCF text, MJCF name) => whether a sphere dropped 0.3 m
// above the tool at qpos0 touches the arm in its first second
bool DroppedSphereTouchesTheArm(const std::string& xml, const std::string& name) {
  auto plain = ArmModel::FromStrings(xml, "", EnvConfig(), name);
  Env probe(plain);
  probe.Reset(0);
  const double* tool = probe.data()->site_xpos + 3 * plain->site_id();
  const std::string at = FormatDoubles(std::vector<double>{tool[0], tool[1], tool[2] + 0.3}, ", ");
  const EnvConfig c = ParseEnvConfigYaml(
      "gravity_compensation: true\n"
      "cartesian: {workspace: {low: [-10, -10, -10], high: [10, 10, 10]}}\n"
      "scene:\n  objects:\n    - {name: ball, shape: sphere, size: [0.03], mass: 0.05,\n"
      "       region: {low: [" +
          at + "], high: [" + at + "]}}\n",
      "drop.yaml");
  auto arm = ArmModel::FromStrings(xml, "", c, name);
  Env env(arm);
  env.Reset(0);
  const int ball = arm->physics().objects[0].geom_id;
  const std::vector<double> hold = HoldStart(env);
  for (int k = 0; k < 50; ++k) {
    env.Step(ActionMode::kPosition, hold);
    const mjData* d = env.data();
    for (int i = 0; i < d->ncon; ++i) {
      const int other = d->contact[i].geom1 == ball   ? d->contact[i].geom2
                        : d->contact[i].geom2 == ball ? d->contact[i].geom1
                                                      : -1;
      if (other >= 0 && !arm->physics().scene_geom[other]) return true;
    }
  }
  return false;
}

TEST(SimScene, ObjectsMeetTheArmUnderDynamicAndPredefinedContacts) {
  // dynamic contacts (collision="all"): the test arm with its geoms made colliding
  EXPECT_TRUE(DroppedSphereTouchesTheArm(
      testing::TestArmXml("contype=\"0\" conaffinity=\"0\"", "contype=\"1\" conaffinity=\"1\""),
      "colliding_arm5.xml"));
  // ... and as shipped, its geoms colliding with nothing: the sphere passes through
  EXPECT_FALSE(DroppedSphereTouchesTheArm(testing::TestArmXml(), "env_arm5.xml"));
  // predefined contacts (urdf2mjcf's collision="predefined"): the scene's pairs
  const std::string paper = testing::SourcePath("mjcf/models/paper_arm5.xml");
  const std::string xml = testing::ReadText(paper);
  ASSERT_NE(xml.find("collision=\"predefined\""), std::string::npos);
  EXPECT_TRUE(DroppedSphereTouchesTheArm(xml, paper));
}

// reach's collision_free_targets counts the arm's contacts with itself, its base, the table and
// the obstacles, not the objects' (placed after the target is drawn): two objects composed on
// top of each other at qpos0 (drawn apart) give the targets of two apart
TEST(SimScene, CollisionFreeReachTargetsIgnoreTheObjects) {
  // the test arm with colliding links; its base stays out (link1's capsule reaches into it)
  std::string xml =
      testing::TestArmXml("contype=\"0\" conaffinity=\"0\"", "contype=\"1\" conaffinity=\"1\"");
  xml.replace(xml.find("<geom name=\"base\""), 17,
              "<geom name=\"base\" contype=\"0\" conaffinity=\"0\"");
  auto targets = [&](const std::string& second_region) {
    const EnvConfig c = ParseEnvConfigYaml(
        "task: {kind: reach, collision_free_targets: true}\nscene:\n  objects:\n"
        "    - {name: a, shape: sphere, size: [0.05], region: {low: [0.6, 0], high: [0.6, 0]}}\n"
        "    - {name: b, shape: sphere, size: [0.05], region: " +
            second_region + "}\n",
        "reach.yaml");
    auto arm = ArmModel::FromStrings(xml, "", c, "colliding_arm5.xml");
    Env env(arm);
    std::vector<double> out;
    for (uint64_t seed = 0; seed < 10; ++seed) {
      env.Reset(seed);
      out.insert(out.end(), env.target(), env.target() + 3);
    }
    return out;
  };
  // b composed (at qpos0, its region's centre) into a; its draws clear of a
  EXPECT_EQ(targets("{low: [0.5, 0], high: [0.8, 0]}"),     // overlapping at qpos0
            targets("{low: [-0.6, 0], high: [-0.6, 0]}"));  // apart
}

TEST(SimScene, ObjectsFallOntoTheTableAndRest) {
  auto arm = SceneArm();
  Env env(arm);
  env.Reset(3);
  const std::vector<double> hold = HoldStart(env);
  const auto& objects = arm->physics().objects;
  const double half[] = {0.025, 0.03, 0.04};
  // settle for 2 s, then measure over 1 s
  for (int k = 0; k < 100; ++k) env.Step(ActionMode::kPosition, hold);
  std::vector<double> before(3 * objects.size());
  for (size_t k = 0; k < objects.size(); ++k) {
    std::memcpy(&before[3 * k], env.data()->xpos + 3 * objects[k].body_id, 3 * sizeof(double));
  }
  const double t0 = env.data()->time;
  for (int k = 0; k < 50; ++k) {
    const StepResult r = env.Step(ActionMode::kPosition, hold);
    ASSERT_FALSE(r.diverged);
  }
  const double dt = env.data()->time - t0;
  for (size_t k = 0; k < objects.size(); ++k) {
    SCOPED_TRACE(objects[k].name);
    const double* p = env.data()->xpos + 3 * objects[k].body_id;
    double moved = 0;
    for (int a = 0; a < 3; ++a) moved += (p[a] - before[3 * k + a]) * (p[a] - before[3 * k + a]);
    const double creep = std::sqrt(moved) / dt;
    std::printf("  %s: rest height error %.3g mm, creep %.3g mm/s\n", objects[k].name.c_str(),
                1e3 * (p[2] - kTableHeight - half[k]), 1e3 * creep);
    EXPECT_NEAR(p[2], kTableHeight + half[k], kRestHeightTolerance);
    EXPECT_LT(creep, kCreepTolerance);
    // still on the table
    EXPECT_GT(p[0], 0.4);
    EXPECT_LT(p[0], 0.9);
    EXPECT_LT(std::abs(p[1]), 0.4);
  }
}

TEST(SimScene, ObservationFieldsMatchMjData) {
  auto arm = SceneArm();
  Env env(arm);
  // the objects thrown: a qvel option gives them velocities, so every field moves
  ResetOptions options;
  options.qvel.assign(arm->nv(), 0.0);
  for (const SceneBody& b : arm->physics().objects) {
    const double v[6] = {0.3, -0.2, 1.0, 2.0, -1.0, 3.0};
    std::copy(v, v + 6, options.qvel.begin() + b.dof_adr);
  }
  env.Reset(5, options);
  const std::vector<double> hold = HoldStart(env);
  for (int k = 0; k < 4; ++k) env.Step(ActionMode::kPosition, hold);
  const ObservationSpec& spec = arm->observation_spec();
  const std::vector<double> obs = env.Observe();
  const mjModel* m = arm->mj();
  // a fresh forward pass on a copy of the data: MuJoCo's own quantities
  DataPtr copy = MakeData(m);
  mj_copyData(copy.get(), m, env.data());
  mj_forward(m, copy.get());
  const mjData* d = copy.get();
  const auto& objects = arm->physics().objects;
  const int pos = spec.Find("object_pos")->offset, quat = spec.Find("object_quat")->offset;
  const int lin = spec.Find("object_linvel")->offset, ang = spec.Find("object_angvel")->offset;
  const int rel = spec.Find("object_rel_pos")->offset, ee = spec.Find("ee_pos")->offset;
  for (size_t k = 0; k < objects.size(); ++k) {
    SCOPED_TRACE(objects[k].name);
    const int b = objects[k].body_id;
    double vel[6];  // angular, linear at the body's origin, world frame
    mj_objectVelocity(m, d, mjOBJ_BODY, b, vel, 0);
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(obs[pos + 3 * k + a], d->xpos[3 * b + a], kFieldTolerance);
      EXPECT_NEAR(obs[pos + 3 * k + a], d->qpos[objects[k].qpos_adr + a], kFieldTolerance);
      EXPECT_NEAR(obs[lin + 3 * k + a], vel[3 + a], kVelocityTolerance);
      EXPECT_NEAR(obs[ang + 3 * k + a], vel[a], kVelocityTolerance);
      EXPECT_NEAR(obs[rel + 3 * k + a], d->xpos[3 * b + a] - obs[ee + a], kFieldTolerance);
    }
    for (int a = 0; a < 4; ++a) {
      EXPECT_NEAR(obs[quat + 4 * k + a], d->xquat[4 * b + a], kFieldTolerance);
    }
    // the angular velocity is not zero (so the frame change was tested)
    EXPECT_GT(std::abs(obs[ang + 3 * k]) + std::abs(obs[ang + 3 * k + 1]), 0.1);
  }
}

TEST(SimScene, PlacementsAreSeededInsideTheirRegionsAndApart) {
  auto arm = SceneArm();
  const EnvConfig& c = arm->config();
  const auto& objects = arm->physics().objects;
  Env a(arm), b(arm), other(arm);
  for (uint64_t seed = 0; seed < 20; ++seed) {
    a.Reset(seed);
    b.Reset(seed);
    other.Reset(seed + 100);
    EXPECT_TRUE(testing::Snap(a) == testing::Snap(b)) << seed;
    EXPECT_NE(a.data()->qpos[objects[0].qpos_adr], other.data()->qpos[objects[0].qpos_adr]);
    for (size_t k = 0; k < objects.size(); ++k) {
      const SceneObject& o = c.scene.objects[k];
      const double* q = a.data()->qpos + objects[k].qpos_adr;
      for (int ax = 0; ax < 3; ++ax) {
        EXPECT_GE(q[ax], o.low[ax]);
        EXPECT_LE(q[ax], o.high[ax]);
      }
      // yaw only: a unit quaternion about z within the yaw range
      EXPECT_EQ(q[4], 0.0);
      EXPECT_EQ(q[5], 0.0);
      const double yaw = 2 * std::atan2(q[6], q[3]);
      EXPECT_GE(yaw, o.yaw[0] - 1e-12);
      EXPECT_LE(yaw, o.yaw[1] + 1e-12);
    }
    // apart: MuJoCo finds no object in contact deeper than kPlacementOverlap
    DataPtr copy = MakeData(arm->mj());
    mj_copyData(copy.get(), arm->mj(), a.data());
    mj_kinematics(arm->mj(), copy.get());
    mj_collision(arm->mj(), copy.get());
    for (int i = 0; i < copy->ncon; ++i) {
      EXPECT_GE(copy->contact[i].dist, -kPlacementOverlap) << seed;
    }
  }
  // the same seed gives the same episode, bit for bit, through contacts
  const std::vector<double> hold = HoldStart(a);
  a.Reset(11);
  b.Reset(11);
  for (int k = 0; k < 60; ++k) {
    a.Step(ActionMode::kPosition, hold);
    b.Step(ActionMode::kPosition, hold);
  }
  EXPECT_TRUE(testing::Snap(a) == testing::Snap(b));
}

TEST(SimScene, ResetOptionsPlaceTheObjects) {
  auto arm = SceneArm();
  Env env(arm);
  ResetOptions options;
  options.objects = {0.6, 0.1, 0.5, 2,    0, 0,   0, 0.7, -0.1, 0.5, 1,
                     0,   0,   0,   0.55, 0, 0.6, 0, 0,   0,    3};
  env.Reset(1, options);
  const auto& objects = arm->physics().objects;
  const double* q = env.data()->qpos + objects[0].qpos_adr;
  EXPECT_EQ(q[0], 0.6);
  EXPECT_EQ(q[2], 0.5);
  EXPECT_EQ(q[3], 1.0);  // normalised
  EXPECT_EQ(env.data()->qpos[objects[2].qpos_adr + 6], 1.0);
  // wrong length, zero quaternion: refused, the env unchanged
  const testing::Snapshot before = testing::Snap(env);
  options.objects.pop_back();
  EXPECT_THROW(env.Reset(2, options), StatusError);
  options.objects.push_back(0);
  std::fill(options.objects.begin() + 3, options.objects.begin() + 7, 0.0);
  EXPECT_THROW(env.Reset(2, options), StatusError);
  EXPECT_TRUE(testing::Snap(env) == before);
}

// (env, seed, options) => the StatusError message of the reset ("" when it succeeds), the env
// unchanged when it fails
std::string ResetError(Env* env, uint64_t seed, const ResetOptions& options) {
  const testing::Snapshot before = testing::Snap(*env);
  try {
    env->Reset(seed, options);
  } catch (const StatusError& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(testing::Snap(*env) == before) << "a failed reset changed the env";
    return e.what();
  }
  return "";
}

// the reset's placement check is MuJoCo's collision detection after placing: given objects that
// overlap each other or the arm, or lie outside the workspace, and drawn ones that can never be
// clear, each fail the reset with one error naming the object and the option or field; the env
// is unchanged and the next good reset works
TEST(SimScene, ResetRefusesOverlappingPlacementsExactly) {
  auto arm = SceneArm();
  Env env(arm);
  env.Reset(1);
  const std::vector<double> hold = HoldStart(env);
  env.Step(ActionMode::kPosition, hold);
  ResetOptions options;
  // cube, ball, can: apart on the table, resting
  const std::vector<double> apart = {0.6, 0.1, 0.326, 1,    0,    0,     0, 0.7, -0.1, 0.331, 1,
                                     0,   0,   0,     0.55, -0.2, 0.341, 1, 0,   0,    0};
  options.objects = apart;
  EXPECT_EQ(ResetError(&env, 2, options), "");
  // the ball's centre 5.6 cm from the cube's: their bounding spheres (0.043 + 0.03 m) overlap,
  // the solids do not (the cube's face 2.5 cm from its centre, the ball's radius 3 cm): accepted,
  // as an exact check must
  options.objects[7] = 0.6;
  options.objects[8] = 0.1 + 0.056;
  options.objects[9] = 0.331;
  EXPECT_EQ(ResetError(&env, 2, options), "");
  // the ball 2 cm into the cube
  options.objects[8] = 0.1 + 0.035;
  EXPECT_EQ(ResetError(&env, 2, options)
                .rfind("reset: objects[0] ('cube') at [0.6, 0.1, 0.326] "
                       "overlaps the object 'ball' (",
                       0),
            0u)
      << ResetError(&env, 2, options);
  // a cube in the arm, which stands up at qpos0: the test arm's geoms collide with nothing (the
  // cube would pass through it), the same arm with colliding geoms refuses it
  options.objects = apart;
  options.objects[0] = 0;
  options.objects[1] = 0;
  options.objects[2] = 0.5;
  EXPECT_EQ(ResetError(&env, 2, options), "");
  auto colliding = ArmModel::FromStrings(
      testing::TestArmXml("contype=\"0\" conaffinity=\"0\"", "contype=\"1\" conaffinity=\"1\""),
      testing::ReadText(testing::kTestArmYaml), ParseEnvConfigYaml(kScene, "scene.yaml"),
      "colliding_arm5.xml");
  Env touching(colliding);
  touching.Reset(1);
  EXPECT_EQ(
      ResetError(&touching, 2, options)
          .rfind("reset: objects[0] ('cube') at [0, 0, 0.5] overlaps the arm's body 'link", 0),
      0u)
      << ResetError(&touching, 2, options);
  // outside the workspace
  options.objects = apart;
  options.objects[14] = 2;
  EXPECT_EQ(ResetError(&env, 2, options),
            "reset: objects[2] ('can') at [2, -0.2, 0.341] is outside the workspace "
            "[-1.1300000000000001, -1.1300000000000001, -1.1300000000000001] to "
            "[1.1300000000000001, 1.1300000000000001, 1.1300000000000001] (cartesian.workspace)");
  // the next good reset works, the same as on a fresh env
  options.objects = apart;
  Env fresh(arm);
  EXPECT_EQ(ResetError(&env, 3, options), "");
  fresh.Reset(3, options);
  EXPECT_TRUE(testing::Snap(env) == testing::Snap(fresh));

  // drawn: two objects whose regions are one point can never both be placed there (the load
  // check tests each region against the arm and the fixed geoms only)
  auto crowded = SceneArm(
      "scene:\n  objects:\n"
      "    - {name: a, shape: sphere, size: [0.05], region: {low: [0.6, 0], high: [0.6, 0]}}\n"
      "    - {name: b, shape: sphere, size: [0.05],\n"
      "       region: {low: [0.6, 0], high: [0.62, 0]}}\n");
  Env env2(crowded);
  // b within 2 cm of a: no draw is clear
  EXPECT_EQ(ResetError(&env2, 1, {})
                .rfind("scene.yaml:5: scene.objects[1].region: no placement of 'b' in 100 draws is "
                       "clear of the rest at reset (the last overlaps the object 'a', ",
                       0),
            0u)
      << ResetError(&env2, 1, {});
}

TEST(SimScene, BadInputIsOneErrorNamingFileLineAndField) {
  const std::string head = "scene:\n  objects:\n";
  const std::string region = "region: {low: [0.5, 0], high: [0.6, 0.1]}";
  const struct {
    std::string yaml, error;
  } cases[] = {
      {head + "    - {name: a, shape: cone, size: [1], " + region + "}\n",
       "scene.yaml:3: scene.objects[0].shape must be box, cylinder or sphere, got 'cone'"},
      {head + "    - {name: a, shape: box, size: [0.05, 0, 0.05], " + region + "}\n",
       "scene.yaml:3: scene.objects[0].size must be > 0, got 0"},
      {head + "    - {name: a, shape: sphere, size: [0.05], mass: -1, " + region + "}\n",
       "scene.yaml:3: scene.objects[0].mass must be > 0, got -1"},
      {head + "    - {name: a, shape: sphere, size: [0.05], density: 0, " + region + "}\n",
       "scene.yaml:3: scene.objects[0].density must be > 0, got 0"},
      {head + "    - {name: a, shape: sphere, size: [0.05], colour: red, " + region + "}\n",
       "scene.yaml:3: unknown key 'scene.objects[0].colour' (keys: name, shape, size, mass, "
       "density, friction, region)"},
      {head + "    - {name: a, shape: cylinder, size: [0.05], " + region + "}\n",
       "scene.yaml:3: scene.objects[0].size of a cylinder must be [radius, height]"},
      {"scene:\n  tables: {}\n",
       "scene.yaml:2: unknown key 'scene.tables' (keys: table, objects, "
       "obstacles)"},
      {"scene:\n  table: {size: [0.5, 0.5], height: -0.2, position: [0.6, 0]}\n",
       "scene.yaml:2: scene.table.height must be > 0, got -0.2"},
      {head + "    - {name: a, shape: sphere, size: [0.05], " + region + "}\n" +
           "    - {name: a, shape: sphere, size: [0.05], " + region + "}\n",
       "scene.yaml:4: scene.objects[1].name 'a' is used twice in the scene"},
      // outside the workspace (+-1.13 m, the test arm's reach radius)
      {head + "    - {name: a, shape: sphere, size: [0.05],\n"
              "       region: {low: [1.0, 0], high: [1.5, 0.1]}}\n",
       "scene.yaml:4: scene.objects[0].region [1, 0, 0.051000000000000004] to [1.5, 0.1, "
       "0.051000000000000004] is outside the "
       "workspace [-1.1300000000000001, -1.1300000000000001, -1.1300000000000001] to "
       "[1.1300000000000001, 1.1300000000000001, 1.1300000000000001] (cartesian.workspace; "
       "default +-the reach radius)"},
      // overlapping the arm, which stands straight up at qpos0
      {head + "    - {name: a, shape: box, size: [0.05, 0.05, 0.05],\n"
              "       region: {low: [-0.02, -0.02, 0.5], high: [0.02, 0.02, 0.5]}}\n",
       "scene.yaml:4: scene.objects[0].region: the object at [-0.02, -0.02, 0.5] overlaps the "
       "arm's body 'link2' at reset (arm at qpos0)"},
      {"scene:\n  obstacles:\n    - {name: wall, shape: box, size: [0.1, 0.1, 0.1], position: "
       "[0, 0, 0.75]}\n",
       "scene.yaml:3: scene.obstacles[0] overlaps the arm's body 'link3' at reset (arm at qpos0)"},
      {head + "    - {name: a, shape: sphere, size: [0.05],\n"
              "       region: {low: [0.3, 0], high: [0.5, 0]}}\n"
              "  table: {size: [0.4, 0.4], height: 0.3, position: [0.6, 0]}\n",
       "scene.yaml:4: scene.objects[0].region crosses the table's edge (give z to place it in the "
       "air)"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.yaml);
    EXPECT_EQ(LoadError(c.yaml), c.error);
  }
}

TEST(SimScene, FreeJointsOfUnactuatedBodiesAreAcceptedAndActuatedOnesRefused) {
  const std::string body =
      "<body name=\"ball\" pos=\"0.5 0 0.5\"><joint name=\"ball\" type=\"free\"/>"
      "<geom type=\"sphere\" size=\"0.05\"/></body>\n  </worldbody>";
  const std::string xml = testing::TestArmXml("</worldbody>", body);
  auto arm = ArmModel::FromStrings(xml, "", EnvConfig());
  EXPECT_EQ(arm->nq(), 12);
  EXPECT_EQ(arm->nv(), 11);
  EXPECT_EQ(arm->observation_spec().Find("qpos")->size, 12);
  Env env(arm);
  env.Reset(0);
  env.Step(ActionMode::kTorque, std::vector<double>(5, 0.0));
  // reset noise moves the arm's joints, never a free joint's 7 values (a unit quaternion stays
  // one)
  EnvConfig noisy;
  noisy.reset_noise = 0.3;
  auto noisy_arm = ArmModel::FromStrings(xml, "", noisy);
  Env noisy_env(noisy_arm);
  noisy_env.Reset(4);
  const mjModel* m = noisy_arm->mj();
  for (int i = 0; i < 7; ++i) EXPECT_EQ(noisy_env.data()->qpos[5 + i], m->qpos0[5 + i]) << i;
  EXPECT_NE(noisy_env.data()->qpos[0], m->qpos0[0]);
  // a motor on the free joint
  std::string bad = xml;
  bad.replace(bad.find("</actuator>"), 11, "<motor name=\"ball\" joint=\"ball\"/>\n  </actuator>");
  try {
    (void)ArmModel::FromStrings(bad, "", EnvConfig());
    FAIL() << "accepted an actuated free joint";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "model: actuator 'ball' drives the free joint 'ball'; free joints are for "
              "unactuated bodies");
  }
}

// MuJoCo 2.2's box-box collider on a cube at rest on a table, at a pose the paper arm's push
// reached (yaw 0.53 rad, 14 um into the table; scene.h): phantom contacts 0.23 to 0.84 m deep
constexpr char kRestingCubeXml[] = R"(<mujoco>
  <option timestep="0.001" integrator="Euler" cone="elliptic" impratio="10"/>
  <worldbody>
    <geom name="table" type="box" pos="0.950491375 0 0.06" size="0.449491375 0.40288275 0.06"
          friction="0.5" solref="0.005 1"/>
    <body name="cube">
      <freejoint/>
      <geom name="cube" type="box" size="0.075 0.075 0.075" mass="3.375" friction="0.5"
            solref="0.005 1"/>
    </body>
  </worldbody>
</mujoco>)";
constexpr double kRestingCubePose[7] = {
    1.2661797893537556,      0.10201980670886773,    0.19498633793199782, 0.9647745292469565,
    -7.9750602907316734e-17, 7.6848332708518716e-16, 0.26307813994384543};
// a contact this deep between the table and the 0.15 m cube is no contact (m)
constexpr double kPhantomDepth = 0.06;
// the cube at rest stays slower than this over a control period, m/s; one the phantoms throw
// leaves faster than kThrownSpeed
constexpr double kRestSpeed = 1e-2;
constexpr double kThrownSpeed = 1.0;

TEST(SimScene, PhantomBoxContactsAreDroppedAndTheRestingCubeStays) {
  ModelPtr m = LoadModelString(kRestingCubeXml, "resting_cube.xml");
  // (drop?) => the cube's speed after 40 substeps from the pose, m/s; the phantoms the first
  // substep had, and how many were dropped
  auto run = [&](bool drop, int* phantoms, int* dropped) {
    DataPtr d = MakeData(m.get());
    std::copy(kRestingCubePose, kRestingCubePose + 7, d->qpos);
    *phantoms = *dropped = 0;
    for (int s = 0; s < 40; ++s) {
      mj_step1(m.get(), d.get());
      if (s == 0) {
        for (int i = 0; i < d->ncon; ++i) *phantoms += d->contact[i].dist < -kPhantomDepth;
      }
      if (drop) *dropped += DropPhantomBoxContacts(m.get(), d.get());
      if (drop) {
        for (int i = 0; i < d->ncon; ++i) EXPECT_GT(d->contact[i].dist, -kPhantomDepth) << s;
      }
      mj_step2(m.get(), d.get());
    }
    return std::sqrt(d->qvel[0] * d->qvel[0] + d->qvel[1] * d->qvel[1] + d->qvel[2] * d->qvel[2]);
  };
  int phantoms = 0, dropped = 0;
  // MuJoCo alone: the collider's phantoms, and the solver throws the cube
  const double thrown = run(false, &phantoms, &dropped);
  EXPECT_GE(phantoms, 1);
  EXPECT_GT(thrown, kThrownSpeed);
  // dropped: the true manifold (4 corners) holds the cube where it is
  const double resting = run(true, &phantoms, &dropped);
  EXPECT_GE(dropped, phantoms);
  EXPECT_LT(resting, kRestSpeed);
  // no phantom: nothing changes (the same bits as mj_step1 alone), the cube square on the
  // table 0.1 mm in, and a true overlap however deep is none (the cube sunk 0.1 m in)
  for (double sunk : {1e-4, 0.1}) {
    SCOPED_TRACE(sunk);
    DataPtr a = MakeData(m.get()), b = MakeData(m.get());
    for (mjData* d : {a.get(), b.get()}) {
      d->qpos[0] = kRestingCubePose[0], d->qpos[1] = kRestingCubePose[1];
      d->qpos[2] = 0.12 + 0.075 - sunk;
    }
    mj_step1(m.get(), a.get());
    mj_step1(m.get(), b.get());
    ASSERT_GE(a->ncon, 4);
    for (int i = 0; i < a->ncon; ++i) {
      EXPECT_FALSE(IsPhantomBoxContact(m.get(), a.get(), a->contact[i])) << i;
      EXPECT_LT(a->contact[i].dist, sunk > 0.01 ? -0.01 : 0.0) << i;  // in, deep
    }
    EXPECT_EQ(DropPhantomBoxContacts(m.get(), b.get()), 0);
    mj_step2(m.get(), a.get());
    mj_step2(m.get(), b.get());
    for (int i = 0; i < m->nv; ++i) EXPECT_EQ(a->qvel[i], b->qvel[i]) << i;
  }
}

TEST(SimScene, WrittenScenesReadBackToThemselves) {
  const std::string once = WriteEnvConfigYaml(ParseEnvConfigYaml(kScene, "scene.yaml"));
  EXPECT_NE(once.find("scene:\n  table: {size: [0.5, 0.8], height: 0.3"), std::string::npos)
      << once;
  EXPECT_EQ(WriteEnvConfigYaml(ParseEnvConfigYaml(once, "written")), once);
  // the same model from the written text
  auto a = SceneArm(), b = SceneArm(once);
  EXPECT_EQ(a->model_hash(), b->model_hash());
}

}  // namespace
}  // namespace armenv::sim
