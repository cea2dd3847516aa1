// Randomisation over the wire (issue 16): the drawn values travel as the observation's dr_*
// fields, so the spec lists them and every reset and step reply carries them, bit-identical to
// the in-process Batch's; no LCM type changed.
#include <gtest/gtest.h>

#include <algorithm>

#include "env/net/client.h"
#include "env/net/server.h"
#include "env/net/sim_backend.h"
#include "env/sim/batch.h"

namespace armenv::net {
namespace {

constexpr int kPatientMs = 5000;
constexpr int kSteps = 30;

std::shared_ptr<const sim::ArmModel> DrawnArm() {
  const sim::EnvConfig config = sim::ParseEnvConfigYaml(R"(randomize:
  mass: {scale: {uniform: [0.8, 1.2]}}
  damping: {scale: {uniform: [0.5, 1.5]}}
  observation_noise: {qvel: {uniform: [0, 0.01]}}
task: {kind: reach}
max_episode_steps: 12
)");
  return sim::ArmModel::Load(std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.xml", "",
                             config);
}

TEST(NetRandomize, DrawnValuesTravelInTheSpecAndEveryReply) {
  auto arm = DrawnArm();
  SimBackend backend(arm, 2);
  sim::Batch reference(arm, 2);
  LcmTransport lcm{"memq://"};
  Server server(&backend, &lcm, ServerOptions{"drawn"});
  Client client(&lcm, ClientOptions{"drawn", kPatientMs, 3});
  const auto& spec = client.Spec();
  const sim::ObservationField* mass = spec.observation.Find("dr_mass");
  ASSERT_NE(mass, nullptr);
  const int mass_offset = mass->offset;
  EXPECT_EQ(mass->size, 6);  // the base and the five links
  EXPECT_NE(spec.observation.Find("dr_observation_noise_qvel"), nullptr);

  const int obs_dim = arm->observation_spec().size, nu = arm->nu();
  std::vector<int32_t> ids = {0, 1};
  std::vector<uint64_t> seeds = {5, 6};
  auto reply = client.Reset(ids, {5, 6});
  std::vector<double> obs(2 * obs_dim);
  reference.Reset(ids.data(), 2, seeds.data(), nullptr, obs.data());
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(reply.observation[i],
              std::vector<double>(&obs[i * obs_dim], &obs[(i + 1) * obs_dim]));
  }
  // the two envs drew different arms, each the one its seed gives
  EXPECT_NE(reply.observation[0][mass_offset], reply.observation[1][mass_offset]);
  std::vector<sim::StepResult> results(2);
  for (int k = 0; k < kSteps; ++k) {
    std::vector<double> flat(2 * nu);
    for (int i = 0; i < 2 * nu; ++i) flat[i] = 0.2 * ((k + i) % 5) - 0.4;
    std::vector<std::vector<double>> rows = {{flat.begin(), flat.begin() + nu},
                                             {flat.begin() + nu, flat.end()}};
    reply = client.Step(ids, kModePosition, rows);
    reference.Step(ids.data(), 2, sim::ActionMode::kPosition, flat.data(), 2 * nu, results.data(),
                   obs.data());
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(reply.observation[i],
                std::vector<double>(&obs[i * obs_dim], &obs[(i + 1) * obs_dim]))
          << "step " << k;
    }
  }
}

}  // namespace
}  // namespace armenv::net
