// Stage 2 of the converter, the Builder's bodies: one MJCF body per moving link (fixed joints
// kept or fused), its joints, collision and visual geoms, mesh and material assets, and the
// combined inertials (urdf_to_mjcf_builder.h).
#include "mjcf/convert/urdf_to_mjcf_builder.h"

namespace armenv::convert::builder {

void Builder::ApplyInertialPolicy() {
  // --inertia-from-geometry: every link without <inertial> gets one from its collision shapes
  if (options_.inertia_from_geometry) {
    const double rho = options_.geometry_density;
    for (const auto& [name, link] : model_.links_) {
      if (link->inertial || link->collision_array.empty()) continue;
      std::vector<MassPart> parts;
      for (const auto& c : link->collision_array) {
        if (!c->geometry) continue;
        // uniform solids about their centre (mjcf/model): box, cylinder along z, sphere
        const urdf::Geometry& g = *c->geometry;
        model::MassProperties solid;
        if (g.type == urdf::Geometry::BOX) {
          const auto& d = static_cast<const urdf::Box&>(g).dim;
          solid = model::UniformBox(Vector3d(d.x, d.y, d.z), rho);
        } else if (g.type == urdf::Geometry::CYLINDER) {
          const auto& cyl = static_cast<const urdf::Cylinder&>(g);
          solid = model::UniformCylinder(cyl.radius, cyl.length, model::Axis::kZ, rho);
        } else if (g.type == urdf::Geometry::SPHERE) {
          solid = model::UniformSphere(static_cast<const urdf::Sphere&>(g).radius, rho);
        } else {
          FailLink(name,
                   "--inertia-from-geometry cannot compute an inertia from mesh geometry; "
                   "give the link an <inertial>");
        }
        MassPart p;
        p.mass = solid.mass;
        p.com = solid.com;
        p.inertia = solid.inertia;
        parts.push_back(Transform(p, ToIsometry(c->origin)));
      }
      if (!parts.empty()) computed_inertials_[name] = Combine(parts);
    }
  }
  // every moving link, with the links fixed to it, must carry mass (or get the bounds)
  if (options_.bound_mass > 0 && options_.bound_inertia > 0) return;
  for (const auto& [name, joint] : model_.joints_) {
    if (joint->type == urdf::Joint::FIXED) continue;
    std::function<bool(const urdf::Link&)> has_mass = [&](const urdf::Link& link) {
      if (link.inertial || computed_inertials_.count(link.name)) return true;
      for (const auto& cj : link.child_joints) {
        if (cj->type != urdf::Joint::FIXED) continue;
        auto child = model_.links_.find(cj->child_link_name);
        if (child != model_.links_.end() && has_mass(*child->second)) return true;
      }
      return false;
    };
    auto child = model_.links_.find(joint->child_link_name);
    if (child == model_.links_.end()) continue;
    if (!has_mass(*child->second)) {
      FailLink(child->first, "moved by joint " + Quoted(name) +
                                 " but has no <inertial> (nor does any link fixed to it)" +
                                 (options_.inertia_from_geometry
                                      ? " and no collision geometry to compute one from"
                                      : "; add one, or pass --inertia-from-geometry") +
                                 ", or --bound-mass and --bound-inertia (both > 0) for a "
                                 "minimum mass and inertia");
    }
  }
}

int Builder::NewBody(int parent, const std::string& name, const Isometry3d& pose) {
  Body body;
  body.name = Name(name);
  body.parent = parent;
  body.pose = ToPose(pose);
  out_.bodies.push_back(body);
  mass_parts_.emplace_back();
  body_first_link_.push_back(name);
  const int index = static_cast<int>(out_.bodies.size()) - 1;
  if (parent >= 0) out_.bodies[parent].children.push_back(index);
  return index;
}

void Builder::AddLink(const urdf::Link& link, int body, const Isometry3d& link_in_body) {
  link_body_[link.name] = body;
  // mass: the URDF's inertial (rotated into the body frame), or the computed one
  MassPart part;
  bool has_part = false;
  if (link.inertial) {
    const urdf::Inertial& in = *link.inertial;
    const Isometry3d frame = ToIsometry(in.origin);
    Matrix3d inertia;
    inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    MassPart local;
    local.mass = in.mass;
    local.com = frame.translation();
    local.inertia = frame.linear() * inertia * frame.linear().transpose();
    part = Transform(local, link_in_body);
    has_part = true;
  } else if (auto it = computed_inertials_.find(link.name); it != computed_inertials_.end()) {
    part = Transform(it->second, link_in_body);
    has_part = true;
  }
  if (has_part) {
    if (body == 0) {
      if (part.mass > 0) Warn("link '" + link.name + "' is part of the world: its mass is ignored");
    } else {
      mass_parts_[body].push_back(part);
    }
  }
  AddGeometry(link, body, link_in_body);

  // children, in document order
  for (const urdf::JointSharedPtr& joint : ChildJoints(link)) {
    auto child_it = model_.links_.find(joint->child_link_name);
    if (child_it == model_.links_.end()) FailJoint(*joint, "child link not found");
    const urdf::Link& child = *child_it->second;
    if (child.name == "world" && options_.name_prefix.empty()) {
      FailLink(child.name, "only the root link may be named 'world' (MuJoCo's world body)");
    }
    const Isometry3d child_in_body =
        link_in_body * ToIsometry(joint->parent_to_joint_origin_transform);
    if (joint->type == urdf::Joint::FIXED && options_.fuse_fixed) {
      // fused: the child's content lands in this body; a bare frame becomes a site
      if (IsFrameLink(child)) {
        out_.bodies[body].sites.push_back({Name(child.name), ToPose(child_in_body)});
      }
      AddLink(child, body, child_in_body);
      continue;
    }
    if (joint->type == urdf::Joint::FLOATING && body != 0) {
      FailJoint(*joint,
                "a floating joint becomes a MuJoCo free joint, which needs a body "
                "attached to the world; parent link " +
                    Quoted(joint->parent_link_name) + " is not the world");
    }
    const int child_body = NewBody(body, child.name, child_in_body);
    AddJoints(*joint, child_body);
    if (joint->type == urdf::Joint::FIXED && IsFrameLink(child)) {
      out_.bodies[child_body].sites.push_back({Name(child.name), Pose{}});
    }
    AddLink(child, child_body, Isometry3d::Identity());
  }
}

void Builder::AddJoints(const urdf::Joint& j, int body) {
  if (j.type == urdf::Joint::FIXED) return;
  Joint joint;
  joint.name = Name(j.name);
  Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
  if (j.type != urdf::Joint::FLOATING) axis.normalize();
  joint.axis = ToVec3(axis);
  if (j.dynamics) {
    joint.damping = j.dynamics->damping;
    joint.frictionloss = j.dynamics->friction;
  }
  if (auto a = urdf_.lines.joint_armature.find(j.name); a != urdf_.lines.joint_armature.end()) {
    joint.armature = a->second;
  }
  if (j.limits) {
    joint.effort = j.limits->effort;
    joint.velocity = j.limits->velocity;
  }
  joint.mimic = static_cast<bool>(j.mimic);
  std::vector<Joint>& joints = out_.bodies[body].joints;
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::PRISMATIC:
      joint.kind = j.type == urdf::Joint::REVOLUTE ? JointKind::kHinge : JointKind::kSlide;
      joint.limited = !(j.limits->lower == 0 && j.limits->upper == 0);
      if (!joint.limited) {
        Warn("joint '" + j.name + "': <limit> has no lower/upper (both 0): the joint is unlimited");
      }
      joint.range_lower = j.limits->lower;
      joint.range_upper = j.limits->upper;
      joints.push_back(joint);
      break;
    case urdf::Joint::CONTINUOUS:
      // URDF: a continuous joint has no position limits, whatever its <limit> says
      joint.kind = JointKind::kHinge;
      if (j.limits && (j.limits->lower != 0 || j.limits->upper != 0)) {
        Warn("continuous joint '" + j.name +
             "': <limit> lower/upper ignored (URDF continuous "
             "joints have no position limits)");
      }
      joints.push_back(joint);
      break;
    case urdf::Joint::FLOATING:
      joint.kind = JointKind::kFree;
      joints.push_back(joint);
      break;
    case urdf::Joint::PLANAR: {
      // motion in the plane normal to the axis: two slides in the plane and a hinge about it
      const Vector3d helper = std::abs(axis.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
      const Vector3d u = axis.cross(helper).normalized();
      const Vector3d v = axis.cross(u);
      Joint tx = joint, ty = joint, rz = joint;
      tx.name = Name(j.name + "_tx");
      tx.kind = JointKind::kSlide;
      tx.axis = ToVec3(u);
      ty.name = Name(j.name + "_ty");
      ty.kind = JointKind::kSlide;
      ty.axis = ToVec3(v);
      rz.name = Name(j.name + "_rz");
      rz.kind = JointKind::kHinge;
      joints.push_back(tx);
      joints.push_back(ty);
      joints.push_back(rz);
      Warn("planar joint '" + j.name + "' became slide joints '" + tx.name + "', '" + ty.name +
           "' and hinge '" + rz.name + "'");
      break;
    }
    default:
      FailJoint(j, "unknown joint type");
  }
  for (const Joint& made : joints) mjcf_joints_[j.name].push_back(made.name);
}

void Builder::AddGeometry(const urdf::Link& link, int body, const Isometry3d& link_in_body) {
  for (size_t i = 0; i < link.collision_array.size(); ++i) {
    const auto& c = link.collision_array[i];
    AddGeom(link, c->geometry.get(), c->origin, false, static_cast<int>(i), nullptr, body,
            link_in_body);
  }
  if (options_.discard_visuals) return;
  for (size_t i = 0; i < link.visual_array.size(); ++i) {
    const auto& v = link.visual_array[i];
    AddGeom(link, v->geometry.get(), v->origin, true, static_cast<int>(i), v->material.get(), body,
            link_in_body);
  }
}

void Builder::AddGeom(const urdf::Link& link, const urdf::Geometry* geometry,
                      const urdf::Pose& origin, bool visual, int index,
                      const urdf::Material* material, int body, const Isometry3d& link_in_body) {
  const char* kind = visual ? "visual" : "collision";
  // where the element is, for messages
  const auto& lines = visual ? urdf_.lines.visual_lines : urdf_.lines.collision_lines;
  int line = urdf_.lines.LinkLine(link.name);
  if (auto it = lines.find(link.name); it != lines.end() && index < int(it->second.size())) {
    line = it->second[index];
  }
  const std::string element = "link " + Quoted(link.name) + " <" + kind + ">";
  if (!geometry) Fail(line, element, "has no geometry");
  if (!Finite(origin)) Fail(line, element, "<origin> is not finite");

  Geom geom;
  geom.name = Name(link.name + "_" + kind + "_" + std::to_string(index));
  geom.visual = visual;
  geom.pose = ToPose(link_in_body * ToIsometry(origin));
  auto positive = [&](double v, const char* what) {
    if (!(v > 0) || !Finite(v)) {
      Fail(line, element, std::string(what) + " must be positive, got " + FormatDouble(v));
    }
  };
  switch (geometry->type) {
    case urdf::Geometry::BOX: {
      const auto& d = static_cast<const urdf::Box*>(geometry)->dim;
      positive(d.x, "<box> size x");
      positive(d.y, "<box> size y");
      positive(d.z, "<box> size z");
      geom.kind = GeomKind::kBox;
      geom.size = {d.x / 2, d.y / 2, d.z / 2};
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto* c = static_cast<const urdf::Cylinder*>(geometry);
      positive(c->radius, "<cylinder> radius");
      positive(c->length, "<cylinder> length");
      geom.kind = GeomKind::kCylinder;
      geom.size = {c->radius, c->length / 2, 0};
      break;
    }
    case urdf::Geometry::SPHERE: {
      const double r = static_cast<const urdf::Sphere*>(geometry)->radius;
      positive(r, "<sphere> radius");
      geom.kind = GeomKind::kSphere;
      geom.size = {r, 0, 0};
      break;
    }
    case urdf::Geometry::MESH:
      geom.kind = GeomKind::kMesh;
      geom.mesh = MeshAssetFor(link, *static_cast<const urdf::Mesh*>(geometry), line);
      break;
    default:
      Fail(line, element, "unknown geometry type");
  }
  if (material) {
    geom.material =
        MaterialAssetFor(*material, link.name + "_" + kind + "_" + std::to_string(index));
  }
  out_.bodies[body].geoms.push_back(geom);
}

std::string Builder::MeshAssetFor(const urdf::Link& link, const urdf::Mesh& mesh, int line) {
  const std::string element =
      "link " + Quoted(link.name) + " <mesh filename=\"" + mesh.filename + "\">";
  if (!Finite(mesh.scale) || mesh.scale.x == 0 || mesh.scale.y == 0 || mesh.scale.z == 0) {
    Fail(line, element, "scale must be finite and non-zero");
  }
  // find the file: --package-path, ROS_PACKAGE_PATH, the URDF's folder
  MeshSearch search;
  search.urdf_directory = urdf_.directory;
  search.package_paths = options_.package_paths;
  if (options_.use_ros_package_path) {
    if (const char* ros = std::getenv("ROS_PACKAGE_PATH")) {
      for (const std::string& p : SplitPathList(ros)) search.package_paths.push_back(p);
    }
  }
  // a format MuJoCo cannot read is the first thing to say, whether or not the file is there
  const std::string stem_name = std::filesystem::path(mesh.filename).filename().string();
  if (std::string problem = CheckMeshFormat(mesh.filename); !problem.empty()) {
    Fail(line, element, stem_name + ": " + problem);
  }
  std::string why;
  const std::string path = ResolveMeshFile(mesh.filename, search, &why);
  if (path.empty()) Fail(line, element, "mesh file " + why);
  if (std::string problem = CheckMeshFile(path); !problem.empty()) {
    Fail(line, element, std::filesystem::path(path).filename().string() + ": " + problem);
  }
  // one asset per (file, scale)
  const Vec3 scale{mesh.scale.x, mesh.scale.y, mesh.scale.z};
  auto key = std::make_pair(path, scale);
  if (auto it = mesh_assets_.find(key); it != mesh_assets_.end()) return it->second;
  std::string stem = std::filesystem::path(path).stem().string();
  std::string name = Name(stem);
  std::set<std::string> taken;
  for (const MeshAsset& m : out_.meshes) taken.insert(m.name);
  for (int k = 1; taken.count(name); ++k) name = Name(stem + "_" + std::to_string(k));
  MeshAsset asset;
  asset.name = name;
  asset.scale = scale;
  asset.file = path;
  if (!options_.mesh_base_directory.empty()) {
    std::error_code ec;
    std::filesystem::path base = std::filesystem::absolute(options_.mesh_base_directory, ec);
    if (!ec) {
      std::filesystem::path relative =
          std::filesystem::path(path).lexically_relative(base.lexically_normal());
      if (!relative.empty()) asset.file = relative.string();
    }
  }
  out_.meshes.push_back(asset);
  mesh_assets_[key] = name;
  return name;
}

std::string Builder::MaterialAssetFor(const urdf::Material& material,
                                      const std::string& fallback_name) {
  // urdfdom keeps colours as float: take each float's shortest text, not its double expansion
  const urdf::Color& c = material.color;
  std::array<double, 4> rgba{FloatValue(c.r), FloatValue(c.g), FloatValue(c.b), FloatValue(c.a)};
  for (double v : rgba) {
    if (!Finite(v)) FailLink(fallback_name, "material colour is not finite");
  }
  if (!material.texture_filename.empty()) {
    Warn("material '" + material.name + "': texture '" + material.texture_filename +
         "' is not converted");
    if (rgba == std::array<double, 4>{0, 0, 0, 0}) return "";
  }
  // one asset per name; the same name with another colour gets a suffix
  const std::string base = material.name.empty() ? fallback_name + "_material" : material.name;
  std::string name = Name(base);
  for (int k = 1;; ++k) {
    auto it = material_assets_.find(name);
    if (it == material_assets_.end()) {
      material_assets_[name] = rgba;
      out_.materials.push_back({name, rgba});
      return name;
    }
    if (it->second == rgba) return name;
    name = Name(base + "_" + std::to_string(k));
  }
}

void Builder::FinishInertials() {
  std::vector<std::string> bounded;  // links whose mass or inertia the bounds raised
  for (size_t b = 1; b < out_.bodies.size(); ++b) {
    if (mass_parts_[b].empty()) {
      // no mass at all: the bounds alone, at the body origin (MuJoCo's boundmass/boundinertia)
      if (options_.bound_mass > 0 || options_.bound_inertia > 0) {
        Inertial inertial;
        inertial.mass = options_.bound_mass;
        inertial.diaginertia = {options_.bound_inertia, options_.bound_inertia,
                                options_.bound_inertia};
        out_.bodies[b].inertial = inertial;
        bounded.push_back(body_first_link_[b]);
      }
      continue;
    }
    const MassPart total = Combine(mass_parts_[b]);
    const std::string& link = body_first_link_[b];
    Inertial inertial;
    inertial.mass = total.mass;
    inertial.pos = ToVec3(total.com);
    // principal axes: exact when the tensor is already diagonal in the body frame
    const Matrix3d& t = total.inertia;
    const bool diagonal = t(0, 1) == 0 && t(0, 2) == 0 && t(1, 2) == 0 && t(1, 0) == 0 &&
                          t(2, 0) == 0 && t(2, 1) == 0;
    Vector3d moments;
    if (diagonal) {
      moments = t.diagonal();
    } else {
      Eigen::SelfAdjointEigenSolver<Matrix3d> eig(0.5 * (t + t.transpose()));
      moments = eig.eigenvalues();
      Matrix3d axes = eig.eigenvectors();
      if (axes.determinant() < 0) axes.col(2) *= -1;
      inertial.quat = ToQuat(axes);
    }
    // physically possible: positive semi-definite, triangle inequality (MuJoCo checks both)
    const double scale = std::max(1.0, std::abs(moments.sum()));
    for (int k = 0; k < 3; ++k) {
      if (moments[k] < 0 && moments[k] > -kInertiaRoundingTolerance * scale) moments[k] = 0;
      if (moments[k] < 0) {
        FailLink(link, "inertia is not positive semi-definite (principal moments " +
                           FormatDouble(moments[0]) + ", " + FormatDouble(moments[1]) + ", " +
                           FormatDouble(moments[2]) + ")");
      }
    }
    for (int k = 0; k < 3; ++k) {
      if (moments[k] > moments[(k + 1) % 3] + moments[(k + 2) % 3]) {
        FailLink(link, "principal moments of inertia " + FormatDouble(moments[0]) + ", " +
                           FormatDouble(moments[1]) + ", " + FormatDouble(moments[2]) +
                           " violate the triangle inequality (A + B >= C)");
      }
    }
    // the bounds raise what is below them (a triangle-valid tensor stays valid: raising the
    // smallest moments only shortens the largest's lead)
    bool raised = inertial.mass < options_.bound_mass;
    inertial.mass = std::max(inertial.mass, options_.bound_mass);
    for (int k = 0; k < 3; ++k) {
      raised |= moments[k] < options_.bound_inertia;
      moments[k] = std::max(moments[k], options_.bound_inertia);
    }
    if (raised) bounded.push_back(link);
    inertial.diaginertia = ToVec3(moments);
    out_.bodies[b].inertial = inertial;
  }
  if (!bounded.empty()) {
    std::string list;
    for (size_t k = 0; k < bounded.size() && k < 5; ++k) {
      list += (k ? ", " : "") + Quoted(bounded[k]);
    }
    if (bounded.size() > 5) list += ", ...";
    Warn("--bound-mass/--bound-inertia raised the mass or inertia of " +
         std::to_string(bounded.size()) + " link(s): " + list);
  }
}

}  // namespace armenv::convert::builder
