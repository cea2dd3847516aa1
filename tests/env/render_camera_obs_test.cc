// Camera observations of the env (a render::Camera over Env::data()): images of the env's current
// state at the configured size, equal to an independent renderer's image of the same state,
// changing as the arm moves, identical for identical episodes, the same from one camera shared by
// many envs; every failure is an error result and the env goes on.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "env/render/camera.h"
#include "env/render/renderer.h"
#include "env/sim/env.h"

namespace armenv::sim {
namespace {

const std::string kArm = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/env_arm5.xml";
const std::string kGains =
    std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/env_arm5_controllers.yaml";
constexpr int kWidth = 84, kHeight = 84;
constexpr int kSteps = 25;
// a moved arm changes at least this fraction of the pixels
constexpr double kMinChangedFraction = 0.002;

std::shared_ptr<const ArmModel> Arm() { return ArmModel::Load(kArm, kGains, EnvConfig()); }

double ChangedFraction(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  size_t changed = 0;
  for (size_t i = 0; i < a.size(); i += 3) {
    changed += a[i] != b[i] || a[i + 1] != b[i + 1] || a[i + 2] != b[i + 2];
  }
  return static_cast<double>(changed) / (a.size() / 3);
}

// (env) => a camera of its model at the observation settings, or a failed test
std::unique_ptr<render::Camera> CameraOf(const Env& env, int width = kWidth, int height = kHeight) {
  std::unique_ptr<render::Camera> camera;
  const render::Status s = render::Camera::Create(
      env.model().mj(), render::ObservationRenderOptions(width, height), &camera);
  EXPECT_TRUE(s.ok()) << s.message();
  return camera;
}

TEST(CameraObservation, ImagesFollowTheEnvState) {
  Env env(Arm());
  const render::RenderOptions options = render::ObservationRenderOptions(kWidth, kHeight);
  std::unique_ptr<render::Camera> camera;
  render::Status s = render::Camera::Create(env.model().mj(), options, &camera);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(camera->image_size(), static_cast<size_t>(kWidth * kHeight * 3));
  EXPECT_EQ(camera->width(), kWidth);
  EXPECT_EQ(camera->height(), kHeight);
  EXPECT_EQ(camera->name(), render::kCameraReach);
  env.Reset(1);

  std::vector<uint8_t> first(camera->image_size()), later(camera->image_size());
  ASSERT_TRUE(camera->Observe(env.data(), first.data()).ok());
  // observing changes nothing: the numeric observation is the same before and after
  const std::vector<double> before = env.Observe();
  ASSERT_TRUE(camera->Observe(env.data(), later.data()).ok());
  EXPECT_EQ(env.Observe(), before);
  EXPECT_EQ(first, later);

  // an independent renderer of the same state draws the same image
  std::unique_ptr<render::Renderer> reference;
  ASSERT_TRUE(render::Renderer::Create(env.model().mj(), options, &reference).ok());
  render::Image expected;
  ASSERT_TRUE(reference->Render(env.data(), &expected).ok());
  EXPECT_EQ(expected.rgb, first);

  // the arm moves to a position target: the image changes
  for (int k = 0; k < kSteps; ++k) (void)env.Step(ActionMode::kPosition, {0.8, 0.6, -0.7, 0.9, 0});
  ASSERT_TRUE(camera->Observe(env.data(), later.data()).ok());
  EXPECT_GT(ChangedFraction(first, later), kMinChangedFraction);
}

TEST(CameraObservation, SameEpisodeSameImages) {
  Env a(Arm()), b(Arm());
  std::unique_ptr<render::Camera> ca = CameraOf(a), cb = CameraOf(b);
  ASSERT_TRUE(ca && cb);
  a.Reset(7);
  b.Reset(7);
  std::vector<uint8_t> ia(ca->image_size()), ib(cb->image_size());
  for (int k = 0; k < 5; ++k) {
    (void)a.Step(ActionMode::kTorque, {5, -5, 3, 1, 0});
    (void)b.Step(ActionMode::kTorque, {5, -5, 3, 1, 0});
    ASSERT_TRUE(ca->Observe(a.data(), ia.data()).ok());
    ASSERT_TRUE(cb->Observe(b.data(), ib.data()).ok());
    EXPECT_EQ(ia, ib) << "step " << k;
  }
}

// one camera over many envs' states (the server's way) draws what each env's own camera draws
TEST(CameraObservation, OneCameraDrawsManyEnvs) {
  auto arm = Arm();
  Env a(arm), b(arm);
  std::unique_ptr<render::Camera> shared = CameraOf(a), own_a = CameraOf(a), own_b = CameraOf(b);
  ASSERT_TRUE(shared && own_a && own_b);
  a.Reset(2);
  b.Reset(5);
  std::vector<uint8_t> sa(shared->image_size()), sb(sa.size()), oa(sa.size()), ob(sa.size());
  for (int k = 0; k < 8; ++k) {
    (void)a.Step(ActionMode::kPosition, {0.8, 0.6, -0.7, 0.9, 0});
    (void)b.Step(ActionMode::kPosition, {-0.8, -0.4, 0.7, -0.9, 0});
    ASSERT_TRUE(shared->Observe(a.data(), sa.data()).ok());
    ASSERT_TRUE(shared->Observe(b.data(), sb.data()).ok());
    ASSERT_TRUE(own_a->Observe(a.data(), oa.data()).ok());
    ASSERT_TRUE(own_b->Observe(b.data(), ob.data()).ok());
    EXPECT_EQ(sa, oa) << "step " << k;
    EXPECT_EQ(sb, ob) << "step " << k;
  }
  // the two envs are in different states, so the images tell them apart
  EXPECT_GT(ChangedFraction(sa, sb), kMinChangedFraction);
}

TEST(CameraObservation, FailuresAreErrorResultsAndTheEnvGoesOn) {
  Env env(Arm());
  env.Reset(3);
  std::unique_ptr<render::Camera> camera;
  render::RenderOptions bad = render::ObservationRenderOptions(0, 84);
  EXPECT_FALSE(render::Camera::Create(env.model().mj(), bad, &camera).ok());
  EXPECT_EQ(camera, nullptr);
  bad = render::ObservationRenderOptions();
  bad.camera = "no-such-camera";
  render::Status s = render::Camera::Create(env.model().mj(), bad, &camera);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("no-such-camera"), std::string::npos) << s.message();
  EXPECT_EQ(camera, nullptr);

  // the env steps as before, and a camera made later works
  StepResult r = env.Step(ActionMode::kTorque, {0, 0, 0, 0, 0});
  EXPECT_EQ(r.step_type, StepType::kMid);
  camera = CameraOf(env, 32, 24);
  ASSERT_TRUE(camera);
  std::vector<uint8_t> buffer(camera->image_size());
  EXPECT_EQ(buffer.size(), static_cast<size_t>(32 * 24 * 3));
  EXPECT_TRUE(camera->Observe(env.data(), buffer.data()).ok());
  EXPECT_FALSE(camera->Observe(env.data(), nullptr).ok());
  s = camera->Observe(nullptr, buffer.data());
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("null mjData"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace armenv::sim
