#include "mjcf/convert/convert.h"

#include "env/core/mujoco_handles.h"
#include "mjcf/convert/collision_pass.h"
#include "mjcf/convert/mjcf_writer.h"
#include "mjcf/convert/urdf_reader.h"

namespace armenv::convert {

namespace {

// (parsed URDF, options) => the finished result
ConvertResult Finish(const ParsedUrdf& urdf, const ConvertOptions& options) {
  ConvertResult result;
  result.robot_name = urdf.model->name_;
  for (const std::string& w : urdf.warnings)
    result.warnings.push_back(urdf.source + ": urdfdom: " + w);
  MjcfModel model = BuildMjcfModel(urdf, options, &result.warnings);
  // collision passes on the finished model: shapes first, so pruning samples the final colliders
  if (options.collision_shapes == CollisionShapes::kCapsule) UseCapsuleColliders(&model);
  if (options.prune.enabled) {
    (void)PruneCollisions(&model, options.prune, options.mesh_base_directory, urdf.source);
  }
  result.mjcf = WriteMjcf(model);
  return result;
}

}  // namespace

ConvertResult ConvertUrdfFile(const std::string& path, const ConvertOptions& options) {
  return Finish(ReadUrdfFile(path), options);
}

ConvertResult ConvertUrdfString(const std::string& text, const std::string& source,
                                const std::string& directory, const ConvertOptions& options) {
  return Finish(ReadUrdfString(text, source, directory), options);
}

void CheckCompiles(const std::string& mjcf, const std::string& source) {
  try {
    ModelPtr m = LoadModelString(mjcf, "model.xml");
    DataPtr d = MakeData(m.get());
  } catch (const MujocoError& e) {
    throw ConvertError(source, 0, "",
                       std::string("MuJoCo rejects the converted model: ") + e.what());
  }
}

}  // namespace armenv::convert
