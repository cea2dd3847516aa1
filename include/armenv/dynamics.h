// <armenv/dynamics.h>, the one public header of armenv::dynamics: rigid-body dynamics of
// kinematic trees (Eigen only) and the inverse-dynamics regressor. Code inside armenv includes
// the headers below directly; docs/install.md "Installing and linking armenv" lists every library
// and its header.
#pragma once

#include "env/dynamics/dynamics.h"
#include "env/dynamics/model.h"
#include "env/dynamics/regressor.h"
#include "env/dynamics/spatial.h"
