// Camera images over the protocol (image_request_t / image_reply_t) on the real env over
// memq://: the spec announces the camera, an image is exactly what an independent renderer
// draws of the same env state, images follow the envs through resets and steps and through a
// lossy transport, and every failure (no camera, unknown env, a renderer that fails or throws,
// a size that cannot fit one message) is an error reply or a refused start, never a crash.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "env/net/client.h"
#include "env/net/server.h"
#include "env/net/sim_backend.h"
#include "env/render/renderer.h"

namespace armenv::net {
namespace {

constexpr int kWidth = 84, kHeight = 84;
constexpr int kPatientMs = 5000;
// a moved arm changes at least this fraction of the pixels (as in render_camera_obs_test)
constexpr double kMinChangedFraction = 0.002;

const std::string kArm = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/env_arm5.xml";
const std::string kGains =
    std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/env_arm5_controllers.yaml";

std::shared_ptr<const sim::ArmModel> Arm() {
  return sim::ArmModel::Load(kArm, kGains, sim::EnvConfig());
}

double ChangedFraction(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  size_t changed = 0;
  for (size_t i = 0; i + 2 < a.size(); i += 3) {
    changed += a[i] != b[i] || a[i + 1] != b[i + 1] || a[i + 2] != b[i + 2];
  }
  return static_cast<double>(changed) / static_cast<double>(a.size() / 3);
}

// (renderer, env) => the image an independent renderer draws of the env's current state
std::vector<uint8_t> Expected(render::Renderer& renderer, const sim::Env& env) {
  render::Image image;
  const render::Status s = renderer.Render(env.data(), &image);
  EXPECT_TRUE(s.ok()) << s.message();
  return image.rgb;
}

int8_t StatusOfImage(Client& client, int32_t env_id) {
  try {
    (void)client.Image(env_id);
  } catch (const RequestError& e) {
    return e.status();
  }
  return kStatusOk;
}

TEST(NetImage, ServerWithoutCameraAnswersFailedPreconditionAndKeepsServing) {
  SimBackend backend(Arm(), 1);
  LcmTransport lcm{"memq://"};
  Server server(&backend, &lcm, ServerOptions{"nocam"});
  Client client(&lcm, ClientOptions{"nocam", kPatientMs, 3});
  EXPECT_EQ(client.Spec().image_width, 0);
  EXPECT_EQ(client.Spec().image_height, 0);
  EXPECT_EQ(client.Spec().camera, "");
  EXPECT_EQ(StatusOfImage(client, 0), kStatusFailedPrecondition);
  // the next valid requests succeed
  client.Reset({0}, {1});
  const auto r = client.Step({0}, kModeTorque, {std::vector<double>(backend.spec().action_dim)});
  EXPECT_EQ(r.num_envs, 1);
  EXPECT_EQ(server.counters().images, 0);
}

TEST(NetImage, ImagesAreTheEnvsCurrentStateThroughALossyTransport) {
  auto arm = Arm();
  SimBackend backend(arm, 2);
  const render::RenderOptions options = render::ObservationRenderOptions(kWidth, kHeight);
  render::Status s = backend.EnableCamera(options);
  ASSERT_TRUE(s.ok()) << s.message();
  std::unique_ptr<render::Renderer> reference;
  ASSERT_TRUE(render::Renderer::Create(arm->mj(), options, &reference).ok());

  LcmTransport lcm{"memq://"};
  FaultyTransport server_side(&lcm, 0.25, 0.25, 21, "ARMENV/");
  FaultyTransport client_side(&lcm, 0.25, 0.25, 22, "ARMENV/");
  Server server(&backend, &server_side, ServerOptions{"cam"});
  Client client(&client_side, ClientOptions{"cam", 20, 200});
  const auto& spec = client.Spec();
  EXPECT_EQ(spec.image_width, kWidth);
  EXPECT_EQ(spec.image_height, kHeight);
  EXPECT_EQ(spec.camera, "reach");

  // before any reset: the model's initial pose, already drawable
  const auto first = client.Image(1);
  EXPECT_EQ(first.env_id, 1);
  EXPECT_EQ(first.width, kWidth);
  EXPECT_EQ(first.height, kHeight);
  EXPECT_EQ(first.channels, 3);
  ASSERT_EQ(first.num_bytes, kWidth * kHeight * 3);
  EXPECT_EQ(first.pixels, Expected(*reference, backend.batch().env(1)));

  // two envs in different poses: each image is its own env's, and they differ
  client.Reset({0, 1}, {1, 2}, {{"q_joint2", 0.9}, {"q_joint3", -1.0}});
  client.Reset({1}, {3});
  const auto a = client.Image(0), b = client.Image(1);
  EXPECT_EQ(a.pixels, Expected(*reference, backend.batch().env(0)));
  EXPECT_EQ(b.pixels, Expected(*reference, backend.batch().env(1)));
  EXPECT_GT(ChangedFraction(a.pixels, b.pixels), kMinChangedFraction);

  // after steps the image follows the state; asking for it steps nothing
  const int nu = backend.spec().action_dim;
  std::vector<double> target(nu, 0.0);
  target[0] = 1.0;
  for (int k = 0; k < 10; ++k) client.Step({0}, kModePosition, {target});
  const auto moved = client.Image(0);
  EXPECT_EQ(moved.episode_step, 10);
  EXPECT_DOUBLE_EQ(moved.sim_time, backend.batch().env(0).data()->time);
  EXPECT_EQ(moved.pixels, Expected(*reference, backend.batch().env(0)));
  EXPECT_GT(ChangedFraction(a.pixels, moved.pixels), kMinChangedFraction);
  EXPECT_EQ(backend.batch().env(0).episode_step(), 10);
  EXPECT_EQ(server.counters().env_steps, 10);  // retried steps were not doubled

  EXPECT_EQ(StatusOfImage(client, 2), kStatusNotFound);
  EXPECT_EQ(StatusOfImage(client, -1), kStatusNotFound);
  EXPECT_GE(server.counters().duplicates + client.stats().retries, 1);
}

// a backend whose renderer fails (or throws something unexpected) on env 1
class FailingCameraBackend : public SimBackend {
 public:
  using SimBackend::SimBackend;
  void Image(int32_t env_id, armenv_msgs::image_reply_t* out) override {
    if (env_id == 1) throw StatusError(StatusCode::kInternal, "env 1: rendering failed: GL lost");
    if (env_id == 2) throw std::runtime_error("driver exploded");
    SimBackend::Image(env_id, out);
  }
};

TEST(NetImage, RenderingFailuresAreErrorRepliesAndTheServerGoesOn) {
  FailingCameraBackend backend(Arm(), 3);
  ASSERT_TRUE(backend.EnableCamera(render::ObservationRenderOptions(kWidth, kHeight)).ok());
  LcmTransport lcm{"memq://"};
  Server server(&backend, &lcm, ServerOptions{"failcam"});
  Client client(&lcm, ClientOptions{"failcam", kPatientMs, 3});
  try {
    (void)client.Image(1);
    ADD_FAILURE() << "no error for a failed rendering";
  } catch (const RequestError& e) {
    EXPECT_EQ(e.status(), kStatusInternal);
    EXPECT_NE(std::string(e.what()).find("GL lost"), std::string::npos) << e.what();
  }
  EXPECT_EQ(StatusOfImage(client, 2), kStatusInternal);
  EXPECT_EQ(client.Image(0).num_bytes, kWidth * kHeight * 3);
  client.Reset({0, 1, 2});
  EXPECT_EQ(
      client.Step({1}, kModeTorque, {std::vector<double>(backend.spec().action_dim)}).num_envs, 1);
  EXPECT_EQ(server.counters().images, 1);
  EXPECT_EQ(server.counters().errors, 2);
}

TEST(NetImage, CameraTooLargeForOneMessageIsRefusedAtStart) {
  SimBackend backend(Arm(), 1);
  ASSERT_TRUE(backend.EnableCamera(render::ObservationRenderOptions(160, 160)).ok());
  LcmTransport lcm{"memq://"};
  try {
    Server server(&backend, &lcm, ServerOptions{"bigcam"});
    ADD_FAILURE() << "a 160x160 camera was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("160x160"), std::string::npos) << e.what();
  }
  // the largest square that fits is served
  SimBackend fits(Arm(), 1);
  ASSERT_TRUE(fits.EnableCamera(render::ObservationRenderOptions(140, 140)).ok());
  Server server(&fits, &lcm, ServerOptions{"maxcam"});
  Client client(&lcm, ClientOptions{"maxcam", kPatientMs, 3});
  EXPECT_EQ(client.Image(0).num_bytes, 140 * 140 * 3);
}

TEST(NetImage, BadCameraIsAnErrorStatusAndLeavesNoCamera) {
  SimBackend backend(Arm(), 1);
  render::RenderOptions options = render::ObservationRenderOptions(kWidth, kHeight);
  options.camera = "no_such_camera";
  const render::Status s = backend.EnableCamera(options);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("no_such_camera"), std::string::npos) << s.message();
  EXPECT_EQ(backend.spec().image_width, 0);
}

}  // namespace
}  // namespace armenv::net
