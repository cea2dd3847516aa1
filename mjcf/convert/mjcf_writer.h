// Stage 3 of the URDF -> MJCF converter: print the intermediate representation as MJCF.
//
// Built on tinyxml2; every number goes through base/io/text_io.h (shortest round-trip text,
// independent of the C and C++ locales), so the same model always gives the same bytes.
#pragma once

#include <string>

#include "mjcf/convert/mjcf_ir.h"

namespace armenv::convert {

// (model) => MJCF text: banner comment, compiler/option, defaults for the visual and collision
// classes, custom numerics, assets, worldbody, contact excludes, equalities, actuators, sensors.
[[nodiscard]] std::string WriteMjcf(const MjcfModel& model);

}  // namespace armenv::convert
