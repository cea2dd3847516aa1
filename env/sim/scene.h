// The scene: a table, objects on free joints and fixed obstacles, given in the env config and
// composed into the arm's MJCF at load time (docs/env.md "Scenes": never
// hand-edited into MJCF). MuJoCo 2.2 has no mjSpec, so the composition is at the XML level:
// the arm's MJCF text gets the scene's bodies appended to its worldbody, then MuJoCo compiles
// the whole.
//
//   scene:
//     table: {size: [0.6, 0.8], height: 0.4, position: [0.6, 0], friction: 1}
//                              # a block from the floor (z = 0) up to `height`, m; centre x, y
//     objects:
//       - name: cube           # bodies object_NAME, joint object_NAME (free), geom object_NAME
//         shape: box           # box | cylinder | sphere
//         size: [0.05, 0.05, 0.05]   # box: edge lengths x, y, z; cylinder: radius, height;
//                                    # sphere: radius (m, each > 0)
//         mass: 0.1            # kg (> 0); or density: kg/m^3 (> 0); neither: 1000 kg/m^3
//         friction: 1          # sliding friction (MuJoCo's torsional and rolling defaults)
//         region: {low: [0.5, -0.1], high: [0.7, 0.1], yaw: [-3.14, 3.14]}
//                              # the initial pose, drawn per episode: x, y (and z when three
//                              # values are given; else resting on the table, or on z = 0
//                              # off it, 1 mm above), yaw about z (rad, default [0, 0])
//     obstacles:
//       - {name: post, shape: cylinder, size: [0.03, 0.3], position: [0.4, 0.3, 0.55],
//          quat: [1, 0, 0, 0], friction: 1}   # fixed to the world
//
// Contacts (time constant 0.005 s, damping ratio 1): with the arm's MJCF on dynamic contacts
// (MuJoCo's default collision="all", or "dynamic") the scene's geoms have contype and
// conaffinity 1 and meet the arm's geoms by the arm's own bits (an arm whose geoms collide with
// nothing passes through the objects); under collision="predefined" (urdf2mjcf's) the scene adds
// explicit <pair>s: each object with every other object, the table, the obstacles and every
// named collision geom of the arm (contype or conaffinity not 0), and the table and obstacles
// with the arm's moving collision geoms.
// Bad input (an unknown key or shape, a size, mass or density <= 0, a region outside the
// workspace or overlapping the arm or another fixed body at reset) is one
// std::invalid_argument naming the file, the line and the field.
#pragma once

#include <mujoco/mujoco.h>
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace armenv::sim {

enum class SceneShape { kBox, kCylinder, kSphere };

// (shape) => "box" | "cylinder" | "sphere"
const char* SceneShapeName(SceneShape shape);

// what every scene solid has: a shape and its size (box: edge lengths x, y, z; cylinder: radius,
// height along z; sphere: radius; m), a sliding friction
struct SceneSolid {
  SceneShape shape = SceneShape::kBox;
  std::vector<double> size;
  double friction = 1.0;
};

struct SceneTable {
  bool given = false;
  double size[2] = {0, 0};      // edge lengths x, y, m
  double height = 0;            // its top's height above z = 0, m
  double position[2] = {0, 0};  // centre x, y, m
  double friction = 1.0;
  int line = 0;  // 1-based line of the `table` key in the config (0: set in code)
};

struct SceneObject {
  std::string name;
  SceneSolid solid;
  double mass = 0;     // kg; 0 = from the density
  double density = 0;  // kg/m^3; 0 = from the mass (both 0: 1000)
  // the initial pose region: position uniform in [low, high] (m, world frame), yaw uniform in
  // [yaw[0], yaw[1]] (rad); when !z_given the z of low and high is where the object rests (the
  // table's top, or z = 0 off the table, plus half its height and kSceneDropClearance)
  double low[3] = {0, 0, 0}, high[3] = {0, 0, 0};
  bool z_given = false;
  double yaw[2] = {0, 0};
  int line = 0;         // the entry's line
  int region_line = 0;  // the region's line
};

struct SceneObstacle {
  std::string name;
  SceneSolid solid;
  double position[3] = {0, 0, 0};  // m, world frame
  double quat[4] = {1, 0, 0, 0};   // w, x, y, z (normalised when composed)
  int line = 0;
};

struct SceneConfig {
  std::string source = "config";  // the config file, for messages
  SceneTable table;
  std::vector<SceneObject> objects;
  std::vector<SceneObstacle> obstacles;
  bool empty() const { return !table.given && objects.empty() && obstacles.empty(); }
};

// m an object's region starts above what it rests on (it drops onto it at the first steps)
inline constexpr double kSceneDropClearance = 0.001;

// (solid) => the radius of a sphere about its centre that holds it, m
double BoundingRadius(const SceneSolid& solid);
// (solid) => half its height along z when upright, m
double HalfHeight(const SceneSolid& solid);

// (source, the `scene:` node, out) => the scene read; throws std::invalid_argument
// "SOURCE:LINE: scene.FIELD ..." for unknown keys, unknown shapes, sizes, masses or densities
// <= 0, and malformed values. Resting heights are resolved here (the table is known).
void ReadSceneYaml(const std::string& source, const YAML::Node& node, SceneConfig* out);
// (scene) => YAML lines "scene:\n..." that ReadSceneYaml reads back to it; "" when empty
std::string WriteSceneYaml(const SceneConfig& scene);

// (arm MJCF text, the arm compiled from it, scene, the MJCF's name) => the MJCF text with the
// scene appended to its worldbody and its contact pairs to its contact section. Throws
// std::invalid_argument for a name the arm already uses or XML it cannot read.
std::string ComposeSceneXml(const std::string& xml, const mjModel* arm, const SceneConfig& scene,
                            const std::string& xml_name);

// MuJoCo 2.2's box-box collider returns phantom contacts for boxes resting face to face: beside
// the true manifold (depths of micrometres), points as deep as a box is wide, outside both
// boxes (google-deepmind/mujoco#3476 reports the same in 3.x; here a cube at rest on the
// table got three at 0.23 to 0.84 m). The solver answers them by throwing the cube at 10 m/s,
// and the reset's placement check took them for overlaps.
// (model, data with the kinematics current, contact) => whether it is such a phantom: between
// two boxes and deeper, by more than kPhantomSlack, than the two boxes overlap along the
// contact's own normal (their projections' common length: no true contact between them is
// deeper along its normal, a box sunk into another included)
bool IsPhantomBoxContact(const mjModel* m, const mjData* d, const mjContact& c);
// m: a box-box contact deeper than the boxes' overlap by more than this is a phantom (the
// issue's penetration bound, far above rounding and far below the phantoms' depths)
constexpr double kPhantomSlack = 1e-3;
// (model, data after mj_step1) => every phantom box contact removed, and the constraints
// rebuilt from the rest (mj_makeConstraint, mj_projectConstraint, mj_referenceConstraint:
// nothing else mj_step1 computes depends on the contacts); returns how many were removed (0:
// the data is untouched). No allocation.
int DropPhantomBoxContacts(const mjModel* m, mjData* d);

}  // namespace armenv::sim
