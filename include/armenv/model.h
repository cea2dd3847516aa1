// <armenv/model.h>, the one public header of armenv::model: robot spec -> mass properties ->
// URDF. Code inside armenv includes the headers below directly; docs/install.md "Installing and
// linking armenv" lists every library and its header.
#pragma once

#include "mjcf/model/distribution.h"
#include "mjcf/model/inertia.h"
#include "mjcf/model/spec.h"
#include "mjcf/model/spec_draw.h"
#include "mjcf/model/table.h"
#include "mjcf/model/urdf_writer.h"
