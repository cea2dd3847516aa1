// <armenv/base.h>, the one public header of armenv::base: the ground floor (input files and
// number text, DH kinematics, MuJoCo handles). Code inside armenv includes the headers below
// directly; README "Installing and linking armenv" lists every library and its header.
#pragma once

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "base/kinematics/dh.h"
#include "base/mujoco/mujoco_handles.h"
