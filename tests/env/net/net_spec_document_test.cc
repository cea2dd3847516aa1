// The spec document (env/net/spec_document.h): it round-trips every entry bit for bit, and what
// an env declares once (an observation field, a reset option) reaches the C++ client and the
// Python client's parsed spec with no code for it anywhere.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "env/net/client.h"
#include "env/net/server.h"
#include "env/net/spec_document.h"
#include "tests/env/net/net_toy_backend.h"

namespace armenv::net {
namespace {

using armenv::net::testing::ToyBackend;

constexpr int kPatientMs = 5000;
constexpr double kInf = std::numeric_limits<double>::infinity();

// a backend whose env declares one more observation field and one more reset option than the
// toy's, here and nowhere else
class ProbeBackend : public ToyBackend {
 public:
  ProbeBackend() : ToyBackend(2, 3) {
    EnvSpec& s = mutable_spec();
    s.observation.Append({"probe_force", "N", {-2.5, -kInf}, {2.5, 1e-300}});
    s.obs_dim = s.observation.size;
    s.reset_options.push_back({"probe_option", "furlong", -0.1, 0.30000000000000004});
  }
  EnvSpec& mutable_spec() { return const_cast<EnvSpec&>(spec()); }
};

void ExpectSameSpec(const EnvSpec& a, const EnvSpec& b) {
  EXPECT_EQ(a.model_name, b.model_name);
  EXPECT_EQ(a.task, b.task);
  EXPECT_EQ(a.physics_timestep, b.physics_timestep);
  EXPECT_EQ(a.control_timestep, b.control_timestep);
  EXPECT_EQ(a.max_episode_steps, b.max_episode_steps);
  EXPECT_EQ(a.joint_names, b.joint_names);
  EXPECT_EQ(a.position_limited, b.position_limited);
  EXPECT_EQ(a.position_lower, b.position_lower);
  EXPECT_EQ(a.position_upper, b.position_upper);
  EXPECT_EQ(a.velocity_limit, b.velocity_limit);
  EXPECT_EQ(a.effort_limit, b.effort_limit);
  ASSERT_EQ(a.modes.size(), b.modes.size());
  for (size_t m = 0; m < a.modes.size(); ++m) {
    EXPECT_EQ(a.modes[m].id, b.modes[m].id);
    EXPECT_EQ(a.modes[m].name, b.modes[m].name);
    EXPECT_EQ(a.modes[m].unit, b.modes[m].unit);
    EXPECT_EQ(a.modes[m].low, b.modes[m].low);
    EXPECT_EQ(a.modes[m].high, b.modes[m].high);
  }
  EXPECT_EQ(a.action_dim, b.action_dim);
  EXPECT_EQ(a.obs_dim, b.obs_dim);
  ASSERT_EQ(a.observation.fields.size(), b.observation.fields.size());
  for (size_t k = 0; k < a.observation.fields.size(); ++k) {
    const sim::ObservationField& fa = a.observation.fields[k];
    const sim::ObservationField& fb = b.observation.fields[k];
    EXPECT_EQ(fa.name, fb.name);
    EXPECT_EQ(fa.unit, fb.unit);
    EXPECT_EQ(fa.offset, fb.offset);
    EXPECT_EQ(fa.low, fb.low);
    EXPECT_EQ(fa.high, fb.high);
  }
  ASSERT_EQ(a.reset_options.size(), b.reset_options.size());
  for (size_t k = 0; k < a.reset_options.size(); ++k) {
    EXPECT_EQ(a.reset_options[k].name, b.reset_options[k].name);
    EXPECT_EQ(a.reset_options[k].unit, b.reset_options[k].unit);
    EXPECT_EQ(a.reset_options[k].low, b.reset_options[k].low);
    EXPECT_EQ(a.reset_options[k].high, b.reset_options[k].high);
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.workspace_low[i], b.workspace_low[i]);
    EXPECT_EQ(a.workspace_high[i], b.workspace_high[i]);
  }
  EXPECT_EQ(a.ee_step, b.ee_step);
  EXPECT_EQ(a.image_width, b.image_width);
  EXPECT_EQ(a.camera, b.camera);
  EXPECT_EQ(a.goal_achieved_field, b.goal_achieved_field);
  EXPECT_EQ(a.goal_reward, b.goal_reward);
  EXPECT_EQ(a.goal_threshold, b.goal_threshold);
  EXPECT_EQ(a.goal_terminates, b.goal_terminates);
}

TEST(NetSpecDocument, EveryEntryRoundTripsBitForBit) {
  ProbeBackend backend;
  EnvSpec s = backend.spec();
  // numbers that need all their digits, texts that need quoting
  s.physics_timestep = 0.1 + 0.2;
  s.control_timestep = 3 * s.physics_timestep;
  s.ee_step = 5e-324;
  s.ee_rot_step = 1.7976931348623157e308;
  s.workspace_low[0] = -0.0;
  s.model_name = "a \"quoted\" name: with\\ a colon, # and a tab\t";
  s.camera = "yes";  // a YAML 1.1 boolean as bare text
  s.joint_names[0] = "1";
  s.modes[0].unit = "N·m|N";
  s.goal_achieved_field = s.goal_desired_field = "qpos";
  s.goal_reward = "sparse";
  s.goal_threshold = 0.05;
  s.goal_terminates = true;
  const std::string text = EncodeSpecDocument(s);
  const EnvSpec back = DecodeSpecDocument(text);
  ExpectSameSpec(s, back);
  EXPECT_TRUE(std::signbit(back.workspace_low[0]));
  // deterministic: equal specs give equal bytes
  EXPECT_EQ(EncodeSpecDocument(back), text);
}

// the fuzzer's seeds (tests/fuzz/seeds/spec_document, spec_document_fuzzer) are documents the
// reader accepts, so the fuzzer starts past the parser
TEST(NetSpecDocument, FuzzSeedsAreValidDocuments) {
  const std::filesystem::path dir =
      std::filesystem::path(ARMENV_SOURCE_DIR) / "tests/fuzz/seeds/spec_document";
  int seeds = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(e.path(), std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    try {
      const EnvSpec s = DecodeSpecDocument(text);
      EXPECT_GE(s.obs_dim, 1) << e.path();
      EXPECT_EQ(EncodeSpecDocument(s), text) << e.path() << " is not as the server writes it";
    } catch (const SpecDocumentError& error) {
      ADD_FAILURE() << e.path() << ": " << error.what();
    }
    ++seeds;
  }
  EXPECT_GE(seeds, 2);
}

TEST(NetSpecDocument, DifferencesNameTheEntry) {
  ToyBackend a(2, 3), b(2, 3), c(2, 4);
  const std::string da = EncodeSpecDocument(a.spec());
  EXPECT_EQ(DescribeSpecDifferences(da, da), "");
  EnvSpec other = b.spec();
  other.task = "reach";
  other.modes[1].low[2] = -7;
  EXPECT_EQ(DescribeSpecDifferences(da, EncodeSpecDocument(other)),
            "task: none vs reach; modes[1].low[2]: -100.0 vs -7.0");
  const std::string d = DescribeSpecDifferences(da, EncodeSpecDocument(c.spec()), 1);
  EXPECT_EQ(d, "joint_names: 3 entries vs 4 entries");
}

TEST(NetSpecDocument, ADeclaredFieldAndOptionReachBothClients) {
  ProbeBackend backend;
  LcmTransport lcm{"memq://"};
  Server server(&backend, &lcm, ServerOptions{"probe"});
  Client client(&lcm, ClientOptions{"probe", kPatientMs, 3});
  // the C++ client
  const ServedSpec& spec = client.Spec();
  ExpectSameSpec(spec, backend.spec());
  const sim::ObservationField* f = spec.observation.Find("probe_force");
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->offset, backend.spec().obs_dim - 2);
  EXPECT_EQ(f->unit, "N");
  const sim::OptionDecl* o = spec.FindResetOption("probe_option");
  ASSERT_NE(o, nullptr);
  EXPECT_EQ(o->unit, "furlong");
  EXPECT_EQ(o->high, 0.30000000000000004);
  // the option is accepted within its range and refused outside it
  EXPECT_THROW(client.Reset({0}, {}, {{"probe_option", 0.5}}), RequestError);

  // the Python client, on the very reply bytes the server sent
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("armenv_spec_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  armenv_msgs::spec_reply_t reply{};
  reply.status = kStatusOk;
  reply.protocol_version = spec.protocol_version;
  reply.server_name = spec.server_name;
  reply.spec_hash = spec.spec_hash;
  reply.num_envs = spec.num_envs;
  reply.max_envs_per_request = spec.max_envs_per_request;
  reply.incarnation_id = spec.incarnation_id;
  reply.spec = spec.document;
  const std::vector<uint8_t> bytes = Encode(reply);
  {
    std::ofstream out(dir / "reply.bin", std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  }
  const std::string script =
      "import sys\n"
      "sys.path.insert(0, sys.argv[1] + '/scripts')\n"
      "sys.path.insert(0, sys.argv[1] + '/scripts/tests')\n"
      "import lcm_msgs as m\n"
      "from armenv_client.client import Spec\n"
      "s = Spec(m.spec_reply_t.decode(open(sys.argv[2], 'rb').read()))\n"
      "print(s.obs_fields['probe_force'], s.obs_units['probe_force'], s.obs_dim,\n"
      "      repr(s.obs_low[-2:].tolist()), repr(s.obs_high[-2:].tolist()))\n"
      "print(repr(s.reset_option_ranges['probe_option']), s.reset_option_units['probe_option'])\n";
  {
    std::ofstream out(dir / "probe.py");
    out << script;
  }
  const std::string command = "ARMENV_BUILD_DIR='" + std::string(ARMENV_BINARY_DIR) +
                              "' /usr/bin/python3 '" + (dir / "probe.py").string() + "' '" +
                              ARMENV_SOURCE_DIR + "' '" + (dir / "reply.bin").string() + "' > '" +
                              (dir / "out.txt").string() + "' 2>&1";
  const int rc = std::system(command.c_str());
  std::ifstream in(dir / "out.txt");
  const std::string printed((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::filesystem::remove_all(dir);
  ASSERT_EQ(rc, 0) << printed;
  const int n = backend.spec().obs_dim;
  EXPECT_EQ(printed, "(" + std::to_string(n - 2) + ", 2) N " + std::to_string(n) +
                         " [-2.5, -inf] [2.5, 1e-300]\n(-0.1, 0.30000000000000004) furlong\n");
}

}  // namespace
}  // namespace armenv::net
