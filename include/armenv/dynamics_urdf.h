// <armenv/dynamics_urdf.h>, the one public header of armenv::dynamics_urdf: URDF file or text =>
// dynamics model. Code inside armenv includes the headers below directly; docs/install.md
// "Installing and linking armenv" lists every library and its header.
#pragma once

#include "env/dynamics/urdf_model.h"
