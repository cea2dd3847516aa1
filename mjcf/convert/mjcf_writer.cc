#include "mjcf/convert/mjcf_writer.h"

#include <tinyxml2.h>

#include <algorithm>

#include "base/io/text_io.h"

namespace armenv::convert {

namespace {

// (text) => the body of an XML comment saying it: padded with spaces, every "--" (which XML
// forbids inside a comment, and strict parsers such as Python's expat reject) written "- -"
std::string CommentText(const std::string& text) {
  std::string out = " ";
  for (char c : text) {
    if (c == '-' && !out.empty() && out.back() == '-') out += ' ';
    out += c;
  }
  return out + " ";
}

using tinyxml2::XMLDocument;
using tinyxml2::XMLElement;

// indentation stops growing at this depth (elements): deeper elements are printed at it, so a
// 10000-link chain is not a gigabyte of spaces; every tree MuJoCo 2.2 can load (at most 100
// nested elements) is indented as usual
constexpr int kMaxIndentDepth = 100;

// tinyxml2's printer with the indentation capped at kMaxIndentDepth levels
class CappedIndentPrinter : public tinyxml2::XMLPrinter {
 protected:
  void PrintSpace(int depth) override { XMLPrinter::PrintSpace(std::min(depth, kMaxIndentDepth)); }
};

// (parent, tag) => a new child element
XMLElement* Add(XMLElement* parent, const char* tag) {
  XMLElement* e = parent->GetDocument()->NewElement(tag);
  parent->InsertEndChild(e);
  return e;
}

void SetNumber(XMLElement* e, const char* name, double value) {
  e->SetAttribute(name, FormatDouble(value).c_str());
}

template <size_t N>
void SetNumbers(XMLElement* e, const char* name, const std::array<double, N>& values) {
  e->SetAttribute(name, FormatDoubles(values.data(), static_cast<int>(N)).c_str());
}

// pos and quat, each left out when it is MuJoCo's default
void SetPose(XMLElement* e, const Pose& pose) {
  if (pose.pos != Vec3{0, 0, 0}) SetNumbers(e, "pos", pose.pos);
  if (pose.quat != Quat{1, 0, 0, 0}) SetNumbers(e, "quat", pose.quat);
}

const char* JointType(JointKind kind) {
  switch (kind) {
    case JointKind::kHinge:
      return "hinge";
    case JointKind::kSlide:
      return "slide";
    case JointKind::kFree:
      return "free";
  }
  return "hinge";
}

const char* GeomType(GeomKind kind) {
  switch (kind) {
    case GeomKind::kBox:
      return "box";
    case GeomKind::kCylinder:
      return "cylinder";
    case GeomKind::kSphere:
      return "sphere";
    case GeomKind::kMesh:
      return "mesh";
    case GeomKind::kCapsule:
      return "capsule";
  }
  return "box";
}

void WriteJoint(XMLElement* body_element, const Joint& joint) {
  XMLElement* e = Add(body_element, "joint");
  e->SetAttribute("name", joint.name.c_str());
  e->SetAttribute("type", JointType(joint.kind));
  if (joint.kind == JointKind::kFree) return;
  SetNumbers(e, "axis", joint.axis);
  e->SetAttribute("limited", joint.limited ? "true" : "false");
  if (joint.limited) {
    e->SetAttribute(
        "range", (FormatDouble(joint.range_lower) + " " + FormatDouble(joint.range_upper)).c_str());
  }
  if (joint.damping != 0) SetNumber(e, "damping", joint.damping);
  if (joint.frictionloss != 0) SetNumber(e, "frictionloss", joint.frictionloss);
  if (joint.armature != 0) SetNumber(e, "armature", joint.armature);
}

void WriteGeom(XMLElement* body_element, const Geom& geom) {
  XMLElement* e = Add(body_element, "geom");
  e->SetAttribute("name", geom.name.c_str());
  e->SetAttribute("class", geom.visual ? "visual" : "collision");
  e->SetAttribute("type", GeomType(geom.kind));
  if (geom.kind == GeomKind::kMesh) {
    e->SetAttribute("mesh", geom.mesh.c_str());
  } else {
    int n = geom.kind == GeomKind::kBox                                           ? 3
            : geom.kind == GeomKind::kCylinder || geom.kind == GeomKind::kCapsule ? 2
                                                                                  : 1;
    e->SetAttribute("size", FormatDoubles(geom.size.data(), n).c_str());
  }
  SetPose(e, geom.pose);
  if (!geom.material.empty()) e->SetAttribute("material", geom.material.c_str());
}

// one body and, recursively, its subtree
void WriteBody(XMLElement* parent_element, const MjcfModel& model, int index) {
  const Body& body = model.bodies[index];
  XMLElement* e = Add(parent_element, "body");
  e->SetAttribute("name", body.name.c_str());
  SetPose(e, body.pose);
  for (const Joint& j : body.joints) WriteJoint(e, j);
  if (body.inertial) {
    XMLElement* in = Add(e, "inertial");
    SetNumbers(in, "pos", body.inertial->pos);
    if (body.inertial->quat != Quat{1, 0, 0, 0}) SetNumbers(in, "quat", body.inertial->quat);
    SetNumber(in, "mass", body.inertial->mass);
    SetNumbers(in, "diaginertia", body.inertial->diaginertia);
  }
  for (const Geom& g : body.geoms) WriteGeom(e, g);
  for (const Site& s : body.sites) {
    XMLElement* site = Add(e, "site");
    site->SetAttribute("name", s.name.c_str());
    SetPose(site, s.pose);
  }
  for (int child : body.children) WriteBody(e, model, child);
}

}  // namespace

std::string WriteMjcf(const MjcfModel& model) {
  XMLDocument doc;
  if (!model.banner.empty()) doc.InsertEndChild(doc.NewComment(CommentText(model.banner).c_str()));
  XMLElement* root = doc.NewElement("mujoco");
  doc.InsertEndChild(root);
  root->SetAttribute("model", model.model_name.c_str());

  // compiler: radians, and the inertials written here are the only source of mass
  XMLElement* compiler = Add(root, "compiler");
  compiler->SetAttribute("angle", "radian");
  compiler->SetAttribute("inertiafromgeom", "false");

  XMLElement* option = Add(root, "option");
  SetNumber(option, "timestep", model.options.timestep);
  option->SetAttribute("integrator", model.options.integrator.c_str());
  if (model.options.collision != "all") {
    option->SetAttribute("collision", model.options.collision.c_str());
  }
  SetNumbers(option, "gravity", model.options.gravity);

  XMLElement* size = Add(root, "size");
  size->SetAttribute("njmax", model.options.njmax);
  size->SetAttribute("nconmax", model.options.nconmax);

  // visuals in group 2 colliding with nothing; collision geoms in group 3
  XMLElement* defaults = Add(root, "default");
  XMLElement* visual = Add(defaults, "default");
  visual->SetAttribute("class", "visual");
  XMLElement* visual_geom = Add(visual, "geom");
  visual_geom->SetAttribute("group", 2);
  visual_geom->SetAttribute("contype", 0);
  visual_geom->SetAttribute("conaffinity", 0);
  XMLElement* collision = Add(defaults, "default");
  collision->SetAttribute("class", "collision");
  Add(collision, "geom")->SetAttribute("group", 3);

  if (!model.numerics.empty()) {
    XMLElement* custom = Add(root, "custom");
    for (const CustomNumeric& n : model.numerics) {
      XMLElement* e = Add(custom, "numeric");
      e->SetAttribute("name", n.name.c_str());
      e->SetAttribute("size", static_cast<int>(n.data.size()));
      e->SetAttribute("data", FormatDoubles(n.data).c_str());
    }
  }

  if (!model.meshes.empty() || !model.materials.empty()) {
    XMLElement* asset = Add(root, "asset");
    for (const MaterialAsset& m : model.materials) {
      XMLElement* e = Add(asset, "material");
      e->SetAttribute("name", m.name.c_str());
      SetNumbers(e, "rgba", m.rgba);
    }
    for (const MeshAsset& m : model.meshes) {
      XMLElement* e = Add(asset, "mesh");
      e->SetAttribute("name", m.name.c_str());
      e->SetAttribute("file", m.file.c_str());
      if (m.scale != Vec3{1, 1, 1}) SetNumbers(e, "scale", m.scale);
    }
  }

  // world body: its own geoms and sites, then the tree
  XMLElement* worldbody = Add(root, "worldbody");
  if (!model.bodies.empty()) {
    const Body& world = model.bodies[0];
    for (const Geom& g : world.geoms) WriteGeom(worldbody, g);
    for (const Site& s : world.sites) {
      XMLElement* site = Add(worldbody, "site");
      site->SetAttribute("name", s.name.c_str());
      SetPose(site, s.pose);
    }
    for (int child : world.children) WriteBody(worldbody, model, child);
  }

  if (!model.excludes.empty() || !model.contact_notes.empty() || !model.pairs.empty()) {
    XMLElement* contact = Add(root, "contact");
    for (const std::string& note : model.contact_notes) {
      contact->InsertEndChild(doc.NewComment(CommentText(note).c_str()));
    }
    for (const ContactExclude& x : model.excludes) {
      if (!x.comment.empty()) {
        contact->InsertEndChild(doc.NewComment(CommentText(x.comment).c_str()));
      }
      XMLElement* e = Add(contact, "exclude");
      e->SetAttribute("body1", x.body1.c_str());
      e->SetAttribute("body2", x.body2.c_str());
    }
    for (const ContactPair& p : model.pairs) {
      if (!p.comment.empty()) {
        contact->InsertEndChild(doc.NewComment(CommentText(p.comment).c_str()));
      }
      XMLElement* e = Add(contact, "pair");
      e->SetAttribute("geom1", p.geom1.c_str());
      e->SetAttribute("geom2", p.geom2.c_str());
    }
  }

  if (!model.equalities.empty()) {
    XMLElement* equality = Add(root, "equality");
    for (const JointEquality& q : model.equalities) {
      XMLElement* e = Add(equality, "joint");
      e->SetAttribute("name", q.name.c_str());
      e->SetAttribute("joint1", q.joint1.c_str());
      e->SetAttribute("joint2", q.joint2.c_str());
      const double poly[5] = {q.offset, q.multiplier, 0, 0, 0};
      e->SetAttribute("polycoef", FormatDoubles(poly, 5).c_str());
      if (q.timeconst > 0) {
        const double solref[2] = {q.timeconst, 1};
        e->SetAttribute("solref", FormatDoubles(solref, 2).c_str());
      }
      if (q.impedance0 > 0) {
        const double solimp[3] = {q.impedance0, q.impedance_width, 0.001};
        e->SetAttribute("solimp", FormatDoubles(solimp, 3).c_str());
      }
    }
  }

  if (!model.actuators.empty()) {
    XMLElement* actuators = Add(root, "actuator");
    for (const Actuator& a : model.actuators) {
      XMLElement* e = Add(actuators, a.kind == ActuatorKind::kMotor ? "motor" : "position");
      e->SetAttribute("name", a.name.c_str());
      e->SetAttribute("joint", a.joint.c_str());
      if (a.kind == ActuatorKind::kPosition) SetNumber(e, "kp", a.kp);
      e->SetAttribute("ctrllimited", a.ctrl_limited ? "true" : "false");
      if (a.ctrl_limited) {
        e->SetAttribute("ctrlrange",
                        (FormatDouble(a.ctrl_lower) + " " + FormatDouble(a.ctrl_upper)).c_str());
      }
      if (a.force_limited) {
        e->SetAttribute("forcelimited", "true");
        e->SetAttribute("forcerange",
                        (FormatDouble(a.force_lower) + " " + FormatDouble(a.force_upper)).c_str());
      }
    }
  }

  if (!model.sensors.empty()) {
    XMLElement* sensors = Add(root, "sensor");
    for (const Sensor& s : model.sensors) {
      const char* tag = s.kind == SensorKind::kJointPos   ? "jointpos"
                        : s.kind == SensorKind::kJointVel ? "jointvel"
                                                          : "actuatorfrc";
      XMLElement* e = Add(sensors, tag);
      e->SetAttribute("name", s.name.c_str());
      e->SetAttribute(s.kind == SensorKind::kActuatorFrc ? "actuator" : "joint", s.target.c_str());
    }
  }

  CappedIndentPrinter printer;
  doc.Print(&printer);
  std::string text = printer.CStr();
  if (text.empty() || text.back() != '\n') text += '\n';
  return text;
}

}  // namespace armenv::convert
