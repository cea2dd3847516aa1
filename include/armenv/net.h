// <armenv/net.h>, the one public header of armenv::net: the LCM protocol: server over a Backend,
// C++ client, discovery (no MuJoCo). Code inside armenv includes the headers below directly;
// docs/install.md "Installing and linking armenv" lists every library and its header.
#pragma once

#include "env/net/auth.h"
#include "env/net/backend.h"
#include "env/net/client.h"
#include "env/net/discovery.h"
#include "env/net/flat_msgs.h"
#include "env/net/pool.h"
#include "env/net/protocol.h"
#include "env/net/server.h"
#include "env/net/spec_document.h"
#include "env/net/transport.h"
#include "env/net/wire.h"
