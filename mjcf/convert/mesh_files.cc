#include "mjcf/convert/mesh_files.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "base/io/input_file.h"

namespace armenv::convert {

namespace fs = std::filesystem;

namespace {

// MuJoCo 2.2's binary STL limits (user_mesh.cc)
constexpr uint32_t kMaxStlFaces = 200000;
// how far up from the URDF's folder a package may sit
constexpr int kMaxAncestorLevels = 8;

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::string Normal(const fs::path& p) {
  std::error_code ec;
  fs::path absolute = fs::absolute(p, ec);
  return (ec ? p : absolute).lexically_normal().string();
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

std::vector<std::string> SplitPathList(const std::string& list) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= list.size()) {
    size_t end = list.find(':', start);
    if (end == std::string::npos) end = list.size();
    if (end > start) out.push_back(list.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

std::string ResolveMeshFile(const std::string& reference, const MeshSearch& search,
                            std::string* why) {
  std::vector<fs::path> tried;
  std::string unusable;  // the first candidate that exists but is no regular file
  auto attempt = [&](const fs::path& p) {
    tried.push_back(p);
    if (IsFile(p)) return true;
    std::error_code ec;
    if (unusable.empty() && fs::exists(p, ec)) {
      unusable = Normal(p) + " " + CheckInputFile(p.string(), kMaxInputFileBytes);
    }
    return false;
  };
  auto explain = [&]() {
    if (!why) return;
    if (!unusable.empty()) {
      *why = unusable;
      return;
    }
    *why = "not found; tried";
    for (size_t i = 0; i < tried.size(); ++i) *why += (i ? ", " : " ") + tried[i].string();
    if (tried.empty()) *why = "not found";
  };

  // package://PKG/rest
  const std::string kPackage = "package://";
  if (reference.rfind(kPackage, 0) == 0) {
    std::string rest = reference.substr(kPackage.size());
    size_t slash = rest.find('/');
    if (slash == std::string::npos || slash == 0) {
      if (why) *why = "malformed package URI (expected package://PACKAGE/PATH)";
      return "";
    }
    const std::string package = rest.substr(0, slash);
    const fs::path inside = rest.substr(slash + 1);
    // explicit package paths first, then the folders above the URDF
    std::vector<fs::path> roots(search.package_paths.begin(), search.package_paths.end());
    fs::path up = search.urdf_directory;
    for (int level = 0; level <= kMaxAncestorLevels && !up.empty(); ++level) {
      roots.push_back(up);
      if (up == up.parent_path()) break;
      up = up.parent_path();
    }
    for (const fs::path& root : roots) {
      if (attempt(root / package / inside)) return Normal(tried.back());
      if (root.filename() == package && attempt(root / inside)) return Normal(tried.back());
    }
    explain();
    return "";
  }

  // file:// URI or absolute path
  std::string path = reference;
  const std::string kFile = "file://";
  if (path.rfind(kFile, 0) == 0) path = path.substr(kFile.size());
  if (path.empty()) {
    if (why) *why = "empty mesh file name";
    return "";
  }
  if (fs::path(path).is_absolute()) {
    if (attempt(path)) return Normal(path);
    explain();
    return "";
  }
  // relative: the URDF's folder, then each package path
  if (attempt(fs::path(search.urdf_directory) / path)) return Normal(tried.back());
  for (const std::string& root : search.package_paths) {
    if (attempt(fs::path(root) / path)) return Normal(tried.back());
  }
  explain();
  return "";
}

std::string CheckMeshFormat(const std::string& reference) {
  const std::string ext = Lower(fs::path(reference).extension().string());
  if (ext == ".dae") {
    return "Collada (DAE) mesh, which MuJoCo 2.2 cannot load; convert it to STL or OBJ";
  }
  if (ext == ".obj" || ext == ".msh" || ext == ".stl") return "";
  return "unsupported mesh format '" + ext + "' (MuJoCo 2.2 loads binary STL, OBJ and MSH)";
}

std::string CheckMeshFile(const std::string& path) {
  if (std::string problem = CheckMeshFormat(path); !problem.empty()) return problem;
  const std::string ext = Lower(fs::path(path).extension().string());
  // a regular file within the input limit (MuJoCo reads it whole)
  if (std::string problem = CheckInputFile(path); !problem.empty()) return problem;
  if (ext != ".stl") return "";
  // binary STL: 80-byte header, face count, 50 bytes per face
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) return "cannot read the file size";
  std::ifstream in(path, std::ios::binary);
  char head[84] = {};
  in.read(head, sizeof(head));
  if (!in && size >= 84) return "cannot read the file";
  uint32_t faces = 0;
  if (size >= 84) std::memcpy(&faces, head + 80, sizeof(faces));
  if (size >= 84 && size == 84 + 50ull * faces) {
    if (faces == 0) return "binary STL with no faces";
    if (faces > kMaxStlFaces) {
      return "binary STL with " + std::to_string(faces) + " faces; MuJoCo 2.2 loads at most " +
             std::to_string(kMaxStlFaces);
    }
    return "";
  }
  if (size >= 5 && std::strncmp(head, "solid", 5) == 0) {
    return "ASCII STL, which MuJoCo 2.2 cannot load; convert it to binary STL";
  }
  return "not a valid binary STL (" + std::to_string(size) + " bytes)";
}

}  // namespace armenv::convert
