// <armenv/base.h>, the one public header of armenv::base: the ground floor (input and output files,
// number text, the YAML loader, DH kinematics, MuJoCo handles, the shared vocabulary). Code inside
// armenv includes the headers below directly; docs/install.md "Installing and linking armenv" lists
// every library and its header.
#pragma once

#include "base/io/input_file.h"
#include "base/io/output_file.h"
#include "base/io/text_io.h"
#include "base/io/yaml_input.h"
#include "base/kinematics/dh.h"
#include "base/mujoco/collision_prefilter.h"
#include "base/mujoco/mujoco_handles.h"
#include "base/vocab/action_mode.h"
#include "base/vocab/fnv1a.h"
#include "base/vocab/joint_type.h"
#include "base/vocab/status.h"
