// The server's spec reply (spec_reply_t) built once from the backend's EnvSpec: the env's
// declared spec as one document (env/net/spec_document.h), with the hash that identifies the env
// it serves (announce_t, spec_reply_t).
#include <stdexcept>
#include <string>

#include "env/net/server.h"
#include "env/net/spec_document.h"
#include "env/net/wire.h"

namespace armenv::net {

void Server::BuildSpecReply() {
  const EnvSpec& spec = backend_->spec();
  // what is served must be what a client accepts
  if (const std::string problem = CheckEnvSpec(spec); !problem.empty()) {
    throw std::invalid_argument("backend spec: " + problem);
  }
  if (spec.obs_dim != spec.observation.size) {
    throw std::invalid_argument("backend spec: obs_dim " + std::to_string(spec.obs_dim) +
                                " is not the observation's " +
                                std::to_string(spec.observation.size) + " values");
  }
  armenv_msgs::spec_reply_t& r = spec_reply_;
  r.status = kStatusOk;
  r.protocol_version = kProtocolVersion;
  r.num_envs = spec.num_envs;
  r.max_envs_per_request = max_envs_per_request_;
  r.spec = EncodeSpecDocument(spec);

  // the hash covers the content (not the name), so equal hashes serve the same env
  r.server_name = "";
  r.utime = r.client_id = r.request_id = r.incarnation_id = r.spec_hash = 0;
  r.message = "";
  const std::vector<uint8_t> bytes = Encode(r);
  spec_hash_ = static_cast<int64_t>(Fnv1a64(bytes.data(), static_cast<int64_t>(bytes.size())));
  r.spec_hash = spec_hash_;
  r.server_name = options_.name;
  r.incarnation_id = incarnation_id_;
}

}  // namespace armenv::net
