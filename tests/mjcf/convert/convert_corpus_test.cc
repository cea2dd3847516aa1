// The converter on the real-world URDF corpus (../shared/urdf_corpus, or ARMENV_URDF_CORPUS):
// every positive file converts and runs, or fails for its correct, named reason; every
// negative file is rejected with a clear message; the ROS oracle's names and counts match; and
// where MuJoCo's own importer reads a file safely, the physics matches it.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "mjcf/convert/convert.h"
#include "mjcf/convert/urdf_reader.h"
#include "tests/mjcf/convert/convert_test_util.h"

namespace armenv::convert {
namespace {

namespace fs = std::filesystem;
using testing::CorpusDir;
using testing::LoadAndRun;

#define SKIP_WITHOUT_CORPUS()                                                     \
  const std::string corpus = CorpusDir();                                         \
  if (corpus.empty()) {                                                           \
    GTEST_SKIP() << "URDF corpus not found: set ARMENV_URDF_CORPUS or put it at " \
                    "../shared/urdf_corpus next to the source tree";              \
  }

enum Flags { kNone = 0, kDiscardVisuals = 1, kFuse = 2, kInertiaFromGeometry = 4 };

struct Case {
  const char* file;      // relative to the corpus
  int flags;             // options
  const char* expected;  // nullptr: converts; else a substring of the error
};

// every URDF of the corpus, with the outcome it must have (INDEX.md describes each)
const Case kCases[] = {
    // positive files that convert as they are
    {"bullet3/data/cartpole.urdf", kNone, nullptr},
    {"bullet3/data/r2d2.urdf", kNone, nullptr},
    {"bullet3/data/quadruped/quadruped.urdf", kNone, nullptr},
    {"bullet3/data/kuka_iiwa/model.urdf", kNone, nullptr},
    {"bullet3/data/kuka_lwr/kuka.urdf", kNone, nullptr},
    {"bullet3/data/humanoid/nao.urdf", kFuse, nullptr},
    {"bullet3/data/sphere_small_zeroinertia.urdf", kNone, nullptr},
    {"robot-assets/urdfs/asset_store/kitchen/kitchen.urdf", kFuse, nullptr},
    {"urdf_files_dataset/urdf_files/robotics-toolbox/xacro_generated/interbotix_descriptions/"
     "urdf/px100.urdf",
     kNone, nullptr},
    {"robot_model/urdf/test/no_visual.urdf", kNone, nullptr},
    {"robot_model/urdf/test/one_link.urdf", kNone, nullptr},
    {"robot_model/urdf/test/two_links_one_joint.urdf", kNone, nullptr},
    {"robot_model/urdf/test/singularity.urdf", kNone, nullptr},
    {"robot_model/urdf/test/pr2_desc_no_joint.urdf", kNone, nullptr},
    // positive files with DAE visuals: named reason, and they convert without visuals
    {"robot-assets/urdfs/robots/pr2/pr2.urdf", kNone, "Collada (DAE) mesh"},
    {"robot-assets/urdfs/robots/pr2/pr2.urdf", kDiscardVisuals, nullptr},
    {"robot-assets/urdfs/robots/franka_panda/panda.urdf", kNone, "link0.dae: Collada (DAE)"},
    {"robot-assets/urdfs/robots/franka_panda/panda.urdf", kDiscardVisuals, nullptr},
    {"urdf_files_dataset/urdf_files/ros-industrial/xacro_generated/universal_robots/"
     "ur_description/urdf/ur5.urdf",
     kNone, "base.dae: Collada (DAE)"},
    {"urdf_files_dataset/urdf_files/ros-industrial/xacro_generated/universal_robots/"
     "ur_description/urdf/ur5.urdf",
     kDiscardVisuals, nullptr},
    {"robot_model/urdf/test/test_robot.urdf", kNone, "l_finger.dae: Collada (DAE)"},
    // positive files that fail for a named reason
    {"bullet3/data/differential/diff_ring.urdf", kNone, "diff_ring.stl\">: mesh file not found"},
    {"bullet3/data/widowx/widowx.urdf", kNone,
     ":169: link 'gripper_aux_link': moved by joint 'gripper_revolute_joint' but has no "
     "<inertial>"},
    {"urdf_files_dataset/urdf_files/ros-industrial/xacro_generated/kuka/kuka_kr6_support/urdf/"
     "kr6r900_2.urdf",
     kNone, "link 'link_1': moved by joint 'joint_a1' but has no <inertial>"},
    {"urdf_files_dataset/urdf_files/ros-industrial/xacro_generated/kuka/kuka_kr6_support/urdf/"
     "kr6r900_2.urdf",
     kInertiaFromGeometry, "cannot compute an inertia from mesh geometry"},
    {"robot_model/urdf/test/pr2_desc.urdf", kNone,
     ":816: <xacro:pr2_head_pan_gazebo_v0>: unexpanded xacro element"},
    {"robot_model/joint_state_publisher/test/mimic_chain.urdf", kNone,
     "link 'link2': moved by joint 'j12' but has no <inertial>"},
    // negative files
    {"bullet3/data/hinge.urdf", kNone,
     ":41: urdfdom: Joint [joint_baseLink_childA] has no known type [spherical]"},
    {"bullet3/data/husky/husky.urdf", kNone,
     ":97: <origin> attribute 'rpy': unexpanded xacro expression '$(optenv"},
    {"bullet3/data/humanoid.urdf", kNone, ":12: urdfdom: Unknown geometry type 'capsule'"},
    {"robot_model/joint_state_publisher/test/mimic_cycle.urdf", kNone,
     ":9: joint 'j12': mimic cycle: j12 -> j34 -> j23 -> j12"},
    {"robot_model/urdf/test/fail_pr2_desc_bracket.urdf", kNone,
     "urdfdom: Unable to parse component [}] to a double"},
    {"robot_model/urdf/test/fail_pr2_desc_double.urdf", kNone,
     ":14: urdfdom: link 'fl_caster_rotation_link' is not unique."},
    {"robot_model/urdf/test/fail_pr2_desc_double_joint.urdf", kNone,
     ":4: urdfdom: joint 'fl_caster_rotation_joint' is not unique."},
    {"robot_model/urdf/test/fail_pr2_desc_loop.urdf", kNone, "urdfdom: Failed to find root link"},
    {"robot_model/urdf/test/fail_pr2_desc_no_filename_in_mesh.urdf", kNone,
     "urdfdom: Mesh must contain a filename attribute"},
    {"robot_model/urdf/test/fail_pr2_desc_no_joint2.urdf", kNone,
     ":10: not well-formed XML (XML_ERROR_PARSING_ELEMENT)"},
    {"robot_model/urdf/test/fail_pr2_desc_parent_itself.urdf", kNone,
     "urdfdom: Failed to find root link"},
    {"robot_model/urdf/test/fail_pr2_desc_two_trees.urdf", kNone,
     ":4: urdfdom: Failed to build tree: parent link [base_link] of joint "
     "[fl_caster_rotation_joint] not found"},
    {"robot_model/urdf/test/fail_three_links_one_joint.urdf", kNone,
     ":21: not well-formed XML (XML_ERROR_MISMATCHED_ELEMENT)"},
};

ConvertOptions OptionsFor(int flags) {
  ConvertOptions o;
  o.discard_visuals = flags & kDiscardVisuals;
  o.fuse_fixed = flags & kFuse;
  o.inertia_from_geometry = flags & kInertiaFromGeometry;
  o.use_ros_package_path = false;
  return o;
}

TEST(ConvertCorpus, EveryFileConvertsOrFailsForItsNamedReason) {
  SKIP_WITHOUT_CORPUS();
  int converted = 0;
  for (const Case& c : kCases) {
    SCOPED_TRACE(std::string(c.file) + " flags " + std::to_string(c.flags));
    const std::string path = (fs::path(corpus) / c.file).string();
    ASSERT_TRUE(fs::exists(path)) << path;
    std::string error;
    ConvertResult result;
    try {
      result = ConvertUrdfFile(path, OptionsFor(c.flags));
    } catch (const ConvertError& e) {
      error = e.what();
    }
    if (!c.expected) {
      ASSERT_EQ(error, "");
      ModelPtr m = LoadAndRun(result.mjcf);
      EXPECT_GE(m->nbody, 1);
      ++converted;
    } else {
      EXPECT_NE(error.find(c.expected), std::string::npos) << "error: " << error;
      EXPECT_EQ(error.rfind(path, 0), 0u) << "the error names the file: " << error;
      EXPECT_EQ(error.find('\n'), std::string::npos);
    }
  }
  EXPECT_EQ(converted, 17);
}

TEST(ConvertCorpus, EveryUrdfOfTheCorpusIsCovered) {
  SKIP_WITHOUT_CORPUS();
  for (const auto& entry : fs::recursive_directory_iterator(corpus)) {
    if (entry.path().extension() != ".urdf") continue;
    const std::string rel = fs::relative(entry.path(), corpus).string();
    bool listed = false;
    for (const Case& c : kCases) listed |= rel == c.file;
    EXPECT_TRUE(listed) << rel << " has no expected outcome in kCases";
  }
}

TEST(ConvertCorpus, RosOracleNamesRootsAndCounts) {
  SKIP_WITHOUT_CORPUS();
  // from robot_model/urdf/test/test_robot_model_parser.launch: name, root, joints, links
  struct Oracle {
    const char* file;
    const char* name;
    const char* root;
    size_t joints, links;
  };
  const Oracle oracles[] = {
      {"robot_model/urdf/test/test_robot.urdf", "r2d2", "dummy_link", 16, 17},
      {"robot_model/urdf/test/no_visual.urdf", "no_visual", "link1", 0, 1},
      {"robot_model/urdf/test/one_link.urdf", "one_link", "link1", 0, 1},
      {"robot_model/urdf/test/two_links_one_joint.urdf", "two_links_one_joint", "link1", 1, 2},
  };
  for (const Oracle& o : oracles) {
    SCOPED_TRACE(o.file);
    const std::string path = (fs::path(corpus) / o.file).string();
    ParsedUrdf urdf = ReadUrdfFile(path);
    EXPECT_EQ(urdf.model->name_, o.name);
    EXPECT_EQ(urdf.model->getRoot()->name, o.root);
    EXPECT_EQ(urdf.model->joints_.size(), o.joints);
    EXPECT_EQ(urdf.model->links_.size(), o.links);
    // the MJCF keeps every link as a body and every moving joint as a joint
    ConvertOptions opt = OptionsFor(kDiscardVisuals);
    if (std::string(o.file).find("test_robot") != std::string::npos) continue;  // DAE meshes
    ModelPtr m = LoadAndRun(ConvertUrdfFile(path, opt).mjcf);
    EXPECT_EQ(static_cast<size_t>(m->nbody - 1), o.links);
  }
}

// (corpus URDF, scratch folder) => a copy of the URDF with every mesh next to it, because
// MuJoCo 2.2's importer strips mesh folders and looks beside the URDF
std::string FlattenForMujoco(const fs::path& urdf, const fs::path& scratch) {
  fs::remove_all(scratch);
  fs::create_directories(scratch);
  for (const auto& entry : fs::recursive_directory_iterator(urdf.parent_path())) {
    const std::string ext = entry.path().extension().string();
    if (ext == ".stl" || ext == ".obj") {
      fs::copy_file(entry.path(), scratch / entry.path().filename(),
                    fs::copy_options::overwrite_existing);
    }
  }
  fs::copy_file(urdf, scratch / urdf.filename(), fs::copy_options::overwrite_existing);
  return (scratch / urdf.filename()).string();
}

TEST(ConvertCorpus, PhysicsMatchesMujocosOwnImportWhereItReadsSafely) {
  SKIP_WITHOUT_CORPUS();
  // files whose baseline says MuJoCo 2.2.2 imports them (or does once the meshes sit beside
  // the URDF), with an <inertial> on every moving link (MuJoCo's importer invents one from the
  // geometry otherwise); never the spherical-joint file, which crashes it
  struct Safe {
    const char* file;
    bool flatten;
  };
  const Safe files[] = {
      {"bullet3/data/cartpole.urdf", false},
      {"bullet3/data/r2d2.urdf", false},
      {"bullet3/data/quadruped/quadruped.urdf", false},
      {"robot-assets/urdfs/asset_store/kitchen/kitchen.urdf", false},
      {"robot_model/urdf/test/one_link.urdf", false},
      {"bullet3/data/kuka_iiwa/model.urdf", true},
      {"bullet3/data/kuka_lwr/kuka.urdf", true},
  };
  const fs::path scratch = fs::path(ARMENV_BINARY_DIR) / "test_corpus_flat";
  for (const Safe& f : files) {
    SCOPED_TRACE(f.file);
    const fs::path path = fs::path(corpus) / f.file;
    const std::string for_mujoco = f.flatten ? FlattenForMujoco(path, scratch) : path.string();
    ModelPtr reference = LoadModelFile(for_mujoco);
    ConvertOptions fused = OptionsFor(kFuse | kDiscardVisuals);
    ModelPtr ours = LoadModelString(ConvertUrdfFile(path.string(), fused).mjcf);
    testing::CompareOptions compare;
    compare.poses = 3;
    compare.continuous_with_limits = {"head_swivel"};  // r2d2's, see CompareOptions
    testing::ExpectSamePhysics(reference.get(), ours.get(), compare);
    ModelPtr unfused = LoadModelString(ConvertUrdfFile(path.string(), OptionsFor(kNone)).mjcf);
    compare.per_body = false;
    testing::ExpectSamePhysics(reference.get(), unfused.get(), compare);
  }
}

}  // namespace
}  // namespace armenv::convert
