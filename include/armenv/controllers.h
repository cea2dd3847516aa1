// <armenv/controllers.h>, the one public header of armenv::controllers: ros_control gains YAML.
// Code inside armenv includes the headers below directly; docs/install.md "Installing and linking
// armenv" lists every library and its header.
#pragma once

#include "mjcf/controllers/ros_controllers.h"
