// <armenv/urdf_log.h>, the one public header of armenv::urdf_log: urdfdom's parser with its
// console_bridge log captured. Code inside armenv includes the headers below directly; README
// "Installing and linking armenv" lists every library and its header.
#pragma once

#include "base/urdf/urdfdom_log.h"
