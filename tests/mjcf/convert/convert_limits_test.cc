// The converter at its limits (issue 13): loops of joints and unattached links, magnitudes no
// robot has, massless moving links with MuJoCo-style mass and inertia bounds, meshes that are
// no regular files, trees deeper than MuJoCo's XML reader nests, and large trees.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "mjcf/convert/convert.h"
#include "tests/mjcf/convert/convert_test_util.h"

namespace armenv::convert {
namespace {

namespace fs = std::filesystem;
using testing::LoadAndRun;
using testing::TestData;

// a link with a small valid inertial
std::string Link(const std::string& name, const std::string& mass = "1",
                 const std::string& origin = "0 0 0") {
  return "<link name=\"" + name + "\"><inertial><origin xyz=\"" + origin + "\"/><mass value=\"" +
         mass + "\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" " +
         "iyz=\"0\"/></inertial></link>\n";
}

std::string Joint(const std::string& name, const std::string& parent, const std::string& child,
                  const std::string& xyz = "0 0 0.1") {
  return "<joint name=\"" + name + "\" type=\"revolute\"><parent link=\"" + parent +
         "\"/><child link=\"" + child + "\"/><origin xyz=\"" + xyz +
         "\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" "
         "velocity=\"1\"/></joint>\n";
}

std::string Robot(const std::string& body) { return "<robot name=\"r\">\n" + body + "</robot>\n"; }

// (URDF text, options) => the ConvertError message; fails the test when it converts
std::string Error(const std::string& urdf, const ConvertOptions& options = {}) {
  try {
    (void)ConvertUrdfString(urdf, "t.urdf", ".", options);
  } catch (const ConvertError& e) {
    return e.what();
  }
  ADD_FAILURE() << "converted but should not:\n" << urdf;
  return "";
}

TEST(ConvertLimits, ALoopThroughTheRootAndAnUnattachedLinkAreNamed) {
  // base -> l1 -> l2 -> base leaves no link without a parent but `lone`, which urdfdom then
  // takes as the root: the conversion used to succeed with one body
  const std::string urdf =
      Robot(Link("base") + Link("l1") + Link("l2") + Link("lone") + Joint("j1", "base", "l1") +
            Joint("j2", "l1", "l2") + Joint("j3", "l2", "base"));
  const std::string e = Error(urdf);
  EXPECT_NE(e.find("joint 'j3': closes a loop of joints base -> l1 -> l2 -> base"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("link 'lone', the only one without a parent, is attached to nothing"),
            std::string::npos)
      << e;
  EXPECT_EQ(e.rfind("t.urdf:", 0), 0u) << e;
  // a loop below a proper root, with the root's own tree intact
  const std::string below =
      Robot(Link("root") + Link("a") + Link("b") + Link("c") + Joint("ja", "root", "a") +
            Joint("jb", "b", "c") + Joint("jc", "c", "b"));
  const std::string e2 = Error(below);
  EXPECT_NE(e2.find("closes a loop of joints b -> c -> b"), std::string::npos) << e2;
  EXPECT_EQ(e2.find("attached to nothing"), std::string::npos) << e2;
}

TEST(ConvertLimits, MassesAndOriginsNoRobotHasAreRefused) {
  // 1e308 is finite: it used to convert and diverge at step 0
  const std::string joints = Joint("j", "base", "arm");
  EXPECT_NE(Error(Robot(Link("base") + Link("arm", "1e308") + joints))
                .find("link 'arm': <inertial> mass 1e+308 is beyond 1e+09 kg"),
            std::string::npos);
  EXPECT_NE(Error(Robot(Link("base") + Link("arm", "1", "1e308 0 0") + joints))
                .find("link 'arm': <inertial> <origin> xyz is beyond 1e+06 m"),
            std::string::npos);
  EXPECT_NE(Error(Robot(Link("base") + Link("arm") + Joint("j", "base", "arm", "0 -1e308 0")))
                .find("joint 'j': <origin> xyz is beyond 1e+06 m"),
            std::string::npos);
  // the largest values allowed still convert and run
  const std::string ok =
      Robot(Link("base") + Link("arm", "1e3", "0 0 1e2") + Joint("j", "base", "arm", "0 0 1e3"));
  ModelPtr m = LoadAndRun(ConvertUrdfString(ok, "t.urdf", ".", {}).mjcf);
  EXPECT_EQ(m->nbody, 3);
}

TEST(ConvertLimits, BoundMassAndInertiaGiveAMasslessMovingLinkMujocosMinimum) {
  // off by default: the error names the options that would make it convert
  const std::string urdf = Robot(Link("base") + "<link name=\"frame\"/>\n" + Link("tip", "1e-6") +
                                 Joint("j1", "base", "frame") + Joint("j2", "frame", "tip"));
  const std::string e = Error(urdf);
  EXPECT_NE(e.find("link 'frame': moved by joint 'j1' but has no <inertial>"), std::string::npos)
      << e;
  EXPECT_NE(e.find("--bound-mass and --bound-inertia"), std::string::npos) << e;
  // one bound alone does not make a moving body physical
  ConvertOptions mass_only;
  mass_only.bound_mass = 0.01;
  EXPECT_NE(Error(urdf, mass_only).find("--bound-mass and --bound-inertia"), std::string::npos);
  // both: the massless body gets them, the light one is raised, the heavy one is untouched
  ConvertOptions o;
  o.bound_mass = 0.01;
  o.bound_inertia = 1e-5;
  ConvertResult r = ConvertUrdfString(urdf, "t.urdf", ".", o);
  ModelPtr m = LoadAndRun(r.mjcf);
  const int frame = mj_name2id(m.get(), mjOBJ_BODY, "frame");
  const int tip = mj_name2id(m.get(), mjOBJ_BODY, "tip");
  const int base = mj_name2id(m.get(), mjOBJ_BODY, "base");
  ASSERT_GT(frame, 0);
  EXPECT_EQ(m->body_mass[frame], 0.01);
  EXPECT_EQ(m->body_inertia[3 * frame], 1e-5);
  EXPECT_EQ(m->body_mass[tip], 0.01);
  EXPECT_EQ(m->body_inertia[3 * tip + 2], 0.01);  // above the bound already
  EXPECT_EQ(m->body_mass[base], 1);
  bool warned = false;
  for (const std::string& w : r.warnings) {
    warned |=
        w.find("raised the mass or inertia of 2 link(s): 'frame', 'tip'") != std::string::npos;
  }
  EXPECT_TRUE(warned);
  // bad bounds are option errors
  ConvertOptions negative;
  negative.bound_mass = -1;
  EXPECT_NE(Error(urdf, negative).find("option bound-mass: must be a number >= 0"),
            std::string::npos);
}

TEST(ConvertLimits, BoundsMakeBullet3sWidowxConvert) {
  const std::string corpus = testing::CorpusDir();
  if (corpus.empty()) {
    GTEST_SKIP() << "URDF corpus not found: set ARMENV_URDF_CORPUS or put it at "
                    "../shared/urdf_corpus next to the source tree";
  }
  const std::string path = corpus + "/bullet3/data/widowx/widowx.urdf";
  ConvertOptions o;
  o.use_ros_package_path = false;
  try {
    (void)ConvertUrdfFile(path, o);
    ADD_FAILURE() << "widowx converted without bounds";
  } catch (const ConvertError& e) {
    EXPECT_NE(std::string(e.what()).find("--bound-mass and --bound-inertia"), std::string::npos)
        << e.what();
  }
  o.bound_mass = 1e-3;
  o.bound_inertia = 1e-6;
  ModelPtr m = LoadAndRun(ConvertUrdfFile(path, o).mjcf);
  const int aux = mj_name2id(m.get(), mjOBJ_BODY, "gripper_aux_link");
  ASSERT_GT(aux, 0);
  EXPECT_EQ(m->body_mass[aux], 1e-3);
  EXPECT_EQ(m->njnt, 8);  // 5 arm joints, the gripper's revolute and its two fingers
}

TEST(ConvertLimits, AMeshThatIsAFifoOrADirectoryIsNamedAsSuch) {
  const fs::path dir =
      fs::path(ARMENV_BINARY_DIR) / "tests" / ("convert_limits_mesh_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "folder.stl");
  ASSERT_EQ(mkfifo((dir / "pipe.stl").c_str(), 0600), 0);
  for (const auto& [file, kind] :
       {std::pair<std::string, std::string>{"pipe.stl", "is a FIFO, not a regular file"},
        {"folder.stl", "is a directory, not a regular file"}}) {
    const std::string urdf =
        Robot(Link("base") +
              "<link name=\"arm\"><inertial><mass value=\"1\"/><inertia "
              "ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial><visual>"
              "<geometry><mesh filename=\"" +
              file + "\"/></geometry></visual></link>\n" + Joint("j", "base", "arm"));
    try {
      (void)ConvertUrdfString(urdf, "t.urdf", dir.string(), {});
      ADD_FAILURE() << file << " converted";
    } catch (const ConvertError& err) {
      const std::string what = err.what();
      EXPECT_NE(what.find("mesh file " + (dir / file).string() + " " + kind), std::string::npos)
          << what;
      EXPECT_EQ(what.find("not found"), std::string::npos) << what;
    }
  }
  fs::remove_all(dir);
}

// (links) => a serial chain base -> l1 -> ... -> l{links - 1}
std::string Chain(int links) {
  std::string body = Link("l0");
  for (int i = 1; i < links; ++i) {
    body += Link("l" + std::to_string(i)) +
            Joint("j" + std::to_string(i), "l" + std::to_string(i - 1), "l" + std::to_string(i));
  }
  return Robot(body);
}

TEST(ConvertLimits, TreesDeeperThanMujocosXmlNestingAreReportedAsSuch) {
  // within the limit: converts and compiles
  const ConvertResult shallow = ConvertUrdfString(Chain(kMaxMujocoBodyDepth), "t.urdf", ".", {});
  EXPECT_NO_THROW(CheckCompiles(shallow.mjcf, "t.urdf"));
  // one deeper: the text is written, and the check names the limit and the depth
  const ConvertResult deep = ConvertUrdfString(Chain(kMaxMujocoBodyDepth + 1), "t.urdf", ".", {});
  try {
    CheckCompiles(deep.mjcf, "t.urdf");
    ADD_FAILURE() << "a tree deeper than MuJoCo's nesting limit compiled";
  } catch (const ConvertError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bodies are nested " + std::to_string(kMaxMujocoBodyDepth + 1) + " deep"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("at most " + std::to_string(kMaxMujocoBodyDepth)), std::string::npos)
        << what;
    EXPECT_EQ(what.find(".xml"), std::string::npos) << "no file but the URDF is named: " << what;
  }
}

TEST(ConvertLimits, AChainDeeperThanTheConverterWalksIsANamedError) {
  // 10000 links deep converts (docs/urdf2mjcf.md "Scale"); one more is refused before the recursive
  // walk
  const std::string e = Error(Chain(10001));
  EXPECT_NE(e.find("link 'l10000': is 10001 links deep in the tree; the converter takes at most "
                   "10000"),
            std::string::npos)
      << e;
}

TEST(ConvertLimits, DeepChainsAreIndentedWithinBounds) {
  // tinyxml2 indents by depth: a 10000-link chain was 1 GB of text. The indentation stops at
  // 100 levels, so the text grows linearly, and what MuJoCo can load is indented as before.
  const std::string deep = ConvertUrdfString(Chain(400), "t.urdf", ".", {}).mjcf;
  size_t widest = 0, start = 0;
  for (size_t end; (end = deep.find('\n', start)) != std::string::npos; start = end + 1) {
    widest = std::max(widest, deep.find_first_not_of(' ', start) - start);
  }
  EXPECT_EQ(widest, 4u * 100) << "indentation capped at 100 levels of 4 spaces";
  EXPECT_EQ(BodyNestingDepth(deep), 400);
  const std::string shallow = ConvertUrdfString(Chain(3), "t.urdf", ".", {}).mjcf;
  EXPECT_NE(shallow.find("\n                <body name=\"l2\""), std::string::npos) << shallow;
}

TEST(ConvertLimits, BufferSizesStopGrowingWithTheModel) {
  // MuJoCo 2.2 allocates njmax² constraint entries: sized at 40 rows per collision geom, a
  // 300-link star needed 1.7 GB to compile. The defaults stop at 500 contacts, 3000 rows.
  std::string body = Link("base");
  for (int i = 0; i < 300; ++i) {
    const std::string name = "c" + std::to_string(i);
    body += "<link name=\"" + name +
            "\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" "
            "ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial><collision><geometry><box size=\"0.1 "
            "0.1 0.1\"/></geometry></collision></link>\n" +
            Joint("j" + std::to_string(i), "base", name, std::to_string(0.2 * i) + " 0 0.1");
  }
  ModelPtr m = LoadAndRun(ConvertUrdfString(Robot(body), "t.urdf", ".", {}).mjcf);
  EXPECT_EQ(m->nconmax, 500);
  EXPECT_EQ(m->njmax, 4 * 500 + 2 * 300);  // rows per contact and per joint, below the 3000 cap
  // small models keep their sizes: 10 contacts per collision geom, 4 rows per contact
  const std::string small =
      Robot(Link("base") +
            "<link name=\"c\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" "
            "ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial><collision><geometry><sphere "
            "radius=\"0.1\"/></geometry></collision></link>\n" +
            Joint("j", "base", "c"));
  ModelPtr s = LoadAndRun(ConvertUrdfString(small, "t.urdf", ".", {}).mjcf);
  EXPECT_EQ(s->nconmax, 100);
  EXPECT_EQ(s->njmax, 500);
}

TEST(ConvertLimits, ALargeStarConvertsWholeAndInDocumentOrder) {
  // a base with 500 children: every one becomes a body, in document order (the bench times
  // 10000)
  constexpr int kChildren = 500;
  std::string body = Link("base");
  for (int i = 0; i < kChildren; ++i) {
    body += Link("c" + std::to_string(i)) +
            Joint("j" + std::to_string(i), "base", "c" + std::to_string(i));
  }
  const ConvertResult r = ConvertUrdfString(Robot(body), "t.urdf", ".", {});
  ModelPtr m = LoadAndRun(r.mjcf);
  ASSERT_EQ(m->nbody, kChildren + 2);
  ASSERT_EQ(m->nu, kChildren);
  for (int i = 0; i < kChildren; i += 37) {
    EXPECT_EQ(mj_name2id(m.get(), mjOBJ_BODY, ("c" + std::to_string(i)).c_str()), i + 2);
    EXPECT_EQ(mj_name2id(m.get(), mjOBJ_ACTUATOR, ("j" + std::to_string(i)).c_str()), i);
  }
}

}  // namespace
}  // namespace armenv::convert
