// Finding servers: every armenv server publishes a heartbeat (announce_t) on the shared channel
// kAnnounceChannel about once a second (ServerOptions::announce_period); a client that does not
// know a server's name, or waits for one that is still starting, listens there.
#pragma once

#include <string>

#include "env/net/auth.h"
#include "env/net/transport.h"

namespace armenv::net {

// (transport, wait (ms, >= 0), key, wanted name or "") => the name of the first server heard on
// kAnnounceChannel within the wait: a well-formed heartbeat (wire validation) with a valid server
// name, signed with the key when there is one, and named `wanted` when that is given; "" when
// none was heard. Handles the transport's messages meanwhile (every subscriber's, as Handle
// does) and leaves no subscription behind.
std::string DiscoverServer(Transport* transport, int wait_ms, const AuthKey& auth,
                           const std::string& wanted = "");

}  // namespace armenv::net
