// Mesh files of a URDF: where a `package://`, `file://` or relative reference points, and
// whether MuJoCo 2.2 can load what is there (binary STL, OBJ, MSH; not DAE or ASCII STL).
#pragma once

#include <string>
#include <vector>

namespace armenv::convert {

// where to look for `package://PKG/...` and relative mesh references
struct MeshSearch {
  std::string urdf_directory;              // folder of the URDF (absolute)
  std::vector<std::string> package_paths;  // --package-path folders, then ROS_PACKAGE_PATH
};

// (reference as written in the URDF, search) => absolute normalised path of an existing
// file, or "" with `why` naming every place that was tried.
//   package://PKG/rest: for each package path P, P/PKG/rest, or P/rest when P is named PKG;
//     then the URDF's folder and its ancestors the same way (a ROS package holding the URDF).
//   file:///abs or /abs: that path.   rel: the URDF's folder, then each package path.
[[nodiscard]] std::string ResolveMeshFile(const std::string& reference, const MeshSearch& search,
                                          std::string* why);

// (file name or reference) => "" when the extension is one MuJoCo 2.2 loads (STL, OBJ, MSH),
// else the reason (Collada/DAE and any other format).
[[nodiscard]] std::string CheckMeshFormat(const std::string& reference);

// (path of an existing file) => "" when MuJoCo 2.2 can load it as a mesh, else the reason
// ("Collada (DAE) mesh, which MuJoCo 2.2 cannot load", "ASCII STL ...", "... faces").
[[nodiscard]] std::string CheckMeshFile(const std::string& path);

// (colon-separated list, as in ROS_PACKAGE_PATH) => its non-empty entries
std::vector<std::string> SplitPathList(const std::string& list);

}  // namespace armenv::convert
