// Camera observations of the env: images of the env's current state at the configured size,
// equal to an independent renderer's image of the same state, changing as the arm moves,
// identical for identical episodes; every failure is an error result and the env goes on.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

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

TEST(CameraObservation, ImagesFollowTheEnvState) {
  Env env(Arm());
  EXPECT_FALSE(env.has_camera());
  EXPECT_EQ(env.image_size(), 0u);
  const render::RenderOptions options = render::ObservationRenderOptions(kWidth, kHeight);
  render::Status s = env.EnableCamera(options);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(env.image_size(), static_cast<size_t>(kWidth * kHeight * 3));
  env.Reset(1);

  std::vector<uint8_t> first(env.image_size()), later(env.image_size());
  ASSERT_TRUE(env.ObserveImage(first.data()).ok());
  // observing changes nothing: the numeric observation is the same before and after
  const std::vector<double> before = env.Observe();
  ASSERT_TRUE(env.ObserveImage(later.data()).ok());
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
  ASSERT_TRUE(env.ObserveImage(later.data()).ok());
  EXPECT_GT(ChangedFraction(first, later), kMinChangedFraction);
}

TEST(CameraObservation, SameEpisodeSameImages) {
  Env a(Arm()), b(Arm());
  ASSERT_TRUE(a.EnableCamera(render::ObservationRenderOptions(kWidth, kHeight)).ok());
  ASSERT_TRUE(b.EnableCamera(render::ObservationRenderOptions(kWidth, kHeight)).ok());
  a.Reset(7);
  b.Reset(7);
  std::vector<uint8_t> ia(a.image_size()), ib(b.image_size());
  for (int k = 0; k < 5; ++k) {
    (void)a.Step(ActionMode::kTorque, {5, -5, 3, 1, 0});
    (void)b.Step(ActionMode::kTorque, {5, -5, 3, 1, 0});
    ASSERT_TRUE(a.ObserveImage(ia.data()).ok());
    ASSERT_TRUE(b.ObserveImage(ib.data()).ok());
    EXPECT_EQ(ia, ib) << "step " << k;
  }
}

TEST(CameraObservation, FailuresAreErrorResultsAndTheEnvGoesOn) {
  Env env(Arm());
  env.Reset(3);
  std::vector<uint8_t> buffer(16);
  render::Status s = env.ObserveImage(buffer.data());
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("no camera"), std::string::npos) << s.message();

  render::RenderOptions bad = render::ObservationRenderOptions(0, 84);
  EXPECT_FALSE(env.EnableCamera(bad).ok());
  EXPECT_FALSE(env.has_camera());
  bad = render::ObservationRenderOptions();
  bad.camera = "no-such-camera";
  EXPECT_FALSE(env.EnableCamera(bad).ok());
  EXPECT_FALSE(env.has_camera());

  // the env steps as before, and a camera enabled later works
  StepResult r = env.Step(ActionMode::kTorque, {0, 0, 0, 0, 0});
  EXPECT_EQ(r.step_type, StepType::kMid);
  ASSERT_TRUE(env.EnableCamera(render::ObservationRenderOptions(32, 24)).ok());
  buffer.resize(env.image_size());
  EXPECT_TRUE(env.ObserveImage(buffer.data()).ok());
  EXPECT_FALSE(env.ObserveImage(nullptr).ok());
  env.DisableCamera();
  EXPECT_FALSE(env.ObserveImage(buffer.data()).ok());
}

}  // namespace
}  // namespace armenv::sim
