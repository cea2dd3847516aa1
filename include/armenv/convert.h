// <armenv/convert.h>, the one public header of armenv::convert: URDF -> MJCF in one call and its
// stages. Code inside armenv includes the headers below directly; docs/install.md "Installing and
// linking armenv" lists every library and its header.
#pragma once

#include "mjcf/convert/collision_pass.h"
#include "mjcf/convert/convert.h"
#include "mjcf/convert/error.h"
#include "mjcf/convert/mesh_files.h"
#include "mjcf/convert/mjcf_ir.h"
#include "mjcf/convert/mjcf_writer.h"
#include "mjcf/convert/urdf_reader.h"
#include "mjcf/convert/urdf_to_mjcf.h"
