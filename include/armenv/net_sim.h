// <armenv/net_sim.h>, the one public header of armenv::net_sim: the server's Backend on
// env/sim's Batch, with camera images. Code inside armenv includes the headers below directly;
// docs/install.md "Installing and linking armenv" lists every library and its header.
#pragma once

#include "env/net/sim_backend.h"
