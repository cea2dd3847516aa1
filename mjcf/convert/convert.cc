#include "mjcf/convert/convert.h"

#include <algorithm>

#include "base/mujoco/mujoco_handles.h"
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

int BodyNestingDepth(const std::string& mjcf) {
  // our writer's text: tags "<body ...>", "<body .../>" and "</body>"
  int depth = 0, deepest = 0;
  for (size_t at = mjcf.find("<"); at != std::string::npos; at = mjcf.find('<', at + 1)) {
    if (mjcf.compare(at, 6, "</body") == 0) {
      --depth;
    } else if (mjcf.compare(at, 5, "<body") == 0 && at + 5 < mjcf.size() &&
               (mjcf[at + 5] == ' ' || mjcf[at + 5] == '>' || mjcf[at + 5] == '/')) {
      deepest = std::max(deepest, ++depth);
      const size_t end = mjcf.find('>', at);
      if (end != std::string::npos && mjcf[end - 1] == '/') --depth;
    }
  }
  return deepest;
}

void CheckCompiles(const std::string& mjcf, const std::string& source,
                   const std::string& written_path) {
  // MuJoCo's own message would be an XML parse error at line 1 of a file
  if (const int depth = BodyNestingDepth(mjcf); depth > kMaxMujocoBodyDepth) {
    throw ConvertError(source, 0, "",
                       "MuJoCo 2.2 cannot load the converted model: its bodies are nested " +
                           std::to_string(depth) +
                           " deep (the longest chain of moving or kept links), and MuJoCo's XML "
                           "reader nests at most " +
                           std::to_string(kMaxMujocoBodyDepth) +
                           " (tinyxml2's limit of 100 elements); --fuse-fixed shortens chains of "
                           "fixed links, --no-check writes the file anyway");
  }
  try {
    ModelPtr m =
        written_path.empty() ? LoadModelString(mjcf, "model.xml") : LoadModelFile(written_path);
    DataPtr d = MakeData(m.get());
  } catch (const MujocoError& e) {
    throw ConvertError(source, 0, "",
                       std::string("MuJoCo rejects the converted model: ") + e.what());
  }
}

}  // namespace armenv::convert
