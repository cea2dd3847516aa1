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

// (MJCF text, name for messages) => nothing when MuJoCo compiles it and makes its data;
// throws ConvertError quoting MuJoCo's message otherwise. Our own output only: never hand
// untrusted URDF to MuJoCo's importer.
void CheckCompiles(const std::string& mjcf, const std::string& source);

}  // namespace armenv::convert
