// Stage 1 of the URDF -> MJCF converter: read a URDF with urdfdom.
//
// urdfdom 3.0.1 reports problems through console_bridge and sometimes still returns a model
// (an unknown geometry type, for one); here every error it logs is a failure that quotes its
// text. The file is also read with tinyxml2 first, which gives XML errors with their line and
// an index from link/joint names to lines, so that later stages can say where things are.
#pragma once

#include <urdf_model/model.h>
#include <urdf_world/types.h>

#include <map>
#include <string>
#include <vector>

namespace armenv::convert {

// where elements are in the URDF text (1-based lines; 0 = unknown)
struct UrdfLineIndex {
  int robot_line = 0;
  std::map<std::string, int> link_lines;   // link name => line of <link>
  std::map<std::string, int> joint_lines;  // joint name => line of <joint>
  std::vector<std::string> joint_order;    // joint names in document order
  std::vector<std::string> link_order;     // link names in document order
  // link name => line of each <visual>/<collision> element, in document order
  std::map<std::string, std::vector<int>> visual_lines;
  std::map<std::string, std::vector<int>> collision_lines;
  std::map<std::string, int> first_tag_lines;  // element tag => line of its first occurrence
  // joint name => the armature attribute of its <dynamics> (not URDF's: armenv's, which
  // urdfdom ignores), checked finite and >= 0; absent = none
  std::map<std::string, double> joint_armature;

  int LinkLine(const std::string& name) const;
  int JointLine(const std::string& name) const;
};

// a URDF as urdfdom read it, plus where it came from
struct ParsedUrdf {
  std::string source;                   // file name used in messages (as given)
  std::string directory;                // absolute folder of the file: base of relative mesh paths
  urdf::ModelInterfaceSharedPtr model;  // never null
  UrdfLineIndex lines;
  std::vector<std::string> warnings;  // urdfdom's logged warnings, verbatim
};

// (path of a URDF file) => the parsed model. Throws ConvertError naming the file (and the
// line when known) when the file cannot be read, is not well-formed XML, holds unexpanded
// xacro, or when urdfdom logs an error or returns no model.
[[nodiscard]] ParsedUrdf ReadUrdfFile(const std::string& path);

// (URDF text, name for messages, folder for relative meshes) => the parsed model.
// Same errors as ReadUrdfFile.
[[nodiscard]] ParsedUrdf ReadUrdfString(const std::string& text, const std::string& source,
                                        const std::string& directory);

}  // namespace armenv::convert
