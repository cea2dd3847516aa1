// <armenv/dynamics_load.h>, the one public header of armenv::dynamics_load: robot spec or URDF
// file => dynamics model. Code inside armenv includes the headers below directly; docs/install.md
// "Installing and linking armenv" lists every library and its header.
#pragma once

#include "env/dynamics/load.h"
