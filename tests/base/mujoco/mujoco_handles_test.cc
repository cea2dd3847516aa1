#include "base/mujoco/mujoco_handles.h"

#include <gtest/gtest.h>

namespace armenv {
namespace {

constexpr char kPendulum[] = R"(<mujoco>
  <worldbody><body><joint name="j" type="hinge"/><geom size="0.1" mass="1"/></body></worldbody>
</mujoco>)";

TEST(MujocoHandles, LoadsFromStringAndSteps) {
  ModelPtr m = LoadModelString(kPendulum);
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->njnt, 1);
  DataPtr d = MakeData(m.get());
  mj_step(m.get(), d.get());
  EXPECT_GT(d->time, 0);
}

TEST(MujocoHandles, BadXmlThrowsWithMujocoText) {
  try {
    (void)LoadModelString(
        "<mujoco><worldbody><body><joint type=\"nope\"/></body></worldbody></mujoco>", "bad.xml");
    FAIL() << "expected MujocoError";
  } catch (const MujocoError& e) {
    std::string what = e.what();
    EXPECT_NE(what.find("bad.xml"), std::string::npos) << what;
    EXPECT_NE(what.find("nope"), std::string::npos) << what;
  }
}

TEST(MujocoHandles, MissingFileThrows) {
  EXPECT_THROW((void)LoadModelFile("/nonexistent/model.xml"), MujocoError);
}

TEST(MujocoHandles, FatalEngineErrorBecomesException) {
  InitMujoco();
  EXPECT_THROW(mju_error("deliberate"), MujocoError);
}

}  // namespace
}  // namespace armenv
