// <armenv/tune.h>, the one public header of armenv::tune: step metrics, Ziegler-Nichols,
// refinement, response curves. Code inside armenv includes the headers below directly;
// docs/install.md "Installing and linking armenv" lists every library and its header.
#pragma once

#include "env/tune/arm_plant.h"
#include "env/tune/curves.h"
#include "env/tune/linear_plant.h"
#include "env/tune/loop_plant.h"
#include "env/tune/reaction_curve.h"
#include "env/tune/refine.h"
#include "env/tune/samples.h"
#include "env/tune/step_metrics.h"
#include "env/tune/tuner.h"
#include "env/tune/ultimate.h"
#include "env/tune/zn_rules.h"
