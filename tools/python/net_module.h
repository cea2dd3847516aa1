// The LCM half of `import armenv`: armenv.Lcm (the transport), armenv.Client and armenv.Pool
// (net::Client and net::Pool), their exceptions and helpers (docs/python_module.md, "The LCM
// client and pool").
#pragma once

#include <pybind11/pybind11.h>

namespace armenv::python {

// (module, its StatusError class) => Lcm, Client, Pool, RequestError (a StatusError),
// ProtocolError, TimeoutError, STATUS_NAMES, MODE_NAMES, load_auth_key, discover_server,
// served_env_differences added to it
void BindNet(pybind11::module_& m, const pybind11::object& status_error);

}  // namespace armenv::python
