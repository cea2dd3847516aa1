// Clients check every reply (issue 13 item 3): forged replies and spec documents give one clear
// protocol error, never a crash (net_trust_util.h).
#include "tests/env/net/net_trust_util.h"

namespace armenv::net::testing {
namespace {

// --- item 3: clients check every reply --------------------------------------------------------

// A peer that answers a client's requests itself: spec requests with a real server's spec
// (`forge_spec` applied to it, then `forge_document` to its document's text), reset requests
// with `forge` applied to a reply that would be correct.
struct Forger {
  Forger(Transport* t, const ServedSpec& spec) : transport(t), spec(spec) {
    const Channels ch(spec.server_name);
    t->Subscribe(ch.spec_request, [this, ch](const std::string&, const uint8_t* d, int n) {
      armenv_msgs::spec_request_t r;
      if (SafeDecode(SpecRequestSchema(), d, n, &r) != WireError::kNone) return;
      ServedSpec f = this->spec;
      forge_spec(&f);
      armenv_msgs::spec_reply_t s{};
      s.utime = NowMicros();
      s.client_id = r.client_id;
      s.request_id = r.request_id;
      s.status = kStatusOk;
      s.protocol_version = f.protocol_version;
      s.server_name = f.server_name;
      s.spec_hash = f.spec_hash;
      s.num_envs = f.num_envs;
      s.max_envs_per_request = f.max_envs_per_request;
      s.incarnation_id = f.incarnation_id;
      s.spec = EncodeSpecDocument(f);
      forge_document(&s.spec);
      const std::vector<uint8_t> b = Encode(s);
      transport->Publish(ch.spec_reply, b.data(), static_cast<int>(b.size()));
    });
    t->Subscribe(ch.reset, [this, ch](const std::string&, const uint8_t* d, int n) {
      armenv_msgs::reset_request_t r;
      if (SafeDecode(ResetRequestSchema(), d, n, &r) != WireError::kNone) return;
      Msg m{};
      m.client_id = r.client_id;
      m.request_id = r.request_id;
      m.kind = kKindReset;
      m.status = kStatusOk;
      m.num_envs = r.num_envs;
      m.obs_dim = this->spec.obs_dim;
      m.env_ids = r.env_ids;
      m.observation.assign(r.num_envs, std::vector<double>(m.obs_dim, 0.0));
      m.reward.assign(r.num_envs, 0.0);
      m.terminated.assign(r.num_envs, 0);
      m.truncated.assign(r.num_envs, 0);
      m.diverged.assign(r.num_envs, 0);
      m.step_type.assign(r.num_envs, kStepFirst);
      m.discount.assign(r.num_envs, 1.0);
      m.episode_step.assign(r.num_envs, 0);
      m.action_clipped.assign(r.num_envs, 0);
      m.success.assign(r.num_envs, 0);
      m.incarnation_id = this->spec.incarnation_id;
      m.spec_hash = this->spec.spec_hash;
      forge(&m);
      const std::vector<uint8_t> b = Encode(m);
      transport->Publish(ch.reply, b.data(), static_cast<int>(b.size()));
    });
  }
  Transport* transport;
  ServedSpec spec;
  std::function<void(ServedSpec*)> forge_spec = [](ServedSpec*) {};
  std::function<void(std::string*)> forge_document = [](std::string*) {};
  std::function<void(Msg*)> forge = [](Msg*) {};
};

TEST(NetTrust, ClientsRejectForgedRepliesWithAProtocolError) {
  // a real server's spec, fetched on another bus
  LcmTransport real_bus{"memq://"};
  ToyBackend backend(3, 2);
  Server server(&backend, &real_bus, ServerOptions{"forged"});
  Client fetch(&real_bus, ClientOptions{"forged", kPatientMs, 3});
  LcmTransport lcm{"memq://"};
  Forger forger(&lcm, fetch.Spec());
  {
    // the untouched reply passes: the checks below are what makes the others fail
    Client client(&lcm, ClientOptions{"forged", kPatientMs, 3});
    EXPECT_EQ(client.Reset({0, 2}).num_envs, 2);
  }
  struct Case {
    const char* what;
    std::function<void(Msg*)> forge;
  };
  const std::vector<Case> cases = {
      {"OK with zero envs",
       [](Msg* m) {
         m->num_envs = 0;
         m->env_ids.clear();
         m->observation.clear();
         m->reward.clear();
         m->terminated.clear();
         m->truncated.clear();
         m->diverged.clear();
         m->step_type.clear();
         m->discount.clear();
         m->episode_step.clear();
       }},
      {"env ids swapped", [](Msg* m) { std::swap(m->env_ids[0], m->env_ids[1]); }},
      {"NaN observation", [](Msg* m) { m->observation[1][0] = std::nan(""); }},
      {"inf reward", [](Msg* m) { m->reward[0] = INFINITY; }},
      {"NaN discount", [](Msg* m) { m->discount[0] = std::nan(""); }},
      {"wrong obs_dim",
       [](Msg* m) {
         ++m->obs_dim;
         for (auto& row : m->observation) row.push_back(0);
       }},
      {"other incarnation", [](Msg* m) { m->incarnation_id ^= 1; }},
      {"other spec hash", [](Msg* m) { m->spec_hash ^= 1; }},
      {"unknown status", [](Msg* m) { m->status = 77; }},
      {"step reply to a reset", [](Msg* m) { m->kind = kKindStep; }},
      {"step type 9", [](Msg* m) { m->step_type[0] = 9; }},
      {"terminated 2", [](Msg* m) { m->terminated[1] = 2; }},
      {"success 2", [](Msg* m) { m->success[1] = 2; }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    forger.forge = c.forge;
    Client client(&lcm, ClientOptions{"forged", kPatientMs, 3});
    try {
      client.Reset({0, 2});
      ADD_FAILURE() << "accepted";
    } catch (const ProtocolError& e) {
      EXPECT_NE(std::string(e.what()).find("protocol error from server 'forged'"),
                std::string::npos)
          << e.what();
    }
  }
  // a spec that contradicts itself
  forger.forge = [](Msg*) {};
  forger.forge_spec = [](ServedSpec* s) { s->max_envs_per_request = 0; };
  Client client(&lcm, ClientOptions{"forged", kPatientMs, 3});
  EXPECT_THROW(client.Spec(), ProtocolError);
  // goals that contradict the observation (issue 26): an unknown field, fields of two sizes, a
  // goal reward without goals, an unknown reward kind, a NaN threshold
  const std::vector<std::function<void(ServedSpec*)>> goals = {
      [](ServedSpec* s) {
        s->goal_achieved_field = "qpos";
        s->goal_desired_field = "no_such_field";
      },
      [](ServedSpec* s) {
        s->goal_achieved_field = "qpos";
        s->goal_desired_field = "episode_step";
      },
      [](ServedSpec* s) { s->goal_reward = "sparse"; },
      [](ServedSpec* s) { s->goal_reward = "shaped"; },
      [](ServedSpec* s) { s->goal_threshold = std::nan(""); },
  };
  for (size_t k = 0; k < goals.size(); ++k) {
    SCOPED_TRACE("goal forgery " + std::to_string(k));
    forger.forge_spec = goals[k];
    Client forged(&lcm, ClientOptions{"forged", kPatientMs, 3});
    EXPECT_THROW(forged.Spec(), ProtocolError);
  }
  // a consistent goal passes
  forger.forge_spec = [](ServedSpec* s) {
    s->goal_achieved_field = "qpos";
    s->goal_desired_field = "qpos";
    s->goal_reward = "dense";
  };
  Client fine(&lcm, ClientOptions{"forged", kPatientMs, 3});
  EXPECT_EQ(fine.Spec().goal_reward, "dense");
}

// a forged spec document (another peer on the bus): one ProtocolError naming the entry, never a
// crash or an allocation the document's size does not bound
TEST(NetTrust, ForgedSpecDocumentsGiveOneClearError) {
  LcmTransport real_bus{"memq://"};
  ToyBackend backend(3, 2);
  Server server(&backend, &real_bus, ServerOptions{"forged"});
  Client fetch(&real_bus, ClientOptions{"forged", kPatientMs, 3});
  LcmTransport lcm{"memq://"};
  Forger forger(&lcm, fetch.Spec());
  // (document) => its modes table replaced by n rows whose bounds alias one list of m numbers:
  // 2 n m values from a few bytes
  auto alias_bomb = [](std::string* d, int n, int m) {
    const size_t from = d->find("modes:\n"), to = d->find("ee_step:");
    std::string rows = "modes:\n  - {id: 1, name: \"x\", unit: \"\", low: &a [";
    for (int k = 0; k < m; ++k) rows += k ? ",1.0" : "1.0";
    rows += "], high: *a}\n";
    for (int k = 1; k < n; ++k) rows += "  - {id: 1, name: \"x\", unit: \"\", low: *a, high: *a}\n";
    d->replace(from, to - from, rows);
  };
  struct Case {
    const char* what;
    std::function<void(std::string*)> forge;
    const char* names;  // what the error must name
  };
  const std::vector<Case> cases = {
      {"empty", [](std::string* d) { d->clear(); }, "not a map"},
      {"a list", [](std::string* d) { *d = "[1, 2, 3]"; }, "not a map"},
      {"not YAML", [](std::string* d) { *d = "task: [1, 2\nmodes: {"; }, "not YAML"},
      {"deep nesting",
       [](std::string* d) { *d = std::string(20000, '[') + std::string(20000, ']'); },
       "spec document"},
      {"a missing entry", [](std::string* d) { d->replace(d->find("task:"), 5, "tusk:"); },
       "task: missing"},
      {"a text for a number",
       [](std::string* d) {
         const size_t at = d->find("physics_timestep: ");
         d->insert(at + 18, "\"fast\" #");
       },
       "physics_timestep: is not a number"},
      {"a map for a list",
       [](std::string* d) { d->replace(d->find("joint_names: "), 13, "joint_names: {a: 1} #"); },
       "joint_names: is not a list"},
      {"an int8 out of range", [](std::string* d) { d->replace(d->find("{id: "), 5, "{id: 300"); },
       "modes[0].id"},
      {"alias bomb", [&](std::string* d) { alias_bomb(d, 600, 200); }, "more than"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    forger.forge_document = c.forge;
    Client client(&lcm, ClientOptions{"forged", kPatientMs, 3});
    try {
      client.Spec();
      ADD_FAILURE() << "accepted";
    } catch (const ProtocolError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("protocol error from server 'forged': spec reply: spec document"),
                std::string::npos)
          << what;
      EXPECT_NE(what.find(c.names), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;  // one line
    }
  }
  // entries of the wrong shape for the env: each an error naming it
  const std::vector<std::pair<const char*, std::function<void(ServedSpec*)>>> shapes = {
      {"position_lower has 1 entries", [](ServedSpec* s) { s->position_lower.pop_back(); }},
      {"mode 'torque' bound 0", [](ServedSpec* s) { s->modes[1].low[0] = std::nan(""); }},
      {"reset option 'q0' range", [](ServedSpec* s) { s->reset_options[0].low = 9; }},
      {"no action mode", [](ServedSpec* s) { s->modes.clear(); }},
      {"timesteps", [](ServedSpec* s) { s->control_timestep = 0; }},
  };
  forger.forge_document = [](std::string*) {};
  for (const auto& [names, forge] : shapes) {
    SCOPED_TRACE(names);
    forger.forge_spec = forge;
    Client client(&lcm, ClientOptions{"forged", kPatientMs, 3});
    try {
      client.Spec();
      ADD_FAILURE() << "accepted";
    } catch (const ProtocolError& e) {
      EXPECT_NE(std::string(e.what()).find(names), std::string::npos) << e.what();
    }
  }
  // entries this build does not know are kept in the document and ignored
  forger.forge_spec = [](ServedSpec*) {};
  forger.forge_document = [](std::string* d) { *d += "a_newer_entry: [1.0, 2.0]\n"; };
  Client newer(&lcm, ClientOptions{"forged", kPatientMs, 3});
  EXPECT_EQ(newer.Spec().obs_dim, backend.spec().obs_dim);
  EXPECT_NE(newer.Spec().document.find("a_newer_entry"), std::string::npos);
  // a server of another protocol: the version error, naming both
  forger.forge_document = [](std::string*) {};
  forger.forge_spec = [](ServedSpec* s) { s->protocol_version = 5; };
  Client older(&lcm, ClientOptions{"forged", kPatientMs, 3});
  try {
    older.Spec();
    ADD_FAILURE() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("speaks protocol version 5, this client 6"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace armenv::net::testing
