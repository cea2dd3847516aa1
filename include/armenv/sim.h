// <armenv/sim.h>, the one public header of armenv::sim: PID, the arm model, the env, the batch,
// the built-in policies. Code inside armenv includes the headers below directly; docs/install.md
// "Installing and linking armenv" lists every library and its header.
#pragma once

#include "env/sim/arm_model.h"
#include "env/sim/arm_physics.h"
#include "env/sim/batch.h"
#include "env/sim/controller.h"
#include "env/sim/env.h"
#include "env/sim/env_config.h"
#include "env/sim/pid.h"
#include "env/sim/policy.h"
#include "env/sim/random.h"
#include "env/sim/randomize.h"
#include "env/sim/spec.h"
#include "env/sim/task.h"
