// Rendering tests: the arm renders to images that are not empty, not uniform and differ between
// poses; the default cameras frame the whole arm (checked on segmentation masks); framing agrees
// with MuJoCo's own camera; failures are error results.
#include "env/render/renderer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <string>
#include <thread>

#include "base/mujoco/mujoco_handles.h"
#include "env/render/framing.h"
#include "env/render/image.h"

namespace armenv::render {
namespace {

// (file name) => a path in the test temp folder unique to this process (several checkouts may
// run the suite at once)
std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/armenv_" + std::to_string(getpid()) + "_" + name;
}

// the arm the tests render
const std::string kArmPath = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/render_arm5.xml";
// the paper's arm (generated model in mjcf/models)
const std::string kPaperArmPath = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.xml";

// an image is "not uniform" when its luminance spread exceeds this (0-255 scale)
constexpr double kMinLuminanceStddev = 10;
// and it has at least this many distinct colours
constexpr size_t kMinDistinctColors = 50;
// two poses differ when at least this fraction of the pixels differ
constexpr double kMinChangedFraction = 0.005;
// the framed arm covers at least this fraction of the image (the framing is tight)
constexpr double kMinArmFraction = 0.01;
// framing cross-check tolerance, tangent units (MuJoCo keeps its GL camera in floats)
constexpr double kProjectionTolerance = 1e-5;
// bounds containment tolerance, m
constexpr double kBoundsTolerance = 1e-9;
constexpr int kRandomPoses = 6;

double LuminanceStddev(const Image& image) {
  double sum = 0, sum2 = 0;
  const size_t n = static_cast<size_t>(image.width) * image.height;
  for (size_t i = 0; i < n; ++i) {
    const double y =
        0.299 * image.rgb[3 * i] + 0.587 * image.rgb[3 * i + 1] + 0.114 * image.rgb[3 * i + 2];
    sum += y;
    sum2 += y * y;
  }
  const double mean = sum / n;
  return std::sqrt(std::max(0.0, sum2 / n - mean * mean));
}

size_t DistinctColors(const Image& image) {
  std::set<int> colors;
  for (size_t i = 0; i + 2 < image.rgb.size(); i += 3) {
    colors.insert(image.rgb[i] | image.rgb[i + 1] << 8 | image.rgb[i + 2] << 16);
  }
  return colors.size();
}

double ChangedFraction(const Image& a, const Image& b) {
  size_t changed = 0;
  const size_t n = static_cast<size_t>(a.width) * a.height;
  for (size_t i = 0; i < n; ++i) {
    changed += a.rgb[3 * i] != b.rgb[3 * i] || a.rgb[3 * i + 1] != b.rgb[3 * i + 1] ||
               a.rgb[3 * i + 2] != b.rgb[3 * i + 2];
  }
  return static_cast<double>(changed) / n;
}

// (model, data, rng) => a random pose inside the joint ranges, kinematics done
void RandomPose(const mjModel* m, mjData* d, std::mt19937* rng) {
  for (int j = 0; j < m->njnt; ++j) {
    const double lo = m->jnt_limited[j] ? m->jnt_range[2 * j] : -3.14159;
    const double hi = m->jnt_limited[j] ? m->jnt_range[2 * j + 1] : 3.14159;
    d->qpos[m->jnt_qposadr[j]] = std::uniform_real_distribution<double>(lo, hi)(*rng);
  }
  mj_forward(m, d);
}

struct MaskStats {
  size_t arm_pixels = 0;
  size_t border_pixels = 0;  // arm pixels on the outermost rows and columns
};

MaskStats Mask(const std::vector<int>& ids, int w, int h) {
  MaskStats s;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (ids[static_cast<size_t>(y) * w + x] < 0) continue;
      ++s.arm_pixels;
      s.border_pixels += x == 0 || y == 0 || x == w - 1 || y == h - 1;
    }
  }
  return s;
}

class RenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = LoadModelFile(kArmPath);
    data_ = MakeData(model_.get());
    mj_forward(model_.get(), data_.get());
  }
  std::unique_ptr<Renderer> Make(const RenderOptions& options) {
    std::unique_ptr<Renderer> r;
    Status s = Renderer::Create(model_.get(), options, &r);
    EXPECT_TRUE(s.ok()) << s.message();
    return r;
  }
  ModelPtr model_;
  DataPtr data_;
};

TEST_F(RenderTest, ImageIsNotEmptyNotUniformAndChangesWithThePose) {
  RenderOptions options;
  options.width = 320;
  options.height = 240;
  auto renderer = Make(options);
  ASSERT_NE(renderer, nullptr);

  Image first;
  ASSERT_TRUE(renderer->Render(data_.get(), &first).ok());
  ASSERT_EQ(first.width, 320);
  ASSERT_EQ(first.height, 240);
  ASSERT_EQ(first.rgb.size(), 320u * 240u * 3u);
  EXPECT_GT(LuminanceStddev(first), kMinLuminanceStddev);
  EXPECT_GT(DistinctColors(first), kMinDistinctColors);

  // a second pose, same camera: "reach" keeps the view fixed so only the arm moves
  options.camera = kCameraReach;
  auto fixed = Make(options);
  ASSERT_NE(fixed, nullptr);
  Image a, b;
  ASSERT_TRUE(fixed->Render(data_.get(), &a).ok());
  const double other_pose[5] = {1.5, 1.0, 1.2, 1.0, 0.5};
  ASSERT_EQ(model_->nq, 5);
  for (int i = 0; i < model_->nq; ++i) data_->qpos[i] = other_pose[i];
  mj_forward(model_.get(), data_.get());
  ASSERT_TRUE(fixed->Render(data_.get(), &b).ok());
  EXPECT_GT(ChangedFraction(a, b), kMinChangedFraction);

  // the same pose again gives the same bytes (the renderer keeps no hidden state)
  Image c;
  ASSERT_TRUE(fixed->Render(data_.get(), &c).ok());
  EXPECT_EQ(b.rgb, c.rgb);
}

// the acceptance test: the paper arm, rendered to PNG files at two poses, gives images
// that are not empty, not uniform, and differ
TEST(PaperArm, PngIsNotEmptyNotUniformAndDiffersBetweenPoses) {
  ModelPtr m = LoadModelFile(kPaperArmPath);
  DataPtr d = MakeData(m.get());
  ASSERT_EQ(m->nq, 5);
  RenderOptions options;
  options.width = 320;
  options.height = 240;
  options.camera = kCameraReach;  // one fixed view for both poses
  std::unique_ptr<Renderer> renderer;
  Status s = Renderer::Create(m.get(), options, &renderer);
  ASSERT_TRUE(s.ok()) << s.message();
  const double poses[2][5] = {{0, 0, 0, 0, 0}, {0.8, 0.5, 0.6, 0.3, 0}};
  Image images[2];
  for (int p = 0; p < 2; ++p) {
    for (int i = 0; i < 5; ++i) d->qpos[i] = poses[p][i];
    mj_forward(m.get(), d.get());
    Image rendered;
    ASSERT_TRUE(renderer->Render(d.get(), &rendered).ok());
    const std::string path = TempPath("paper_arm_pose" + std::to_string(p) + ".png");
    ASSERT_TRUE(WritePng(rendered, path).ok());
    ASSERT_TRUE(ReadPng(path, &images[p]).ok());
    std::remove(path.c_str());
    ASSERT_EQ(images[p].width, 320);
    ASSERT_EQ(images[p].height, 240);
    EXPECT_GT(LuminanceStddev(images[p]), kMinLuminanceStddev) << "pose " << p;
    EXPECT_GT(DistinctColors(images[p]), kMinDistinctColors) << "pose " << p;
  }
  EXPECT_GT(ChangedFraction(images[0], images[1]), kMinChangedFraction);
}

TEST_F(RenderTest, PngOfTheArmRoundTrips) {
  RenderOptions options;
  options.width = 160;
  options.height = 120;
  auto renderer = Make(options);
  ASSERT_NE(renderer, nullptr);
  Image image, back;
  ASSERT_TRUE(renderer->Render(data_.get(), &image).ok());
  const std::string path = TempPath("render_test_arm.png");
  Status written = WritePng(image, path);
  ASSERT_TRUE(written.ok()) << written.message();
  Status read = ReadPng(path, &back);
  ASSERT_TRUE(read.ok()) << read.message();
  EXPECT_EQ(back.width, image.width);
  EXPECT_EQ(back.height, image.height);
  EXPECT_EQ(back.rgb, image.rgb);
  std::vector<uint8_t> png;
  ASSERT_TRUE(EncodePng(image, &png).ok());
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');  // the PNG signature: \x89 P N G
  EXPECT_EQ(png[2], 'N');
}

TEST_F(RenderTest, PoseCameraFramesTheWholeArmAtRandomPoses) {
  RenderOptions options;
  options.width = 160;
  options.height = 120;
  options.samples = 0;
  auto renderer = Make(options);
  ASSERT_NE(renderer, nullptr);
  std::mt19937 rng(7);
  for (int trial = 0; trial < kRandomPoses; ++trial) {
    RandomPose(model_.get(), data_.get(), &rng);
    std::vector<int> ids;
    Status s = renderer->RenderSegmentation(data_.get(), &ids);
    ASSERT_TRUE(s.ok()) << s.message();
    const MaskStats stats = Mask(ids, options.width, options.height);
    EXPECT_EQ(stats.border_pixels, 0u) << "arm cut by the image border, pose " << trial;
    EXPECT_GT(stats.arm_pixels, kMinArmFraction * options.width * options.height)
        << "arm too small in the frame, pose " << trial;
    // every geom id belongs to the model
    for (int id : ids) ASSERT_LT(id, model_->ngeom);
  }
}

TEST_F(RenderTest, ReachCameraKeepsTheArmInViewAtRandomPoses) {
  RenderOptions options;
  options.width = 120;
  options.height = 90;
  options.samples = 0;
  options.camera = kCameraReach;
  auto renderer = Make(options);
  ASSERT_NE(renderer, nullptr);
  std::mt19937 rng(11);
  for (int trial = 0; trial < kRandomPoses; ++trial) {
    RandomPose(model_.get(), data_.get(), &rng);
    std::vector<int> ids;
    ASSERT_TRUE(renderer->RenderSegmentation(data_.get(), &ids).ok());
    const MaskStats stats = Mask(ids, options.width, options.height);
    EXPECT_EQ(stats.border_pixels, 0u) << "pose " << trial;
    EXPECT_GT(stats.arm_pixels, 0u) << "pose " << trial;
  }
}

TEST_F(RenderTest, ModelCameraAndLinkFramesRender) {
  RenderOptions options;
  options.width = 96;
  options.height = 96;
  options.camera = "side";
  options.link_frames = true;
  auto renderer = Make(options);
  ASSERT_NE(renderer, nullptr);
  Image with_frames, without;
  ASSERT_TRUE(renderer->Render(data_.get(), &with_frames).ok());
  options.link_frames = false;
  auto plain = Make(options);
  ASSERT_NE(plain, nullptr);
  ASSERT_TRUE(plain->Render(data_.get(), &without).ok());
  EXPECT_GT(ChangedFraction(with_frames, without), 0.0);
}

TEST_F(RenderTest, TwoRenderersOnTwoThreadsMatchOneThread) {
  RenderOptions options;
  options.width = 64;
  options.height = 48;
  auto r1 = Make(options);
  auto r2 = Make(options);
  ASSERT_TRUE(r1 && r2);
  Image expected;
  ASSERT_TRUE(r1->Render(data_.get(), &expected).ok());
  Image got1, got2;
  bool ok1 = false, ok2 = false;
  std::thread t1([&] { ok1 = r1->Render(data_.get(), &got1).ok(); });
  std::thread t2([&] { ok2 = r2->Render(data_.get(), &got2).ok(); });
  t1.join();
  t2.join();
  EXPECT_TRUE(ok1 && ok2);
  EXPECT_EQ(got1.rgb, expected.rgb);
  EXPECT_EQ(got2.rgb, expected.rgb);
}

TEST_F(RenderTest, FailuresAreErrorResults) {
  std::unique_ptr<Renderer> r;
  RenderOptions bad;
  bad.width = 0;
  Status s = Renderer::Create(model_.get(), bad, &r);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("out of range"), std::string::npos) << s.message();
  EXPECT_EQ(r, nullptr);

  bad = RenderOptions();
  bad.width = kMaxImageSize + 1;
  EXPECT_FALSE(Renderer::Create(model_.get(), bad, &r).ok());

  bad = RenderOptions();
  bad.camera = "nope";
  s = Renderer::Create(model_.get(), bad, &r);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("nope"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("side"), std::string::npos) << "lists the model's cameras";

  bad = RenderOptions();
  bad.elevation = std::nan("");
  EXPECT_FALSE(Renderer::Create(model_.get(), bad, &r).ok());
  EXPECT_FALSE(Renderer::Create(nullptr, RenderOptions(), &r).ok());

  // a good renderer refuses null data and segmentation with anti-aliasing, and keeps working
  RenderOptions small;
  small.width = 32;
  small.height = 32;
  auto good = Make(small);
  ASSERT_NE(good, nullptr);
  Image image;
  EXPECT_FALSE(good->Render(nullptr, &image).ok());
  std::vector<int> ids;
  EXPECT_FALSE(good->RenderSegmentation(data_.get(), &ids).ok());
  EXPECT_TRUE(good->Render(data_.get(), &image).ok());

  // PNG errors name the file
  s = WritePng(image, "/nonexistent-dir/x.png");
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/nonexistent-dir/x.png"), std::string::npos) << s.message();
  Image empty;
  EXPECT_FALSE(WritePng(empty, TempPath("empty.png")).ok());
  EXPECT_FALSE(ReadPng(kArmPath, &image).ok());  // not a PNG
}

// FitBox must agree with MuJoCo's own camera (mjv_updateCamera): every box corner, projected
// with MuJoCo's camera position and axes, falls inside the field of view, and at least one
// touches its edge (the fit is tight, within the margin).
TEST(Framing, FitBoxAgreesWithMujocoCamera) {
  InitMujoco();
  ModelPtr m = LoadModelFile(kArmPath);
  DataPtr d = MakeData(m.get());
  mj_forward(m.get(), d.get());
  mjvScene scene;
  mjv_defaultScene(&scene);
  mjv_makeScene(m.get(), &scene, 10);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> coord(-2, 2), extent(0.01, 1.5), azimuth(-180, 180),
      elevation(-80, 80), aspect(0.5, 2.5);
  for (int trial = 0; trial < 50; ++trial) {
    Box box;
    for (int k = 0; k < 3; ++k) {
      box.lo[k] = coord(rng);
      box.hi[k] = box.lo[k] + extent(rng);
    }
    const double ratio = aspect(rng);
    const double margin = 1.0;
    const FreeView view =
        FitBox(box, m->vis.global.fovy, ratio, azimuth(rng), elevation(rng), margin);
    mjvCamera cam;
    mjv_defaultCamera(&cam);
    cam.type = mjCAMERA_FREE;
    for (int k = 0; k < 3; ++k) cam.lookat[k] = view.lookat[k];
    cam.distance = view.distance;
    cam.azimuth = view.azimuth;
    cam.elevation = view.elevation;
    mjv_updateCamera(m.get(), d.get(), &cam, &scene);
    // the mono camera mjr_render uses: the average of the two stereo eyes
    const mjvGLCamera gl = mjv_averageCamera(&scene.camera[0], &scene.camera[1]);
    double right[3] = {gl.forward[1] * gl.up[2] - gl.forward[2] * gl.up[1],
                       gl.forward[2] * gl.up[0] - gl.forward[0] * gl.up[2],
                       gl.forward[0] * gl.up[1] - gl.forward[1] * gl.up[0]};
    const double tan_v = std::tan(0.5 * m->vis.global.fovy * 3.14159265358979323846 / 180);
    const double tan_h = tan_v * ratio;
    double worst = 0;
    for (int corner = 0; corner < 8; ++corner) {
      double rel[3];
      for (int k = 0; k < 3; ++k) {
        rel[k] = ((corner >> k & 1) ? box.hi[k] : box.lo[k]) - gl.pos[k];
      }
      const double z = rel[0] * gl.forward[0] + rel[1] * gl.forward[1] + rel[2] * gl.forward[2];
      const double x = rel[0] * right[0] + rel[1] * right[1] + rel[2] * right[2];
      const double y = rel[0] * gl.up[0] + rel[1] * gl.up[1] + rel[2] * gl.up[2];
      ASSERT_GT(z, 0) << "corner behind the camera, trial " << trial;
      worst = std::max({worst, std::fabs(x) / z / tan_h, std::fabs(y) / z / tan_v});
    }
    EXPECT_LE(worst, 1 + kProjectionTolerance) << "trial " << trial;
    EXPECT_GE(worst, 1 - kProjectionTolerance) << "fit not tight, trial " << trial;
  }
  mjv_freeScene(&scene);
}

TEST(Framing, ReachBoundsHoldEveryRandomPose) {
  InitMujoco();
  ModelPtr m = LoadModelFile(kArmPath);
  DataPtr d = MakeData(m.get());
  mj_kinematics(m.get(), d.get());
  const Box reach = ReachBounds(m.get(), d.get(), -1e9);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    RandomPose(m.get(), d.get(), &rng);
    const Box pose = PoseBounds(m.get(), d.get(), nullptr);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(reach.lo[k], pose.lo[k] + kBoundsTolerance);
      EXPECT_GE(reach.hi[k], pose.hi[k] - kBoundsTolerance);
    }
  }
}

}  // namespace
}  // namespace armenv::render
