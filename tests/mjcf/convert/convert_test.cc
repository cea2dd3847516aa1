// URDF -> MJCF converter on the URDFs in tests/testdata: every output loads and runs, its
// physics matches MuJoCo's own URDF import, each URDF feature lands where it should, and every
// bad file gets one clear error naming the place.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <clocale>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <locale>
#include <string>

#include <urdf_parser/urdf_parser.h>

#include "mjcf/convert/convert.h"
#include "mjcf/convert/mesh_files.h"
#include "tests/mjcf/convert/convert_test_util.h"

namespace armenv::convert {
namespace {

namespace fs = std::filesystem;
using testing::CompareOptions;
using testing::ExpectSamePhysics;
using testing::LoadAndRun;
using testing::TestData;

// (URDF in testdata, options) => MJCF text
std::string Convert(const std::string& name, const ConvertOptions& options = {}) {
  return ConvertUrdfFile(TestData(name), options).mjcf;
}

// (URDF in testdata, options) => the ConvertError message; fails the test when it converts
std::string ConvertError_(const std::string& name, const ConvertOptions& options = {}) {
  try {
    (void)ConvertUrdfFile(TestData(name), options);
  } catch (const ConvertError& e) {
    return e.what();
  }
  ADD_FAILURE() << name << " converted but should not";
  return "";
}

// (per-body comparison?, inertia tolerance, mass-matrix tolerance) => comparison options
CompareOptions Tolerances(bool per_body, double inertia_tol, double mass_matrix_tol) {
  CompareOptions c;
  c.per_body = per_body;
  c.inertia_tol = inertia_tol;
  c.mass_matrix_tol = mass_matrix_tol;
  return c;
}

ConvertOptions Fused() {
  ConvertOptions o;
  o.fuse_fixed = true;
  return o;
}

const char* const kGoodFiles[] = {"branching_tree.urdf", "fixed_chain.urdf", "mimic_gripper.urdf",
                                  "planar_floating.urdf"};

TEST(Convert, EveryGoodFileLoadsAndRunsInEveryMode) {
  for (const char* name : kGoodFiles) {
    for (bool fuse : {false, true}) {
      for (ActuatorPolicy act :
           {ActuatorPolicy::kMotor, ActuatorPolicy::kPosition, ActuatorPolicy::kNone}) {
        SCOPED_TRACE(std::string(name) + (fuse ? " fused" : " unfused") + " actuators " +
                     std::to_string(int(act)));
        ConvertOptions o;
        o.fuse_fixed = fuse;
        o.actuators = act;
        o.exclude_adjacent_contacts = fuse;
        ModelPtr m = LoadAndRun(Convert(name, o));
        EXPECT_GT(m->nbody, 1);
      }
    }
  }
}

// the URDFs MuJoCo's importer reads safely: compare physics with it, fused (per body) and not
TEST(Convert, PhysicsMatchesMujocosOwnImport) {
  struct Case {
    const char* file;
    double inertia_tol;
    double mass_matrix_tol;
  };
  // where MuJoCo's importer must diagonalise a full tensor (products of inertia, or links
  // fused in rotated frames) its eigensolver limits the agreement; elsewhere it is 1e-9
  const double strict = testing::kPhysicsRelTol, eig = testing::kMujocoEigRelTol;
  const Case cases[] = {{"mimic_gripper.urdf", strict, strict},
                        {"fixed_chain.urdf", eig, strict},
                        {"branching_tree.urdf", eig, eig}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    ModelPtr reference = LoadModelFile(TestData(c.file));
    ModelPtr fused = LoadAndRun(Convert(c.file, Fused()));
    ExpectSamePhysics(reference.get(), fused.get(),
                      Tolerances(true, c.inertia_tol, c.mass_matrix_tol));
    ModelPtr unfused = LoadAndRun(Convert(c.file));
    ExpectSamePhysics(reference.get(), unfused.get(),
                      Tolerances(false, c.inertia_tol, c.mass_matrix_tol));
  }
}

TEST(Convert, RotatedInertiasWithProductsAreExact) {
  // closed form: I_body = R(rpy) · I · R(rpy)ᵀ from urdfdom's reading of the same file
  urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(TestData("branching_tree.urdf"));
  ASSERT_TRUE(urdf);
  ModelPtr m = LoadModelString(Convert("branching_tree.urdf"));
  int checked = 0;
  for (const auto& [name, link] : urdf->links_) {
    const urdf::Inertial& in = *link->inertial;
    const urdf::Rotation& r = in.origin.rotation;
    const Eigen::Matrix3d rot = Eigen::Quaterniond(r.w, r.x, r.y, r.z).toRotationMatrix();
    Eigen::Matrix3d tensor;
    tensor << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Eigen::Matrix3d expected = rot * tensor * rot.transpose();
    const int b = mj_name2id(m.get(), mjOBJ_BODY, name.c_str());
    ASSERT_GE(b, 0) << name;
    const mjtNum* q = m->body_iquat + 4 * b;
    const Eigen::Matrix3d axes = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
    const Eigen::Vector3d moments(m->body_inertia + 3 * b);
    const Eigen::Matrix3d ours = axes * moments.asDiagonal() * axes.transpose();
    EXPECT_LE((ours - expected).norm(), testing::kExactInertiaRelTol * expected.norm())
        << name << "\n"
        << ours << "\nvs\n"
        << expected;
    EXPECT_EQ(m->body_mass[b], in.mass) << name;
    ++checked;
  }
  EXPECT_EQ(checked, 6);
}

TEST(Convert, InertiaFromGeometryMatchesMujocosGeomInertia) {
  // MuJoCo's importer gives a link without <inertial> the inertia of its geoms at density 1000;
  // the geoms are rotated, so its eigensolver is involved
  ConvertOptions o = Fused();
  o.inertia_from_geometry = true;
  ModelPtr ours = LoadAndRun(Convert("missing_inertial.urdf", o));
  ModelPtr reference = LoadModelFile(TestData("missing_inertial.urdf"));
  ExpectSamePhysics(reference.get(), ours.get(),
                    Tolerances(true, testing::kMujocoEigRelTol, testing::kMujocoEigRelTol));
  // and the mass, a sum of closed forms, to 1e-9
  const int arm = mj_name2id(ours.get(), mjOBJ_BODY, "arm");
  const double expected =
      1000 * (0.4 * 0.05 * 0.03 + M_PI * 0.03 * 0.03 * 0.1 + 4.0 / 3.0 * M_PI * 0.04 * 0.04 * 0.04);
  EXPECT_NEAR(ours->body_mass[arm], expected, testing::kPhysicsRelTol * expected);
}

TEST(Convert, MissingInertialOnMovingLinkIsAnErrorNamingTheLink) {
  const std::string error = ConvertError_("missing_inertial.urdf");
  EXPECT_NE(error.find("missing_inertial.urdf:18: link 'arm'"), std::string::npos) << error;
  EXPECT_NE(error.find("--inertia-from-geometry"), std::string::npos) << error;
}

TEST(Convert, JointsLimitsDynamicsAndActuators) {
  ModelPtr m = LoadModelString(Convert("branching_tree.urdf"));
  // revolute: hinge with its range; axis normalised
  const int shoulder = mj_name2id(m.get(), mjOBJ_JOINT, "left_shoulder");
  ASSERT_GE(shoulder, 0);
  EXPECT_EQ(m->jnt_type[shoulder], mjJNT_HINGE);
  EXPECT_TRUE(m->jnt_limited[shoulder]);
  EXPECT_EQ(m->jnt_range[2 * shoulder], -1.5);
  EXPECT_EQ(m->jnt_range[2 * shoulder + 1], 2.0);
  EXPECT_NEAR(m->jnt_axis[3 * shoulder + 1], std::sqrt(0.5), testing::kAxisTol);
  EXPECT_NEAR(m->jnt_axis[3 * shoulder + 2], std::sqrt(0.5), testing::kAxisTol);
  // dynamics: damping and friction
  EXPECT_EQ(m->dof_damping[m->jnt_dofadr[shoulder]], 0.5);
  EXPECT_EQ(m->dof_frictionloss[m->jnt_dofadr[shoulder]], 0.1);
  // continuous: unlimited hinge; prismatic: limited slide, axis normalised
  const int elbow = mj_name2id(m.get(), mjOBJ_JOINT, "left_elbow");
  EXPECT_EQ(m->jnt_type[elbow], mjJNT_HINGE);
  EXPECT_FALSE(m->jnt_limited[elbow]);
  const int slide = mj_name2id(m.get(), mjOBJ_JOINT, "right_slide");
  EXPECT_EQ(m->jnt_type[slide], mjJNT_SLIDE);
  EXPECT_TRUE(m->jnt_limited[slide]);
  EXPECT_EQ(m->jnt_axis[3 * slide + 2], -1.0);
  // motor actuators named after their joint, control range ±effort
  ASSERT_EQ(m->nu, 5);
  const int act = mj_name2id(m.get(), mjOBJ_ACTUATOR, "right_slide");
  ASSERT_GE(act, 0);
  EXPECT_EQ(m->actuator_trnid[2 * act], slide);
  EXPECT_TRUE(m->actuator_ctrllimited[act]);
  EXPECT_EQ(m->actuator_ctrlrange[2 * act], -100);
  EXPECT_EQ(m->actuator_ctrlrange[2 * act + 1], 100);
  EXPECT_EQ(m->actuator_gear[6 * act], 1);
  // sensors: position and velocity per joint, force per actuator
  EXPECT_EQ(m->nsensor, 5 + 5 + 5);
  EXPECT_GE(mj_name2id(m.get(), mjOBJ_SENSOR, "neck_pos"), 0);
  EXPECT_GE(mj_name2id(m.get(), mjOBJ_SENSOR, "neck_vel"), 0);
  EXPECT_GE(mj_name2id(m.get(), mjOBJ_SENSOR, "neck_force"), 0);
  // velocity limits as custom numerics
  const int vel = mj_name2id(m.get(), mjOBJ_NUMERIC, "armenv_velocity_limit_right_slide");
  ASSERT_GE(vel, 0);
  EXPECT_EQ(m->numeric_size[vel], 1);
  EXPECT_EQ(m->numeric_data[m->numeric_adr[vel]], 0.5);
}

// armenv's extra <dynamics armature="..."> (armenv model urdf writes a spec's armature there)
// becomes MuJoCo's armature; a bad value is one error naming the joint and its line
TEST(Convert, DynamicsArmatureBecomesMujocosArmature) {
  auto urdf = [](const std::string& armature) {
    return "<robot name='a'>\n<link name='base'/>\n<link name='l1'><inertial><mass value='1'/>"
           "<inertia ixx='0.1' iyy='0.1' izz='0.1' ixy='0' ixz='0' iyz='0'/></inertial></link>\n"
           "<joint name='j1' type='revolute'><parent link='base'/><child link='l1'/>"
           "<axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='10' velocity='1'/>\n"
           "<dynamics damping='0.5' friction='0.1'" +
           armature + "/></joint>\n</robot>\n";
  };
  ModelPtr m = LoadModelString(ConvertUrdfString(urdf(" armature='0.3'"), "a.urdf", ".", {}).mjcf);
  const int j = mj_name2id(m.get(), mjOBJ_JOINT, "j1");
  ASSERT_GE(j, 0);
  EXPECT_EQ(m->dof_armature[m->jnt_dofadr[j]], 0.3);
  EXPECT_EQ(m->dof_damping[m->jnt_dofadr[j]], 0.5);
  ModelPtr none = LoadModelString(ConvertUrdfString(urdf(""), "a.urdf", ".", {}).mjcf);
  EXPECT_EQ(none->dof_armature[0], 0);
  for (const std::string bad : {" armature='-1'", " armature='nan'", " armature='x'"}) {
    try {
      (void)ConvertUrdfString(urdf(bad), "a.urdf", ".", {});
      ADD_FAILURE() << bad << " converted";
    } catch (const ConvertError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("a.urdf:5"), std::string::npos) << what;
      EXPECT_NE(what.find("joint 'j1' <dynamics> armature"), std::string::npos) << what;
    }
  }
}

TEST(Convert, PositionServoAndNoActuators) {
  ConvertOptions o;
  o.actuators = ActuatorPolicy::kPosition;
  o.position_kp = 250;
  ModelPtr m = LoadModelString(Convert("branching_tree.urdf", o));
  const int act = mj_name2id(m.get(), mjOBJ_ACTUATOR, "left_shoulder");
  ASSERT_GE(act, 0);
  EXPECT_EQ(m->actuator_gainprm[mjNGAIN * act], 250);
  EXPECT_EQ(m->actuator_biasprm[mjNBIAS * act + 1], -250);
  EXPECT_EQ(m->actuator_ctrlrange[2 * act], -1.5);
  EXPECT_EQ(m->actuator_ctrlrange[2 * act + 1], 2.0);
  EXPECT_TRUE(m->actuator_forcelimited[act]);
  EXPECT_EQ(m->actuator_forcerange[2 * act + 1], 40);
  o.actuators = ActuatorPolicy::kNone;
  ModelPtr none = LoadModelString(Convert("branching_tree.urdf", o));
  EXPECT_EQ(none->nu, 0);
}

TEST(Convert, VisualsAreTheirOwnGroupAndCollideWithNothing) {
  ModelPtr m = LoadModelString(Convert("branching_tree.urdf"));
  int visuals = 0, collisions = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    const std::string name = mj_id2name(m.get(), mjOBJ_GEOM, g);
    if (name.find("_visual_") != std::string::npos) {
      ++visuals;
      EXPECT_EQ(m->geom_group[g], 2) << name;
      EXPECT_EQ(m->geom_contype[g], 0) << name;
      EXPECT_EQ(m->geom_conaffinity[g], 0) << name;
    } else {
      ++collisions;
      EXPECT_EQ(m->geom_group[g], 3) << name;
      EXPECT_EQ(m->geom_contype[g], 1) << name;
    }
  }
  EXPECT_EQ(visuals, 4);
  EXPECT_EQ(collisions, 5);
  // geometry sizes: box half extents, cylinder radius and half length, sphere radius
  const int box = mj_name2id(m.get(), mjOBJ_GEOM, "torso_collision_0");
  EXPECT_EQ(m->geom_type[box], mjGEOM_BOX);
  EXPECT_EQ(m->geom_size[3 * box + 1], 0.2);
  const int cyl = mj_name2id(m.get(), mjOBJ_GEOM, "left_upper_collision_0");
  EXPECT_EQ(m->geom_type[cyl], mjGEOM_CYLINDER);
  EXPECT_EQ(m->geom_size[3 * cyl], 0.05);
  EXPECT_EQ(m->geom_size[3 * cyl + 1], 0.15);
  // materials as rgba, named and inline
  const int orange = mj_name2id(m.get(), mjOBJ_MATERIAL, "orange");
  ASSERT_GE(orange, 0);
  EXPECT_FLOAT_EQ(m->mat_rgba[4 * orange + 1], 0.5f);
  const int blue = mj_name2id(m.get(), mjOBJ_MATERIAL, "inline_blue");
  ASSERT_GE(blue, 0);
  EXPECT_FLOAT_EQ(m->mat_rgba[4 * blue + 2], 0.9f);
  const int head = mj_name2id(m.get(), mjOBJ_GEOM, "head_visual_0");
  EXPECT_EQ(m->geom_matid[head], mj_name2id(m.get(), mjOBJ_MATERIAL, "grey"));
  // discarding visuals is a named option
  ConvertOptions o;
  o.discard_visuals = true;
  ModelPtr bare = LoadModelString(Convert("branching_tree.urdf", o));
  EXPECT_EQ(bare->ngeom, collisions);
}

TEST(Convert, FixedJointsKeptOrFusedAndToolFrameBecomesASite) {
  ModelPtr kept = LoadModelString(Convert("fixed_chain.urdf"));
  ModelPtr fused = LoadModelString(Convert("fixed_chain.urdf", Fused()));
  // kept: one body per link but the world link; fused: only bodies with joints
  EXPECT_EQ(kept->nbody, 1 + 7);
  EXPECT_EQ(fused->nbody, 1 + 2);
  for (const mjModel* m : {kept.get(), fused.get()}) {
    DataPtr d = MakeData(m);
    mj_forward(m, d.get());
    // the tool site sits at the same place either way
    const int tool = mj_name2id(m, mjOBJ_SITE, "tool");
    ASSERT_GE(tool, 0);
    const int l2 = mj_name2id(m, mjOBJ_BODY, "l2");
    // tool = l2 frame + 0.3 along l2's x axis
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(d->site_xpos[3 * tool + c], d->xpos[3 * l2 + c] + 0.3 * d->xmat[9 * l2 + 3 * c],
                  1e-12);
    }
  }
  // fusing changes no physics: the same mass matrix, exactly up to rounding
  {
    DataPtr dk = MakeData(kept.get()), df = MakeData(fused.get());
    for (const char* j : {"j1", "j2"}) {
      dk->qpos[kept->jnt_qposadr[mj_name2id(kept.get(), mjOBJ_JOINT, j)]] = -0.4;
      df->qpos[fused->jnt_qposadr[mj_name2id(fused.get(), mjOBJ_JOINT, j)]] = -0.4;
    }
    mj_forward(kept.get(), dk.get());
    mj_forward(fused.get(), df.get());
    mjtNum mk[4], mf[4];
    mj_fullM(kept.get(), mk, dk->qM);
    mj_fullM(fused.get(), mf, df->qM);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(mk[i], mf[i], testing::kExactInertiaRelTol * std::abs(mk[0]));
    }
  }
  // the same world poses for the site in both models at a random pose
  DataPtr dk = MakeData(kept.get()), df = MakeData(fused.get());
  for (const char* j : {"j1", "j2"}) {
    dk->qpos[kept->jnt_qposadr[mj_name2id(kept.get(), mjOBJ_JOINT, j)]] = 0.7;
    df->qpos[fused->jnt_qposadr[mj_name2id(fused.get(), mjOBJ_JOINT, j)]] = 0.7;
  }
  mj_forward(kept.get(), dk.get());
  mj_forward(fused.get(), df.get());
  const int tk = mj_name2id(kept.get(), mjOBJ_SITE, "tool");
  const int tf = mj_name2id(fused.get(), mjOBJ_SITE, "tool");
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(dk->site_xpos[3 * tk + c], df->site_xpos[3 * tf + c], 1e-12);
  }
  for (int c = 0; c < 9; ++c) {
    EXPECT_NEAR(dk->site_xmat[9 * tk + c], df->site_xmat[9 * tf + c], 1e-12);
  }
}

TEST(Convert, MimicJointsBecomeJointEqualities) {
  ModelPtr m = LoadAndRun(Convert("mimic_gripper.urdf"));
  ASSERT_EQ(m->neq, 2);
  const int eq = mj_name2id(m.get(), mjOBJ_EQUALITY, "finger_right_joint_mimic");
  ASSERT_GE(eq, 0);
  EXPECT_EQ(m->eq_type[eq], mjEQ_JOINT);
  EXPECT_EQ(m->eq_obj1id[eq], mj_name2id(m.get(), mjOBJ_JOINT, "finger_right_joint"));
  EXPECT_EQ(m->eq_obj2id[eq], mj_name2id(m.get(), mjOBJ_JOINT, "finger_left_joint"));
  EXPECT_EQ(m->eq_data[mjNEQDATA * eq], 0.001);
  EXPECT_EQ(m->eq_data[mjNEQDATA * eq + 1], -1);
  // the mimic joints are driven by their constraint: no actuator of their own
  EXPECT_EQ(m->nu, 1);
  // the constraint holds while the leader moves
  DataPtr d = MakeData(m.get());
  const int left = m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, "finger_left_joint")];
  const int right = m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, "finger_right_joint")];
  d->ctrl[0] = 2;
  for (int i = 0; i < 500; ++i) mj_step(m.get(), d.get());
  EXPECT_GT(d->qpos[left], 0.001);
  EXPECT_NEAR(d->qpos[right], 0.001 - d->qpos[left], 1e-3);
}

TEST(Convert, MimicEqualitiesAreStiffUnlessAsked) {
  // default: solref's time constant twice the timestep, solimp (0.98, 0.99)
  ConvertOptions o;
  o.sim.timestep = 0.002;
  ModelPtr m = LoadAndRun(Convert("mimic_gripper.urdf", o));
  const int eq = mj_name2id(m.get(), mjOBJ_EQUALITY, "finger_right_joint_mimic");
  ASSERT_GE(eq, 0);
  EXPECT_EQ(m->eq_solref[mjNREF * eq], 0.004);
  EXPECT_EQ(m->eq_solref[mjNREF * eq + 1], 1);
  EXPECT_EQ(m->eq_solimp[mjNIMP * eq], 0.98);
  EXPECT_EQ(m->eq_solimp[mjNIMP * eq + 1], 0.99);
  // a given time constant
  o.mimic_timeconst = 0.01;
  m = LoadAndRun(Convert("mimic_gripper.urdf", o));
  EXPECT_EQ(m->eq_solref[mjNREF * eq], 0.01);
  // < 0: MuJoCo's defaults, nothing written
  o.mimic_timeconst = -1;
  const std::string xml = Convert("mimic_gripper.urdf", o);
  EXPECT_EQ(xml.find("solref"), std::string::npos);
  EXPECT_EQ(xml.find("solimp"), std::string::npos);
  m = LoadAndRun(xml);
  EXPECT_EQ(m->eq_solref[mjNREF * eq], 0.02);
  EXPECT_EQ(m->eq_solimp[mjNIMP * eq], 0.9);
}

TEST(Convert, MimicCycleAndUnknownMimicAreRejected) {
  const std::string cycle = ConvertError_("mimic_cycle.urdf");
  EXPECT_NE(cycle.find("mimic cycle: a -> c -> b -> a"), std::string::npos) << cycle;
  EXPECT_NE(cycle.find("mimic_cycle.urdf:8: joint 'a'"), std::string::npos) << cycle;
  const std::string unknown = ConvertError_("bad/mimic_unknown.urdf");
  EXPECT_NE(unknown.find(":6: joint 'follower': <mimic> names joint 'leader'"), std::string::npos)
      << unknown;
}

TEST(Convert, PlanarBecomesTwoSlidesAndAHingeAndFloatingAFreeJoint) {
  ModelPtr m = LoadAndRun(Convert("planar_floating.urdf"));
  const int tx = mj_name2id(m.get(), mjOBJ_JOINT, "puck_plane_tx");
  const int ty = mj_name2id(m.get(), mjOBJ_JOINT, "puck_plane_ty");
  const int rz = mj_name2id(m.get(), mjOBJ_JOINT, "puck_plane_rz");
  ASSERT_GE(tx, 0);
  ASSERT_GE(ty, 0);
  ASSERT_GE(rz, 0);
  EXPECT_EQ(m->jnt_type[tx], mjJNT_SLIDE);
  EXPECT_EQ(m->jnt_type[ty], mjJNT_SLIDE);
  EXPECT_EQ(m->jnt_type[rz], mjJNT_HINGE);
  // the slides span the plane normal to the axis; the hinge turns about it
  Eigen::Vector3d u(m->jnt_axis + 3 * tx), v(m->jnt_axis + 3 * ty), n(m->jnt_axis + 3 * rz);
  EXPECT_NEAR(u.dot(n), 0, 1e-15);
  EXPECT_NEAR(v.dot(n), 0, 1e-15);
  EXPECT_NEAR(u.dot(v), 0, 1e-15);
  EXPECT_NEAR(n.z(), 1, 1e-15);
  const int ball = mj_name2id(m.get(), mjOBJ_JOINT, "ball_free");
  ASSERT_GE(ball, 0);
  EXPECT_EQ(m->jnt_type[ball], mjJNT_FREE);
  // the ball falls freely
  DataPtr d = MakeData(m.get());
  const double z0 = d->qpos[m->jnt_qposadr[ball] + 2];
  EXPECT_EQ(z0, 1.0);
  for (int i = 0; i < 100; ++i) mj_step(m.get(), d.get());
  EXPECT_LT(d->qpos[m->jnt_qposadr[ball] + 2], z0 - 0.04);
}

TEST(Convert, SimOptionsPrefixFloatingBaseAndContactExclusion) {
  ConvertOptions o;
  o.sim.timestep = 0.002;
  o.sim.integrator = "RK4";
  o.sim.gravity = {0, 0, -1.62};
  o.name_prefix = "r1_";
  o.floating_base = true;
  o.exclude_adjacent_contacts = true;
  ModelPtr m = LoadAndRun(Convert("branching_tree.urdf", o));
  EXPECT_EQ(m->opt.timestep, 0.002);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  EXPECT_EQ(m->opt.gravity[2], -1.62);
  // every name carries the prefix
  for (mjtObj type :
       {mjOBJ_BODY, mjOBJ_JOINT, mjOBJ_GEOM, mjOBJ_ACTUATOR, mjOBJ_SENSOR, mjOBJ_MATERIAL}) {
    const int count = type == mjOBJ_BODY       ? m->nbody
                      : type == mjOBJ_JOINT    ? m->njnt
                      : type == mjOBJ_GEOM     ? m->ngeom
                      : type == mjOBJ_ACTUATOR ? m->nu
                      : type == mjOBJ_SENSOR   ? m->nsensor
                                               : m->nmat;
    for (int i = type == mjOBJ_BODY ? 1 : 0; i < count; ++i) {
      EXPECT_EQ(std::string(mj_id2name(m.get(), type, i)).rfind("r1_", 0), 0u);
    }
  }
  // the root has a free joint; one exclusion per joint (parent body, child body)
  const int free = mj_name2id(m.get(), mjOBJ_JOINT, "r1_floating_base");
  ASSERT_GE(free, 0);
  EXPECT_EQ(m->jnt_type[free], mjJNT_FREE);
  EXPECT_EQ(m->nexclude, 5);
  // the world link cannot float
  EXPECT_NE(ConvertError_("fixed_chain.urdf", o).find("--floating-base"), std::string::npos);
}

TEST(Convert, EveryBadFileHasOneClearErrorNamingThePlace) {
  struct Case {
    const char* file;
    const char* expected;  // substring of the error
  };
  const Case cases[] = {
      {"bad/spherical_joint.urdf", ":6: urdfdom: Joint [ball] has no known type [spherical]"},
      {"bad/capsule.urdf", ":5: urdfdom: Unknown geometry type 'capsule'"},
      {"bad/xacro.urdf", ":7: <origin> attribute 'xyz': unexpanded xacro expression"},
      {"bad/malformed.urdf", ":5: not well-formed XML (XML_ERROR_MISMATCHED_ELEMENT)"},
      {"bad/zero_axis.urdf", ":6: joint 'spin': <axis> is zero"},
      {"bad/inverted_limits.urdf", ":6: joint 'elbow': <limit> lower (1) must be below upper"},
      {"bad/negative_mass.urdf", ":4: link 'a': <inertial> mass is negative"},
      {"bad/bad_inertia.urdf", ":5: link 'b': principal moments of inertia 1, 1, 3 violate"},
      {"bad/missing_mesh.urdf",
       ":5: link 'a' <mesh filename=\"package://nowhere_pkg/meshes/"
       "missing.stl\">: mesh file not found"},
      {"bad/dae_mesh.urdf", ":5: link 'a' <mesh filename=\"meshes/body.dae\">: body.dae: Collada"},
      {"bad/ascii_stl.urdf", ":5: link 'a' <mesh filename=\"ascii.stl\">: ascii.stl: ASCII STL"},
      {"bad/floating_not_at_world.urdf", ":6: joint 'float': a floating joint"},
      {"bad/not_a_robot.urdf", ":3: <model>: the root element must be <robot>"},
      {"bad/missing_link.urdf", ":5: urdfdom: Failed to build tree: child link [ghost]"},
  };
  for (const Case& c : cases) {
    const std::string error = ConvertError_(c.file);
    EXPECT_EQ(error.rfind(TestData(c.file), 0), 0u) << error;
    EXPECT_NE(error.find(c.expected), std::string::npos) << c.file << ": " << error;
    EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  }
}

TEST(Convert, UrdfWrappedInUrdfElementIsRead) {
  // ROS joint_state_publisher's test files put <robot> inside a <urdf> root
  const std::string text =
      "<urdf><robot name='w'><link name='a'><inertial><mass value='1'/>"
      "<inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0' iyz='0'/></inertial></link></robot></urdf>";
  ConvertResult r = ConvertUrdfString(text, "wrapped.urdf", ".", {});
  EXPECT_EQ(r.robot_name, "w");
  LoadAndRun(r.mjcf);
}

TEST(Convert, ControllerGainsBecomeCustomNumerics) {
  ConvertOptions o;
  o.controllers = ParseControllersYaml(
      "joint_state_controller:\n"
      "  type: joint_state_controller/JointStateController\n"
      "  publish_rate: 50\n"
      "shoulder_controller:\n"
      "  type: effort_controllers/JointPositionController\n"
      "  joint: left_shoulder\n"
      "  pid: {p: 2000.0, i: 100, d: 500.0, i_clamp: 5, antiwindup: true}\n",
      "gains.yaml");
  ModelPtr m = LoadModelString(Convert("branching_tree.urdf", o));
  const int pid = mj_name2id(m.get(), mjOBJ_NUMERIC, "armenv_pid_left_shoulder");
  ASSERT_GE(pid, 0);
  ASSERT_EQ(m->numeric_size[pid], 6);
  const mjtNum* data = m->numeric_data + m->numeric_adr[pid];
  EXPECT_EQ(std::vector<double>(data, data + 6), (std::vector<double>{2000, 100, 500, -5, 5, 1}));
  const int rate = mj_name2id(m.get(), mjOBJ_NUMERIC, "armenv_publish_rate");
  ASSERT_GE(rate, 0);
  EXPECT_EQ(m->numeric_data[m->numeric_adr[rate]], 50);
  // a joint the URDF does not have, or one without an actuator, is an error naming the line
  o.controllers = ParseControllersYaml(
      "c:\n  type: effort_controllers/JointPositionController\n  joint: no_such_joint\n"
      "  pid: {p: 1}\n",
      "gains.yaml");
  const std::string error = ConvertError_("branching_tree.urdf", o);
  EXPECT_NE(error.find("gains.yaml:1: controller 'c': joint 'no_such_joint' is not in"),
            std::string::npos)
      << error;
  o.controllers = ParseControllersYaml(
      "c:\n  type: effort_controllers/JointPositionController\n  joint: finger_right_joint\n"
      "  pid: {p: 1}\n",
      "gains.yaml");
  EXPECT_NE(ConvertError_("mimic_gripper.urdf", o).find("mimic joint and has no actuator"),
            std::string::npos);
}

// a binary STL tetrahedron, written where a test needs it
void WriteTetrahedronStl(const fs::path& path) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  char header[80] = "armenv test tetrahedron";
  out.write(header, 80);
  const uint32_t faces = 4;
  out.write(reinterpret_cast<const char*>(&faces), 4);
  const float v[4][3] = {{0, 0, 0}, {0.1f, 0, 0}, {0, 0.1f, 0}, {0, 0, 0.1f}};
  const int tri[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  for (const auto& t : tri) {
    const float normal[3] = {0, 0, 0};
    out.write(reinterpret_cast<const char*>(normal), 12);
    for (int k : t) out.write(reinterpret_cast<const char*>(v[k]), 12);
    const uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

TEST(Convert, MeshesResolveThroughPackagePathsAndTheUrdfFolder) {
  const fs::path root = fs::path(ARMENV_BINARY_DIR) / "test_meshes";
  fs::remove_all(root);
  WriteTetrahedronStl(root / "ws" / "my_robot" / "meshes" / "tet.stl");
  WriteTetrahedronStl(root / "robot" / "local" / "tet.stl");
  const std::string urdf =
      "<robot name='m'><link name='a'><inertial><mass value='1'/>"
      "<inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0' iyz='0'/></inertial>"
      "<visual><geometry><mesh filename='package://my_robot/meshes/tet.stl' scale='2 2 2'/>"
      "</geometry></visual>"
      "<collision><geometry><mesh filename='local/tet.stl'/></geometry></collision>"
      "</link></robot>";
  const std::string dir = (root / "robot").string();
  // without the package path the package mesh is not found, and the message says where it looked
  ConvertOptions o;
  o.use_ros_package_path = false;
  try {
    (void)ConvertUrdfString(urdf, "m.urdf", dir, o);
    ADD_FAILURE() << "converted without the package path";
  } catch (const ConvertError& e) {
    EXPECT_NE(std::string(e.what()).find("mesh file not found; tried"), std::string::npos);
  }
  // --package-path
  o.package_paths = {(root / "ws").string()};
  ConvertResult r = ConvertUrdfString(urdf, "m.urdf", dir, o);
  ModelPtr m = LoadAndRun(r.mjcf);
  EXPECT_EQ(m->nmesh, 2);
  // ROS_PACKAGE_PATH, with the package folder itself listed
  ConvertOptions ros;
  setenv("ROS_PACKAGE_PATH", ("/nonexistent:" + (root / "ws" / "my_robot").string()).c_str(), 1);
  ConvertResult r2 = ConvertUrdfString(urdf, "m.urdf", dir, ros);
  unsetenv("ROS_PACKAGE_PATH");
  LoadAndRun(r2.mjcf);
  // relative output paths, written against a base folder
  o.mesh_base_directory = dir;
  ConvertResult rel = ConvertUrdfString(urdf, "m.urdf", dir, o);
  EXPECT_NE(rel.mjcf.find("file=\"local/tet.stl\""), std::string::npos) << rel.mjcf;
  EXPECT_NE(rel.mjcf.find("file=\"../ws/my_robot/meshes/tet.stl\""), std::string::npos);
}

TEST(Convert, MeshFileChecks) {
  const fs::path root = fs::path(ARMENV_BINARY_DIR) / "test_mesh_checks";
  fs::create_directories(root);
  WriteTetrahedronStl(root / "good.stl");
  EXPECT_EQ(CheckMeshFile((root / "good.stl").string()), "");
  { std::ofstream(root / "short.stl") << "garbage"; }
  EXPECT_NE(CheckMeshFile((root / "short.stl").string()).find("not a valid binary STL"),
            std::string::npos);
  EXPECT_NE(CheckMeshFile(TestData("bad/ascii.stl")).find("ASCII STL"), std::string::npos);
  EXPECT_NE(CheckMeshFormat("x.DAE").find("Collada"), std::string::npos);
  EXPECT_NE(CheckMeshFormat("x.ply").find("unsupported mesh format '.ply'"), std::string::npos);
  EXPECT_EQ(CheckMeshFormat("x.obj"), "");
}

// () => whether de_DE.UTF-8 (comma decimals) is now the C and the C++ global locale
bool UseCommaLocale() {
  std::string locpath;
  if (!testing::EnsureCommaLocale(&locpath)) return false;
  if (!std::setlocale(LC_ALL, "de_DE.UTF-8")) return false;
  try {
    std::locale::global(std::locale("de_DE.UTF-8"));
  } catch (const std::exception&) {
    std::setlocale(LC_ALL, "C");
    return false;
  }
  return std::string(std::localeconv()->decimal_point) == ",";
}

TEST(Convert, OutputIsByteIdenticalUnderACommaDecimalLocale) {
  ConvertOptions o;
  o.controllers = ParseControllersYaml(
      "c:\n  type: effort_controllers/JointPositionController\n  joint: left_shoulder\n"
      "  pid: {p: 0.5, i: 0.25, d: 1.0e-7, i_clamp: 0.1}\n");
  ConvertOptions f = Fused();
  f.inertia_from_geometry = true;
  const std::string c_tree = Convert("branching_tree.urdf", o);
  const std::string c_chain = Convert("fixed_chain.urdf", f);
  const std::string c_missing = Convert("missing_inertial.urdf", f);
  if (!UseCommaLocale()) {
    std::setlocale(LC_ALL, "C");
    GTEST_SKIP() << "no comma-decimal locale: de_DE.UTF-8 is not installed and localedef failed";
  }
  char probe[32];
  std::snprintf(probe, sizeof(probe), "%.1f", 1.5);
  EXPECT_STREQ(probe, "1,5");  // the locale really is in force
  const std::string de_tree = Convert("branching_tree.urdf", o);
  const std::string de_chain = Convert("fixed_chain.urdf", f);
  const std::string de_missing = Convert("missing_inertial.urdf", f);
  std::locale::global(std::locale::classic());
  std::setlocale(LC_ALL, "C");
  EXPECT_EQ(de_tree, c_tree);
  EXPECT_EQ(de_chain, c_chain);
  EXPECT_EQ(de_missing, c_missing);
}

TEST(Convert, NumbersRoundTripExactly) {
  // the writer prints shortest round-trip numbers: MuJoCo reads back the URDF's values exactly
  ModelPtr m = LoadModelString(Convert("branching_tree.urdf"));
  const int torso = mj_name2id(m.get(), mjOBJ_BODY, "torso");
  EXPECT_EQ(m->body_mass[torso], 8);
  const int right = mj_name2id(m.get(), mjOBJ_BODY, "right_upper");
  EXPECT_EQ(m->body_mass[right], 2.5);
  EXPECT_EQ(m->body_ipos[3 * right + 2], -0.15);
}

}  // namespace
}  // namespace armenv::convert
