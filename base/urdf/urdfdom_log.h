// urdfdom's parser with its console_bridge log captured instead of printed. urdfdom 3.0.1
// reports some problems only through console_bridge, whose output handler and log level are
// process-wide: this is the one place that swaps them, behind one mutex, so the converter
// (mjcf/convert) and the dynamics model (env/dynamics) can read URDFs on different threads.
#pragma once

#include <urdf_model/model.h>
#include <urdf_world/types.h>

#include <string>
#include <vector>

namespace armenv::urdf_io {

// (robot XML text) => urdfdom's model, or null; `errors` and `warnings` get what it logged at
// error and at warning level, verbatim, in order (an exception urdfdom throws is one more
// error, and the model is then null). Either list may be null to drop those messages.
urdf::ModelInterfaceSharedPtr ParseUrdfCapturingLog(const std::string& robot_xml,
                                                    std::vector<std::string>* errors,
                                                    std::vector<std::string>* warnings);

}  // namespace armenv::urdf_io
