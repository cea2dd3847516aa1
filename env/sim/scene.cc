#include "env/sim/scene.h"

#include <tinyxml2.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

#include "base/io/text_io.h"
#include "mjcf/model/distribution.h"

namespace armenv::sim {

namespace {

using model::YamlFail;
using model::YamlNumber;

// MuJoCo's default torsional and rolling friction, written with the sliding one
constexpr double kTorsionalFriction = 0.005;
constexpr double kRollingFriction = 0.0001;
// the scene's contacts' time constant, s (damping ratio 1): MuJoCo's default 0.02 s lets a 5 cm
// cube sink 0.2 mm into the table and a cylinder, which MuJoCo 2.2 meets a box with at one
// contact point, 1.1 mm, creeping 0.19 mm/s; at 0.005 s they sink 0.007 and 0.08 mm and creep
// under 0.005 mm/s (SimScene.ObjectsFallOntoTheTableAndRest). MuJoCo's refsafe keeps it at
// least twice the timestep.
constexpr double kContactTimeconst = 0.005;
// density of an object given neither mass nor density, kg/m^3 (water; MuJoCo's default)
constexpr double kDefaultDensity = 1000;

// (source, node, key) => a number > 0
double Positive(const std::string& source, const YAML::Node& node, const std::string& key) {
  const double v = YamlNumber(source, node, key);
  if (!(v > 0)) YamlFail(source, node, key + " must be > 0, got " + FormatDouble(v));
  return v;
}

// (source, node, key, sizes allowed) => a list of numbers of one of those sizes
std::vector<double> Numbers(const std::string& source, const YAML::Node& node,
                            const std::string& key, std::initializer_list<size_t> sizes) {
  bool ok = node.IsSequence();
  if (ok) ok = std::find(sizes.begin(), sizes.end(), node.size()) != sizes.end();
  if (!ok) {
    std::string counts;
    for (size_t n : sizes) counts += (counts.empty() ? "" : " or ") + std::to_string(n);
    YamlFail(source, node, key + " must be a list of " + counts + " numbers");
  }
  std::vector<double> out;
  for (const auto& x : node) out.push_back(YamlNumber(source, x, key));
  return out;
}

std::string Text(const std::string& source, const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) YamlFail(source, node, key + " must be a string");
  return node.Scalar();
}

// a scene name: letters, digits and '_' (it becomes part of MJCF names)
std::string Name(const std::string& source, const YAML::Node& node, const std::string& key) {
  const std::string name = Text(source, node, key);
  bool ok = !name.empty();
  for (char c : name) ok &= std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  if (!ok) YamlFail(source, node, key + " must be letters, digits and '_', got '" + name + "'");
  return name;
}

SceneShape Shape(const std::string& source, const YAML::Node& node, const std::string& key) {
  const std::string s = Text(source, node, key);
  for (SceneShape shape : {SceneShape::kBox, SceneShape::kCylinder, SceneShape::kSphere}) {
    if (s == SceneShapeName(shape)) return shape;
  }
  YamlFail(source, node, key + " must be box, cylinder or sphere, got '" + s + "'");
}

size_t SizeCount(SceneShape shape) {
  return shape == SceneShape::kBox ? 3 : shape == SceneShape::kCylinder ? 2 : 1;
}

// (source, entry node, key prefix, out) => shape, size and friction of an object or obstacle
void ReadSolid(const std::string& source, const YAML::Node& entry, const std::string& key,
               SceneSolid* out) {
  if (!entry["shape"]) YamlFail(source, entry, key + ".shape is missing (box, cylinder or sphere)");
  if (!entry["size"]) YamlFail(source, entry, key + ".size is missing");
  out->shape = Shape(source, entry["shape"], key + ".shape");
  const size_t n = SizeCount(out->shape);
  const YAML::Node size = entry["size"];
  const std::string what = key + ".size";
  if (!size.IsSequence() || size.size() != n) {
    const char* layout = out->shape == SceneShape::kBox        ? "[x, y, z] edge lengths"
                         : out->shape == SceneShape::kCylinder ? "[radius, height]"
                                                               : "[radius]";
    YamlFail(source, size, what + " of a " + SceneShapeName(out->shape) + " must be " + layout);
  }
  out->size.clear();
  for (const auto& x : size) out->size.push_back(Positive(source, x, what));
  if (entry["friction"]) {
    out->friction = YamlNumber(source, entry["friction"], key + ".friction");
    if (out->friction < 0) {
      YamlFail(source, entry["friction"], key + ".friction must be >= 0");
    }
  }
}

// (source, map, allowed keys, key prefix) => an unknown key is an error
void CheckKeys(const std::string& source, const YAML::Node& node,
               std::initializer_list<const char*> keys, const std::string& prefix) {
  if (!node.IsMap()) YamlFail(source, node, prefix + " must be a map");
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    bool known = false;
    for (const char* k : keys) known |= key == k;
    if (!known) {
      std::string list;
      for (const char* k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
      YamlFail(source, it->first, "unknown key '" + prefix + "." + key + "' (keys: " + list + ")");
    }
  }
}

void ReadTable(const std::string& source, const YAML::Node& node, SceneTable* t) {
  CheckKeys(source, node, {"size", "height", "position", "friction"}, "scene.table");
  if (!node["size"] || !node["height"]) {
    YamlFail(source, node, "scene.table needs size: [x, y] and height");
  }
  t->given = true;
  t->line = node.Mark().line + 1;
  const auto size = Numbers(source, node["size"], "scene.table.size", {2});
  for (int i = 0; i < 2; ++i) {
    if (!(size[i] > 0)) YamlFail(source, node["size"], "scene.table.size must be > 0");
    t->size[i] = size[i];
  }
  t->height = Positive(source, node["height"], "scene.table.height");
  if (node["position"]) {
    const auto p = Numbers(source, node["position"], "scene.table.position", {2});
    t->position[0] = p[0];
    t->position[1] = p[1];
  }
  if (node["friction"]) {
    t->friction = YamlNumber(source, node["friction"], "scene.table.friction");
    if (t->friction < 0) YamlFail(source, node["friction"], "scene.table.friction must be >= 0");
  }
}

void ReadObject(const std::string& source, const YAML::Node& node, const std::string& key,
                SceneObject* o) {
  CheckKeys(source, node, {"name", "shape", "size", "mass", "density", "friction", "region"}, key);
  o->line = node.Mark().line + 1;
  if (!node["name"]) YamlFail(source, node, key + ".name is missing");
  o->name = Name(source, node["name"], key + ".name");
  ReadSolid(source, node, key, &o->solid);
  if (node["mass"] && node["density"]) {
    YamlFail(source, node["density"], key + ": give mass or density, not both");
  }
  if (node["mass"]) o->mass = Positive(source, node["mass"], key + ".mass");
  if (node["density"]) o->density = Positive(source, node["density"], key + ".density");
  if (!node["region"]) {
    YamlFail(source, node, key + ".region is missing ({low: [x, y], high: [x, y]})");
  }
  const YAML::Node r = node["region"];
  CheckKeys(source, r, {"low", "high", "yaw"}, key + ".region");
  o->region_line = r.Mark().line + 1;
  if (!r["low"] || !r["high"]) YamlFail(source, r, key + ".region needs low and high");
  const auto low = Numbers(source, r["low"], key + ".region.low", {2, 3});
  const auto high = Numbers(source, r["high"], key + ".region.high", {2, 3});
  if (low.size() != high.size()) {
    YamlFail(source, r["high"], key + ".region: low and high must have the same length");
  }
  o->z_given = low.size() == 3;
  for (size_t i = 0; i < low.size(); ++i) {
    if (!(low[i] <= high[i])) {
      YamlFail(source, r, key + ".region: low must not be above high on any axis");
    }
    o->low[i] = low[i];
    o->high[i] = high[i];
  }
  if (r["yaw"]) {
    const auto yaw = Numbers(source, r["yaw"], key + ".region.yaw", {2});
    if (!(yaw[0] <= yaw[1])) YamlFail(source, r["yaw"], key + ".region.yaw: low above high");
    o->yaw[0] = yaw[0];
    o->yaw[1] = yaw[1];
  }
}

void ReadObstacle(const std::string& source, const YAML::Node& node, const std::string& key,
                  SceneObstacle* o) {
  CheckKeys(source, node, {"name", "shape", "size", "position", "quat", "friction"}, key);
  o->line = node.Mark().line + 1;
  if (!node["name"]) YamlFail(source, node, key + ".name is missing");
  o->name = Name(source, node["name"], key + ".name");
  ReadSolid(source, node, key, &o->solid);
  if (!node["position"]) YamlFail(source, node, key + ".position is missing");
  const auto p = Numbers(source, node["position"], key + ".position", {3});
  std::copy(p.begin(), p.end(), o->position);
  if (node["quat"]) {
    const auto q = Numbers(source, node["quat"], key + ".quat", {4});
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(norm > 1e-9)) YamlFail(source, node["quat"], key + ".quat must not be zero");
    for (int i = 0; i < 4; ++i) o->quat[i] = q[i] / norm;
  }
}

// (scene) => each object's resting z where its region has none: on the table when the region
// lies on its top, on z = 0 when it lies off the table; a region across the edge is an error
void ResolveRestingHeights(SceneConfig* scene) {
  const SceneTable& t = scene->table;
  for (size_t i = 0; i < scene->objects.size(); ++i) {
    SceneObject& o = scene->objects[i];
    if (o.z_given) continue;
    double floor = 0;
    if (t.given) {
      bool inside = true, outside = false;
      for (int a = 0; a < 2; ++a) {
        const double lo = t.position[a] - t.size[a] / 2, hi = t.position[a] + t.size[a] / 2;
        inside &= o.low[a] >= lo && o.high[a] <= hi;
        outside |= o.high[a] < lo || o.low[a] > hi;
      }
      if (!inside && !outside) {
        throw std::invalid_argument(scene->source + ":" + std::to_string(o.region_line) +
                                    ": scene.objects[" + std::to_string(i) +
                                    "].region crosses the table's edge (give z to place it "
                                    "in the air)");
      }
      if (inside) floor = t.height;
    }
    o.low[2] = o.high[2] = floor + HalfHeight(o.solid) + kSceneDropClearance;
  }
}

std::string Point(const double* v, int n) { return "[" + FormatDoubles(v, n, ", ") + "]"; }

// ---- XML

void SetNumbers(tinyxml2::XMLElement* e, const char* attribute, const std::vector<double>& v) {
  e->SetAttribute(attribute, FormatDoubles(v, " ").c_str());
}

// (solid) => MuJoCo's geom size (half sizes; a cylinder's radius and half height)
std::vector<double> GeomSize(const SceneSolid& s) {
  switch (s.shape) {
    case SceneShape::kBox:
      return {s.size[0] / 2, s.size[1] / 2, s.size[2] / 2};
    case SceneShape::kCylinder:
      return {s.size[0], s.size[1] / 2};
    case SceneShape::kSphere:
      break;
  }
  return {s.size[0]};
}

// (parent, geom name, solid, rgba, dynamic contacts) => a geom with every attribute a default
// class could set written out; contype and conaffinity 1 for dynamic contacts, else 0 (the
// contacts come from the pairs)
tinyxml2::XMLElement* AddGeom(tinyxml2::XMLElement* parent, const std::string& name,
                              const SceneSolid& s, const char* rgba, bool dynamic) {
  tinyxml2::XMLElement* g = parent->InsertNewChildElement("geom");
  g->SetAttribute("name", name.c_str());
  g->SetAttribute("type", SceneShapeName(s.shape));
  SetNumbers(g, "size", GeomSize(s));
  g->SetAttribute("contype", dynamic ? 1 : 0);
  g->SetAttribute("conaffinity", dynamic ? 1 : 0);
  SetNumbers(g, "solref", {kContactTimeconst, 1});
  SetNumbers(g, "solimp", {0.9, 0.95, 0.001});  // MuJoCo's default
  g->SetAttribute("solmix", 1);
  g->SetAttribute("priority", 0);
  g->SetAttribute("condim", 3);
  g->SetAttribute("group", 0);
  g->SetAttribute("margin", 0);
  g->SetAttribute("gap", 0);
  SetNumbers(g, "friction", {s.friction, kTorsionalFriction, kRollingFriction});
  g->SetAttribute("rgba", rgba);
  return g;
}

// (solid, mass) => principal moments of inertia about the centre, kg m^2 (uniform solids)
std::vector<double> Inertia(const SceneSolid& s, double m) {
  switch (s.shape) {
    case SceneShape::kBox: {
      const double x = s.size[0], y = s.size[1], z = s.size[2];
      return {m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12};
    }
    case SceneShape::kCylinder: {
      const double r = s.size[0], h = s.size[1];
      const double side = m * (3 * r * r + h * h) / 12;
      return {side, side, m * r * r / 2};
    }
    case SceneShape::kSphere:
      break;
  }
  const double r = s.size[0];
  return {0.4 * m * r * r, 0.4 * m * r * r, 0.4 * m * r * r};
}

double Volume(const SceneSolid& s) {
  switch (s.shape) {
    case SceneShape::kBox:
      return s.size[0] * s.size[1] * s.size[2];
    case SceneShape::kCylinder:
      return M_PI * s.size[0] * s.size[0] * s.size[1];
    case SceneShape::kSphere:
      break;
  }
  return 4.0 / 3.0 * M_PI * s.size[0] * s.size[0] * s.size[0];
}

}  // namespace

const char* SceneShapeName(SceneShape shape) {
  switch (shape) {
    case SceneShape::kCylinder:
      return "cylinder";
    case SceneShape::kSphere:
      return "sphere";
    case SceneShape::kBox:
      break;
  }
  return "box";
}

double BoundingRadius(const SceneSolid& s) {
  switch (s.shape) {
    case SceneShape::kBox:
      return 0.5 * std::sqrt(s.size[0] * s.size[0] + s.size[1] * s.size[1] + s.size[2] * s.size[2]);
    case SceneShape::kCylinder:
      return std::sqrt(s.size[0] * s.size[0] + s.size[1] * s.size[1] / 4);
    case SceneShape::kSphere:
      break;
  }
  return s.size[0];
}

double HalfHeight(const SceneSolid& s) {
  switch (s.shape) {
    case SceneShape::kBox:
      return s.size[2] / 2;
    case SceneShape::kCylinder:
      return s.size[1] / 2;
    case SceneShape::kSphere:
      break;
  }
  return s.size[0];
}

void ReadSceneYaml(const std::string& source, const YAML::Node& node, SceneConfig* out) {
  *out = SceneConfig();
  out->source = source;
  CheckKeys(source, node, {"table", "objects", "obstacles"}, "scene");
  if (node["table"]) ReadTable(source, node["table"], &out->table);
  std::vector<std::string> names;
  // (node, entry key) => the name is new among objects and obstacles
  auto unique = [&](const std::string& name, const YAML::Node& entry, const std::string& key) {
    if (std::find(names.begin(), names.end(), name) != names.end()) {
      YamlFail(source, entry["name"], key + ".name '" + name + "' is used twice in the scene");
    }
    names.push_back(name);
  };
  if (node["objects"]) {
    const YAML::Node list = node["objects"];
    if (!list.IsSequence()) YamlFail(source, list, "scene.objects must be a list");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string key = "scene.objects[" + std::to_string(i) + "]";
      SceneObject o;
      ReadObject(source, list[i], key, &o);
      unique(o.name, list[i], key);
      out->objects.push_back(o);
    }
  }
  if (node["obstacles"]) {
    const YAML::Node list = node["obstacles"];
    if (!list.IsSequence()) YamlFail(source, list, "scene.obstacles must be a list");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string key = "scene.obstacles[" + std::to_string(i) + "]";
      SceneObstacle o;
      ReadObstacle(source, list[i], key, &o);
      unique(o.name, list[i], key);
      out->obstacles.push_back(o);
    }
  }
  ResolveRestingHeights(out);
}

std::string WriteSceneYaml(const SceneConfig& scene) {
  if (scene.empty()) return "";
  std::string out = "scene:\n";
  const SceneTable& t = scene.table;
  if (t.given) {
    out += "  table: {size: " + Point(t.size, 2) + ", height: " + FormatDouble(t.height) +
           ", position: " + Point(t.position, 2) + ", friction: " + FormatDouble(t.friction) +
           "}\n";
  }
  auto solid = [](const SceneSolid& s) {
    return std::string("shape: ") + SceneShapeName(s.shape) + ", size: [" +
           FormatDoubles(s.size, ", ") + "], friction: " + FormatDouble(s.friction);
  };
  if (!scene.objects.empty()) out += "  objects:\n";
  for (const SceneObject& o : scene.objects) {
    const int n = o.z_given ? 3 : 2;
    out += "    - {name: " + o.name + ", " + solid(o.solid);
    if (o.mass > 0) out += ", mass: " + FormatDouble(o.mass);
    if (o.density > 0) out += ", density: " + FormatDouble(o.density);
    out += ", region: {low: " + Point(o.low, n) + ", high: " + Point(o.high, n) +
           ", yaw: " + Point(o.yaw, 2) + "}}\n";
  }
  if (!scene.obstacles.empty()) out += "  obstacles:\n";
  for (const SceneObstacle& o : scene.obstacles) {
    out += "    - {name: " + o.name + ", " + solid(o.solid) +
           ", position: " + Point(o.position, 3) + ", quat: " + Point(o.quat, 4) + "}\n";
  }
  return out;
}

std::string ComposeSceneXml(const std::string& xml, const mjModel* arm, const SceneConfig& scene,
                            const std::string& xml_name) {
  using tinyxml2::XMLElement;
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS) {
    throw std::invalid_argument(
        xml_name + ": cannot read the MJCF to add the scene: " + std::string(doc.ErrorStr()));
  }
  XMLElement* root = doc.FirstChildElement("mujoco");
  if (!root) throw std::invalid_argument(xml_name + ": no <mujoco> element");
  XMLElement* world = root->FirstChildElement("worldbody");
  if (!world) world = root->InsertNewChildElement("worldbody");
  // the arm's contacts: dynamic (MuJoCo's default, collision="all" or "dynamic": the scene's
  // geoms collide through contype and conaffinity 1, meeting the arm's collision geoms by their
  // own bits) or predefined only (the converter's collision="predefined": the scene adds its
  // pairs)
  const bool dynamic = arm->opt.collision != mjCOL_PAIR;

  // every name the scene adds must be new to the arm
  auto fresh = [&](int type, const std::string& name, int line) {
    if (mj_name2id(arm, type, name.c_str()) >= 0) {
      throw std::invalid_argument(scene.source + ":" + std::to_string(line) + ": scene: '" + name +
                                  "' is already a name in " + xml_name);
    }
  };

  // the scene's geoms by kind, for the pairs: name, contact parameters, fixed to the world
  struct PairGeom {
    std::string name;
    bool fixed = false;
    int priority = 0, condim = 3;
    double friction[3] = {1, kTorsionalFriction, kRollingFriction};
    double solref[2] = {kContactTimeconst, 1};
    double solimp[3] = {0.9, 0.95, 0.001};  // MuJoCo's default
    double solmix = 1, margin = 0, gap = 0;
  };
  // (name, friction, fixed) => a scene geom's parameters (AddGeom's)
  auto scene_geom = [](const std::string& name, double friction, bool is_fixed) {
    PairGeom p;
    p.name = name;
    p.fixed = is_fixed;
    p.friction[0] = friction;
    return p;
  };
  std::vector<PairGeom> fixed, objects;
  if (scene.table.given) {
    const SceneTable& t = scene.table;
    fresh(mjOBJ_GEOM, "scene_table", t.line);
    SceneSolid top{SceneShape::kBox, {t.size[0], t.size[1], t.height}, t.friction};
    XMLElement* g = AddGeom(world, "scene_table", top, "0.55 0.45 0.35 1", dynamic);
    SetNumbers(g, "pos", {t.position[0], t.position[1], t.height / 2});
    fixed.push_back(scene_geom("scene_table", t.friction, true));
  }
  for (const SceneObstacle& o : scene.obstacles) {
    const std::string name = "scene_obstacle_" + o.name;
    fresh(mjOBJ_GEOM, name, o.line);
    XMLElement* g = AddGeom(world, name, o.solid, "0.4 0.4 0.45 1", dynamic);
    SetNumbers(g, "pos", {o.position[0], o.position[1], o.position[2]});
    SetNumbers(g, "quat", {o.quat[0], o.quat[1], o.quat[2], o.quat[3]});
    fixed.push_back(scene_geom(name, o.solid.friction, true));
  }
  for (const SceneObject& o : scene.objects) {
    const std::string name = "object_" + o.name;
    fresh(mjOBJ_BODY, name, o.line);
    fresh(mjOBJ_JOINT, name, o.line);
    fresh(mjOBJ_GEOM, name, o.line);
    XMLElement* body = world->InsertNewChildElement("body");
    body->SetAttribute("name", name.c_str());
    SetNumbers(
        body, "pos",
        {(o.low[0] + o.high[0]) / 2, (o.low[1] + o.high[1]) / 2, (o.low[2] + o.high[2]) / 2});
    // a free joint with nothing of the arm's joint defaults (damping, armature, ...)
    XMLElement* joint = body->InsertNewChildElement("joint");
    joint->SetAttribute("name", name.c_str());
    joint->SetAttribute("type", "free");
    joint->SetAttribute("damping", 0);
    joint->SetAttribute("armature", 0);
    joint->SetAttribute("stiffness", 0);
    joint->SetAttribute("frictionloss", 0);
    // the inertia written out: the arm's compiler may not take it from geoms
    const double mass =
        o.mass > 0 ? o.mass : (o.density > 0 ? o.density : kDefaultDensity) * Volume(o.solid);
    XMLElement* inertial = body->InsertNewChildElement("inertial");
    inertial->SetAttribute("pos", "0 0 0");
    SetNumbers(inertial, "mass", {mass});
    SetNumbers(inertial, "diaginertia", Inertia(o.solid, mass));
    AddGeom(body, name, o.solid, "0.2 0.6 0.3 1", dynamic);
    objects.push_back(scene_geom(name, o.solid.friction, false));
  }

  if (dynamic) {
    tinyxml2::XMLPrinter printer;
    doc.Print(&printer);
    return printer.CStr();
  }
  XMLElement* contact = root->FirstChildElement("contact");
  if (!contact) contact = root->InsertNewChildElement("contact");
  // the arm's collision geoms: named, contype or conaffinity set
  std::vector<PairGeom> arm_geoms;
  for (int g = 0; g < arm->ngeom; ++g) {
    const char* name = mj_id2name(arm, mjOBJ_GEOM, g);
    if (!name || (arm->geom_contype[g] == 0 && arm->geom_conaffinity[g] == 0)) continue;
    PairGeom a;
    a.name = name;
    a.fixed = arm->body_weldid[arm->geom_bodyid[g]] == 0;
    a.priority = arm->geom_priority[g];
    a.condim = arm->geom_condim[g];
    std::copy_n(arm->geom_friction + 3 * g, 3, a.friction);
    std::copy_n(arm->geom_solref + mjNREF * g, 2, a.solref);
    std::copy_n(arm->geom_solimp + mjNIMP * g, 3, a.solimp);
    a.solmix = arm->geom_solmix[g];
    a.margin = arm->geom_margin[g];
    a.gap = arm->geom_gap[g];
    arm_geoms.push_back(a);
  }
  // pairs: each object with everything; fixed scene geoms with the arm's moving geoms. Their
  // parameters are those MuJoCo 2.2 gives the same two geoms colliding dynamically
  // (mj_contactParam): the higher priority geom's when the priorities differ (a gripper's pads,
  // docs/env.md "Grasp physics"), else the larger condim and frictions and solref and solimp mixed
  // by solmix; margin and gap the larger
  auto pair = [&](const PairGeom& a, const PairGeom& b) {
    XMLElement* p = contact->InsertNewChildElement("pair");
    p->SetAttribute("geom1", a.name.c_str());
    p->SetAttribute("geom2", b.name.c_str());
    int condim = 0;
    double friction[3], solref[2], solimp[3];
    if (a.priority != b.priority) {
      const PairGeom& w = a.priority > b.priority ? a : b;
      condim = w.condim;
      std::copy_n(w.friction, 3, friction);
      std::copy_n(w.solref, 2, solref);
      std::copy_n(w.solimp, 3, solimp);
    } else {
      condim = std::max(a.condim, b.condim);
      for (int i = 0; i < 3; ++i) friction[i] = std::max(a.friction[i], b.friction[i]);
      const double mix = a.solmix < mjMINVAL && b.solmix < mjMINVAL ? 0.5
                         : a.solmix < mjMINVAL                      ? 0.0
                         : b.solmix < mjMINVAL                      ? 1.0
                                               : a.solmix / (a.solmix + b.solmix);
      for (int i = 0; i < 2; ++i) solref[i] = mix * a.solref[i] + (1 - mix) * b.solref[i];
      for (int i = 0; i < 3; ++i) solimp[i] = mix * a.solimp[i] + (1 - mix) * b.solimp[i];
    }
    p->SetAttribute("condim", condim);
    SetNumbers(p, "solref", {solref[0], solref[1]});
    SetNumbers(p, "solimp", {solimp[0], solimp[1], solimp[2]});
    SetNumbers(p, "friction", {friction[0], friction[0], friction[1], friction[2], friction[2]});
    SetNumbers(p, "margin", {std::max(a.margin, b.margin)});
    SetNumbers(p, "gap", {std::max(a.gap, b.gap)});
  };
  for (size_t i = 0; i < objects.size(); ++i) {
    for (size_t j = i + 1; j < objects.size(); ++j) pair(objects[i], objects[j]);
    for (const PairGeom& f : fixed) pair(objects[i], f);
    for (const PairGeom& a : arm_geoms) pair(objects[i], a);
  }
  for (const PairGeom& f : fixed) {
    for (const PairGeom& a : arm_geoms) {
      if (!a.fixed) pair(f, a);
    }
  }
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return printer.CStr();
}

bool IsPhantomBoxContact(const mjModel* m, const mjData* d, const mjContact& c) {
  if (m->geom_type[c.geom1] != mjGEOM_BOX || m->geom_type[c.geom2] != mjGEOM_BOX) return false;
  const double* n = c.frame;  // the contact normal
  // (geom) => its box's projection onto the normal, [low, high] m
  auto project = [&](int g, double* low, double* high) {
    const double* x = d->geom_xpos + 3 * g;
    const double* r = d->geom_xmat + 9 * g;  // row-major: the box's axis i is column i
    const double* half = m->geom_size + 3 * g;
    double extent = 0;
    for (int i = 0; i < 3; ++i)
      extent += half[i] * std::abs(n[0] * r[i] + n[1] * r[3 + i] + n[2] * r[6 + i]);
    *low = mju_dot3(n, x) - extent;
    *high = mju_dot3(n, x) + extent;
  };
  double low1, high1, low2, high2;
  project(c.geom1, &low1, &high1);
  project(c.geom2, &low2, &high2);
  const double overlap = std::min(high1, high2) - std::max(low1, low2);
  return -c.dist > overlap + kPhantomSlack;
}

int DropPhantomBoxContacts(const mjModel* m, mjData* d) {
  int kept = 0;
  for (int i = 0; i < d->ncon; ++i) {
    if (IsPhantomBoxContact(m, d, d->contact[i])) continue;
    if (kept != i) d->contact[kept] = d->contact[i];
    ++kept;
  }
  const int dropped = d->ncon - kept;
  if (dropped == 0) return 0;
  // the constraints of the contacts left (mj_fwdPosition's and mj_fwdVelocity's constraint parts)
  d->ncon = kept;
  mj_makeConstraint(m, d);
  mj_projectConstraint(m, d);
  mj_referenceConstraint(m, d);
  return dropped;
}

}  // namespace armenv::sim
