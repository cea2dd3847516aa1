// The env's declared spec (EnvSpec) as the one self-describing document a server sends in
// spec_reply_t.spec: YAML (docs/protocol.md, "Spec encoding"). Every entry is written and read
// by one list (VisitEnvSpec in spec_document.cc), so an entry exists once for the server and
// the C++ client, and the Python client reads the document as it is. The observation fields and
// reset options are tables of typed named entries, so a field or option an env declares reaches
// every client without code.
//
// A document comes from the bus (any peer may send one): DecodeSpecDocument never crashes and
// never allocates more than the document's size bounds, and every refusal is one
// SpecDocumentError naming the entry.
#pragma once

#include <armenv_msgs/spec_reply_t.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>

#include "env/net/backend.h"

namespace armenv::net {

// at most this many values (numbers and texts, table rows included) in one document: a forged
// document with YAML aliases cannot make the reader allocate more than this
inline constexpr int kMaxSpecValues = 65536;

// a document that is not a valid spec: "spec document: ENTRY: what is wrong"
class SpecDocumentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// (env spec) => its document: one "key: value" line per scalar entry, flow lists, tables of
// flow maps; texts double-quoted, numbers at round-trip precision (.inf, -.inf for unbounded
// bounds). Deterministic: equal specs give equal bytes. num_envs is not part of it (the reply
// carries it).
std::string EncodeSpecDocument(const EnvSpec& spec);

// (document text) => the env spec it describes (num_envs 0; observation offsets and obs_dim,
// action_dim derived), checked by CheckEnvSpec. Throws SpecDocumentError naming the entry
// (missing, of the wrong type, out of range, too many values, not YAML). Entries it does not
// know are ignored (the document itself keeps them: ServedSpec::document).
EnvSpec DecodeSpecDocument(const std::string& text);

// (env spec) => "" when it is consistent (what a server may serve and a client accepts), else
// the first problem: lists of joint values of num_joints entries, at least one mode, each of
// >= 1 values with finite ordered bounds, obs_dim >= 1, bounds ordered, reset option ranges
// ordered and not NaN, a goal of two observation fields of one size and a known reward kind
// with a finite threshold >= 0, timesteps finite and > 0 (control >= physics), image size >= 0
std::string CheckEnvSpec(const EnvSpec& spec);

// a server's spec as a client holds it: the reply's header and the env it serves (num_envs the
// reply's)
struct ServedSpec : EnvSpec {
  int64_t utime = 0;  // when the server sent it, us since the Unix epoch
  int32_t protocol_version = 0;
  std::string server_name;
  int64_t spec_hash = 0;
  int64_t incarnation_id = 0;
  int max_envs_per_request = 0;
  std::string document;  // spec_reply_t.spec as sent: every entry, known to this build or not
};

// (spec reply with status OK) => its header and its document decoded (DecodeSpecDocument);
// throws SpecDocumentError
ServedSpec ReadSpecReply(const armenv_msgs::spec_reply_t& reply);

// (two documents) => "" when they describe one env, else their first differing entries,
// "entry: A vs B" ("modes[1].low[0]: -1 vs -2", "observation: 5 entries vs 6"), joined by "; "
// (at most max_entries). A document that is not YAML differs as a whole.
std::string DescribeSpecDifferences(const std::string& a, const std::string& b,
                                    int max_entries = 3);

}  // namespace armenv::net
