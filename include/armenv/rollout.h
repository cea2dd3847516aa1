// <armenv/rollout.h>, the one public header of armenv::rollout: headless batch rollouts into
// HDF5 datasets. Code inside armenv includes the headers below directly; docs/install.md
// "Installing and linking armenv" lists every library and its header.
#pragma once

#include "env/sim/dataset.h"
#include "env/sim/policy_process.h"
#include "env/sim/rollout.h"
