// <armenv/urdf_log.h>, the one public header of armenv::urdf_log: urdfdom's parser with its
// console_bridge log captured. Code inside armenv includes the headers below directly;
// docs/install.md "Installing and linking armenv" lists every library and its header.
#pragma once

#include "base/urdf/urdfdom_log.h"
