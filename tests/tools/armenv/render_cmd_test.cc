// `armenv render` end to end: a PNG of the requested size, exit codes 1/2 with one clear line,
// and the "what to install" message when EGL is missing (simulated with ARMENV_EGL_LIBRARY).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "env/render/image.h"

namespace {

// (file name) => a path in the test temp folder unique to this process (several checkouts may
// run the suite at once)
std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/armenv_" + std::to_string(getpid()) + "_" + name;
}

const std::string kArmenv = std::string(ARMENV_BINARY_DIR) + "/bin/armenv";
const std::string kArm = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/render_arm5.xml";
// an actuated arm with gains, for rollouts
const std::string kEnvArm = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/env_arm5.xml";
const std::string kEnvGains =
    std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/env_arm5_controllers.yaml";
constexpr int kRolloutSteps = 40;

struct Result {
  int code = -1;
  std::string output;  // stdout and stderr
};

// (shell command) => exit code and combined output
Result RunShell(const std::string& command) {
  const std::string log = TempPath("render_cmd_test_") +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".log";
  const int status = std::system((command + " >" + log + " 2>&1").c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  r.output = text.str();
  return r;
}

TEST(RenderCommand, WritesAPngOfTheRequestedSize) {
  const std::string out = TempPath("render_cmd_arm.png");
  Result r = RunShell(kArmenv + " render --model " + kArm +
                      " --q 0.3,0.5,0.4,-0.3,0 --width 200 --height 150 --frames -o " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  armenv::render::Image image;
  armenv::render::Status s = armenv::render::ReadPng(out, &image);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(image.width, 200);
  EXPECT_EQ(image.height, 150);
}

// --config composes the config's scene into the model and places its objects as a reset with
// --seed does: a big green box in front of the arm changes the picture, another seed moves it,
// and a bad config is one error line with exit code 1
TEST(RenderCommand, RendersTheConfigsScene) {
  const std::string config = TempPath("render_scene.yaml");
  {
    std::ofstream f(config);
    f << "scene:\n  table: {size: [0.6, 0.8], height: 0.3, position: [0.6, 0]}\n"
         "  objects:\n    - {name: box, shape: box, size: [0.2, 0.2, 0.2],\n"
         "       region: {low: [0.5, -0.2], high: [0.7, 0.2]}}\n";
  }
  auto render = [&](const std::string& extra, const std::string& name) {
    const std::string out = TempPath(name);
    Result r = RunShell(kArmenv + " render --model " + kEnvArm + extra +
                        " --camera reach --width 160 --height 120 -o " + out);
    EXPECT_EQ(r.code, 0) << r.output;
    armenv::render::Image image;
    EXPECT_TRUE(armenv::render::ReadPng(out, &image).ok());
    return image.rgb;
  };
  const auto plain = render("", "render_plain.png");
  const auto scene = render(" --config " + config, "render_scene.png");
  const auto scene_again = render(" --config " + config, "render_scene_again.png");
  const auto other = render(" --config " + config + " --seed 7", "render_scene_7.png");
  ASSERT_EQ(plain.size(), scene.size());
  EXPECT_NE(plain, scene);
  EXPECT_EQ(scene, scene_again);
  EXPECT_NE(scene, other);
  std::ofstream(config) << "scene:\n  tables: {}\n";
  Result bad = RunShell(kArmenv + " render --model " + kEnvArm + " --config " + config + " -o " +
                        TempPath("render_bad_scene.png"));
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_NE(bad.output.find("render_scene.yaml:2: unknown key 'scene.tables'"), std::string::npos)
      << bad.output;
}

TEST(RenderCommand, BadInputIsOneClearErrorWithExitCode) {
  const std::string out = TempPath("render_cmd_bad.png");
  Result wrong_q = RunShell(kArmenv + " render --model " + kArm + " --q 1,2 -o " + out);
  EXPECT_EQ(wrong_q.code, 1) << wrong_q.output;
  EXPECT_NE(wrong_q.output.find("nq = 5, got 2"), std::string::npos) << wrong_q.output;

  Result no_model = RunShell(kArmenv + " render -o " + out);
  EXPECT_EQ(no_model.code, 2) << no_model.output;

  Result bad_camera = RunShell(kArmenv + " render --model " + kArm + " --camera nope -o " + out);
  EXPECT_EQ(bad_camera.code, 1) << bad_camera.output;
  EXPECT_NE(bad_camera.output.find("no camera named 'nope'"), std::string::npos);

  Result missing_file = RunShell(kArmenv + " render --model /nonexistent.xml -o " + out);
  EXPECT_EQ(missing_file.code, 1) << missing_file.output;
  EXPECT_NE(missing_file.output.find("/nonexistent.xml"), std::string::npos);

  Result bad_size = RunShell(kArmenv + " render --model " + kArm + " --width -3 -o " + out);
  EXPECT_EQ(bad_size.code, 1) << bad_size.output;
  EXPECT_NE(bad_size.output.find("out of range"), std::string::npos) << bad_size.output;
}

TEST(RenderCommand, MissingEglSaysWhatToInstall) {
  const std::string out = TempPath("render_cmd_noegl.png");
  Result r = RunShell("ARMENV_EGL_LIBRARY=/nonexistent/libEGL.so.1 " + kArmenv +
                      " render --model " + kArm + " -o " + out);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("EGL"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("install"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("libegl-mesa0"), std::string::npos) << r.output;
  // one line, no crash
  EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << r.output;
}

// (video file) => the number of frames ffprobe decodes, -1 when it cannot read the file
int CountFrames(const std::string& path) {
  Result r = RunShell(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=nb_read_frames -of csv=p=0 '" +
      path + "'");
  if (r.code != 0) return -1;
  return std::atoi(r.output.c_str());
}

bool Exists(const std::string& path) {
  std::ifstream in(path);
  return in.good();
}

TEST(RolloutVideo, RecordsOneFramePerStepOrAtTheChosenRate) {
  const std::string h5 = TempPath("rollout_video.h5");
  const std::string rollout = kArmenv + " rollout --model " + kEnvArm + " --controllers " +
                              kEnvGains + " --policy pid-steps --max-episode-steps " +
                              std::to_string(kRolloutSteps) + " --out " + h5;
  // the control rate (50 Hz): the reset frame plus one per step
  const std::string mp4 = TempPath("rollout_video.mp4");
  Result r = RunShell(rollout + " --video " + mp4 + " --video-width 96 --video-height 72");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(CountFrames(mp4), kRolloutSteps + 1) << r.output;
  // 25 fps: every other step
  const std::string slow = TempPath("rollout_video_25.mp4");
  r = RunShell(rollout + " --video " + slow + " --video-fps 25 --video-width 96 --video-height 72");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(CountFrames(slow), kRolloutSteps / 2 + 1) << r.output;
  // faster than the control rate cannot be rendered from env steps
  r = RunShell(rollout + " --video " + slow + " --video-fps 100");
  EXPECT_EQ(r.code, 2) << r.output;
}

TEST(RolloutVideo, AVideoFailureNeverTakesTheRolloutDown) {
  const std::string h5 = TempPath("rollout_video_fail.h5");
  std::remove(h5.c_str());
  Result r = RunShell(kArmenv + " rollout --model " + kEnvArm + " --controllers " + kEnvGains +
                      " --policy pid-steps --max-episode-steps 20 --out " + h5 +
                      " --video /nonexistent-dir/v.mp4 --video-width 64 --video-height 48");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("video not written"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("episodes 1"), std::string::npos) << r.output;
  EXPECT_TRUE(Exists(h5)) << "the rollout's data is written anyway";

  // no EGL at all: same story
  std::remove(h5.c_str());
  r = RunShell("ARMENV_EGL_LIBRARY=/nonexistent/libEGL.so.1 " + kArmenv + " rollout --model " +
               kEnvArm + " --controllers " + kEnvGains +
               " --policy pid-steps --max-episode-steps 20 --out " + h5 + " --video " +
               TempPath("rollout_noegl.mp4"));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("libegl-mesa0"), std::string::npos) << r.output;
  EXPECT_TRUE(Exists(h5));
}

}  // namespace
