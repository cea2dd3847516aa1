// URDF -> MJCF in one call: the three stages (urdf_reader.h, urdf_to_mjcf.h, mjcf_writer.h)
// chained, plus an optional compile check of the result in MuJoCo.
#pragma once

#include <string>
#include <vector>

#include "mjcf/convert/error.h"
#include "mjcf/convert/urdf_to_mjcf.h"

namespace armenv::convert {

struct ConvertResult {
  std::string mjcf;                   // the MJCF text
  std::vector<std::string> warnings;  // urdfdom's warnings and the converter's lossy choices
  std::string robot_name;             // the URDF's robot name
};

// (URDF file, options) => MJCF text. Throws ConvertError (see urdf_reader.h, urdf_to_mjcf.h).
[[nodiscard]] ConvertResult ConvertUrdfFile(const std::string& path, const ConvertOptions& options);

// (URDF text, name for messages, folder for relative meshes, options) => MJCF text.
[[nodiscard]] ConvertResult ConvertUrdfString(const std::string& text, const std::string& source,
                                              const std::string& directory,
                                              const ConvertOptions& options);

// MuJoCo 2.2 reads XML with tinyxml2, which refuses elements nested more than 100 deep
// (XML_ELEMENT_DEPTH_EXCEEDED): below <mujoco><worldbody>, a chain of at most this many bodies,
// the deepest holding its joint or inertial, loads (measured: 96 loads, 97 does not)
constexpr int kMaxMujocoBodyDepth = 96;

// (MJCF text) => how deep its <body> elements nest (1: children of <worldbody>; 0: none)
[[nodiscard]] int BodyNestingDepth(const std::string& mjcf);

// (MJCF text, name for messages, file it was written to or "") => nothing when MuJoCo compiles
// it and makes its data; throws ConvertError otherwise, naming `source`: a tree deeper than
// kMaxMujocoBodyDepth as that, anything else quoting MuJoCo's message. With `written_path`,
// MuJoCo loads that file (relative mesh paths resolve against its folder). Our own output only:
// never hand untrusted URDF to MuJoCo's importer.
void CheckCompiles(const std::string& mjcf, const std::string& source,
                   const std::string& written_path = "");

}  // namespace armenv::convert
