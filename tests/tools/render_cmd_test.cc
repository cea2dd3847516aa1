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

}  // namespace
