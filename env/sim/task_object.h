// What the object tasks share (push, pick_place, lift: task_push.cc, task_pick_place.cc,
// task_lift.cc): a goal for the scene's object, Fetch's goal-env reward on it, the start pose
// of the arm, and a table and object sized to the arm.
//
// The goal (Gymnasium-Robotics' goal-env convention, Task::goal): achieved "object_pos", the
// object's position (3, m, world), desired "target", the goal (3, m, world); the reward is
// GoalRewardValue of exactly those observed values: sparse (the key `reward: sparse`, the
// default, Fetch's: 0 within success_threshold, else -1) or dense (-distance). Success is
// GoalDistance < success_threshold after a step; it ends the episode only with
// terminate_on_success (off by default: Fetch's episodes run their 50 steps and report success
// at the end).
//
// The episode's start (Task::StartEpisode, right after the scene placed the object in its
// region, or where a reset option put it): the arm's actuated joints at the task's start pose
// (the tool above the middle of the object's region, start_height above the object, pointing
// down: the site's z axis along -z world; computed once by damped least squares at load),
// unless the reset gave qpos; then the goal, unless the reset gave it (target_x, _y, _z):
//   push        x, y uniform in the object's region, drawn again (at most kMaxGoalDraws times)
//               until it is at least goal_min_distance from the object; z the object's;
//   pick_place  the same, and with probability air_probability lifted by a height uniform in
//               [0, goal_height] (Fetch's convention);
//   lift        the object's start raised by lift_height.
// Defaults that depend on the object are its height h (box: z edge, cylinder: height, sphere:
// diameter): success_threshold h (a 5 cm cube: Fetch's 0.05 m), goal_min_distance 2 h,
// goal_height 4 h, lift_height 2 h, start_height 2.5 h.
//
// The scene: exactly one object (the task's); a config without a scene gets one fitted to the
// arm (FitObjectScene: a table and a cube sized to the arm and its gripper). Bad input (a
// scene without its one object, a value out of range, a start pose the arm cannot reach or
// that touches the scene) is one std::invalid_argument naming the file, line and key.
#pragma once

#include <string>

#include "env/sim/task.h"

namespace armenv::sim {

enum class ObjectTaskKind { kPush, kPickPlace, kLift };

// goal draws per episode at most (then the last one is kept)
inline constexpr int kMaxGoalDraws = 100;

// the object tasks' keys, null-terminated, for their TaskDefs
extern const char* const kPushKeys[];
extern const char* const kPickPlaceKeys[];
extern const char* const kLiftKeys[];

// (kind, config) => nothing; reads and checks the task's keys, throwing
// "SOURCE:LINE: task.KEY ..."
void CheckObjectTask(ObjectTaskKind kind, const TaskConfig& config);
// (kind, config, physics) => the task; throws std::invalid_argument (see above)
std::unique_ptr<const Task> MakeObjectTask(ObjectTaskKind kind, const TaskConfig& config,
                                           const ArmPhysics& physics);
// (kind, config) => the task's keys given, as YAML lines
std::string WriteObjectTask(ObjectTaskKind kind, const TaskConfig& config);
// (config) => the recommended settings of an object task: 25 Hz control, episodes sized to
// the arm by FitObjectScene (max_episode_steps 0 until then: Fetch's 50 steps on a desk-size
// arm, longer by the square root of the arm's length: the paper arm's 100), gravity
// compensation, the position modes holding the tool's orientation
void RecommendObjectTask(EnvConfig* config);
// (config, the arm compiled alone, its MJCF's name) => a table and one cube sized to the arm
// when the config has no scene, and max_episode_steps 0 (RecommendObjectTask's) sized to it
// (TaskDef::fit); see docs/env.md "Tasks"
void FitObjectScene(EnvConfig* config, const mjModel* arm, const std::string& xml_name);

}  // namespace armenv::sim
