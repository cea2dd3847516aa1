// Every public header of the installed libraries, together in one translation unit: they
// compile, and do not collide, under -Wall -Wextra -Wpedantic -Werror.
#include <armenv/base.h>
#include <armenv/controllers.h>
#include <armenv/convert.h>
#include <armenv/dynamics.h>
#include <armenv/dynamics_load.h>
#include <armenv/dynamics_urdf.h>
#include <armenv/model.h>
#include <armenv/net.h>
#include <armenv/net_sim.h>
#include <armenv/render.h>
#include <armenv/rollout.h>
#include <armenv/sim.h>
#include <armenv/tune.h>
#include <armenv/urdf_log.h>
