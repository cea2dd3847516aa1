// dynamics::Model: names and indices (Eigen only; the URDF reading is in urdf_model.cc).
#include "env/dynamics/model.h"

namespace armenv::dynamics {

std::vector<std::string> Model::JointNames() const {
  std::vector<std::string> names;
  names.reserve(bodies.size());
  for (const Body& b : bodies) names.push_back(b.joint_name);
  return names;
}

int Model::BodyIndex(const std::string& joint_name) const {
  for (int i = 0; i < nv(); ++i) {
    if (bodies[i].joint_name == joint_name) return i;
  }
  return -1;
}

int Model::FrameIndex(const std::string& link_name) const {
  for (int i = 0; i < static_cast<int>(frames.size()); ++i) {
    if (frames[i].link_name == link_name) return i;
  }
  return -1;
}

}  // namespace armenv::dynamics
