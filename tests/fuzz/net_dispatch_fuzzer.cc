// libFuzzer over the LCM server's whole receive path (raw-bytes validation, decode, dispatch,
// exactly-once cache, replies) and the client's reply path, on the toy backend.
//
// Input: byte 0 picks the channel (the server's six request channels and the heartbeat channel
// it listens to for name conflicts, the client's four reply channels); when bit 0 of byte 1 is set
// the rest is prefixed with the right type's fingerprint, so the fuzzer reaches past the
// fingerprint check at once.
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "env/net/client.h"
#include "env/net/server.h"
#include "env/net/wire.h"
#include "tests/env/net/net_toy_backend.h"

namespace {

using namespace armenv::net;

// a transport that only records handlers; publishes go nowhere
class FuzzTransport : public Transport {
 public:
  int Publish(const std::string&, const uint8_t*, int) override { return 0; }
  int Subscribe(const std::string& channel, Handler handler) override {
    handlers[channel] = std::move(handler);
    return static_cast<int>(handlers.size());
  }
  void Unsubscribe(int) override {}
  int Handle(int) override { return 0; }
  std::map<std::string, Handler> handlers;
};

struct Rig {
  FuzzTransport transport;
  testing::ToyBackend backend{4, 3};
  Server server{&backend, &transport, ServerOptions{"fuzz"}};
  Client client{&transport, ClientOptions{"fuzz", 1, 1, 42}};
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Rig* rig = new Rig();
  if (size < 2) return 0;
  const Channels& ch = rig->server.channels();
  static const std::string announce = kAnnounceChannel;
  struct Target {
    const std::string* channel;
    const MessageSchema* schema;
  };
  const Target targets[] = {
      {&ch.step, &StepRequestSchema()},
      {&ch.reset, &ResetRequestSchema()},
      {&ch.observe, &ObserveRequestSchema()},
      {&ch.spec_request, &SpecRequestSchema()},
      {&ch.status_request, &StatusRequestSchema()},
      {&ch.reply, &BatchReplySchema()},
      {&ch.spec_reply, &SpecReplySchema()},
      {&ch.status_reply, &StatusReplySchema()},
      {&ch.image_request, &ImageRequestSchema()},
      {&ch.image_reply, &ImageReplySchema()},
      {&announce, &AnnounceSchema()},
  };
  const Target& t = targets[data[0] % (sizeof(targets) / sizeof(targets[0]))];
  std::vector<uint8_t> bytes;
  if (data[1] & 1) {
    const uint64_t f = static_cast<uint64_t>(t.schema->fingerprint);
    for (int i = 0; i < 8; ++i) bytes.push_back(static_cast<uint8_t>(f >> (56 - 8 * i)));
  }
  bytes.insert(bytes.end(), data + 2, data + size);
  auto it = rig->transport.handlers.find(*t.channel);
  if (it != rig->transport.handlers.end()) {
    it->second(*t.channel, bytes.data(), static_cast<int>(bytes.size()));
  }
  return 0;
}
