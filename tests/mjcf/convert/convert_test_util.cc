#include "tests/mjcf/convert/convert_test_util.h"

#include <gtest/gtest.h>

#include <locale.h>
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <clocale>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>

#include <unistd.h>
#include <vector>

namespace armenv::convert::testing {

namespace fs = std::filesystem;

std::string TestData(const std::string& name) {
  return (fs::path(ARMENV_SOURCE_DIR) / "tests" / "testdata" / name).string();
}

std::string CorpusDir() {
  if (const char* env = std::getenv("ARMENV_URDF_CORPUS")) {
    return fs::is_directory(env) ? std::string(env) : std::string();
  }
  const fs::path source(ARMENV_SOURCE_DIR);
  for (const fs::path& p : {source / ".." / "shared" / "urdf_corpus",
                            source / ".." / ".." / "shared" / "urdf_corpus"}) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) return fs::canonical(p).string();
  }
  return "";
}

bool EnsureCommaLocale(std::string* locpath) {
  const char* kName = "de_DE.UTF-8";
  locpath->clear();
  auto usable = [&] {
    locale_t l = newlocale(LC_ALL_MASK, kName, static_cast<locale_t>(0));
    if (!l) return false;
    freelocale(l);
    return true;
  };
  if (usable()) return true;
  const fs::path dir = fs::path(ARMENV_BINARY_DIR) / "locale";
  if (!fs::exists(dir / kName)) {
    // generated aside and renamed into place: test processes run in parallel
    fs::create_directories(dir);
    const fs::path temp = dir / (std::string(kName) + ".tmp" + std::to_string(getpid()));
    const std::string cmd = "localedef -i de_DE -f UTF-8 '" + temp.string() + "' >/dev/null 2>&1";
    const int rc = std::system(cmd.c_str());
    std::error_code ec;
    if (rc == 0 || fs::exists(temp / "LC_NUMERIC")) fs::rename(temp, dir / kName, ec);
    fs::remove_all(temp, ec);
    if (!fs::exists(dir / kName)) return false;
  }
  setenv("LOCPATH", dir.c_str(), 1);
  *locpath = dir.string();
  return usable();
}

ModelPtr LoadAndRun(const std::string& mjcf) {
  ModelPtr m = LoadModelString(mjcf);
  DataPtr d = MakeData(m.get());
  for (int i = 0; i < kPassiveSteps; ++i) mj_step(m.get(), d.get());
  for (int w = 0; w < mjNWARNING; ++w) {
    EXPECT_EQ(d->warning[w].number, 0)
        << "MuJoCo warning " << w << " after " << kPassiveSteps << " passive steps";
  }
  for (int i = 0; i < m->nq; ++i) EXPECT_TRUE(std::isfinite(d->qpos[i]));
  return m;
}

namespace {

double RelDiff(double a, double b, double scale) {
  return std::abs(a - b) / std::max({std::abs(a), std::abs(b), scale, 1e-300});
}

// (model) => mass of every body that moves (not welded to the world)
double MovingMass(const mjModel* m) {
  double total = 0;
  for (int b = 1; b < m->nbody; ++b) {
    if (m->body_weldid[b] != 0) total += m->body_mass[b];
  }
  return total;
}

// (model, body) => inertia tensor about the COM in the body frame (3x3)
Eigen::Matrix3d BodyInertia(const mjModel* m, int b) {
  const mjtNum* q = m->body_iquat + 4 * b;
  Eigen::Matrix3d r = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  Eigen::Vector3d diag(m->body_inertia[3 * b], m->body_inertia[3 * b + 1],
                       m->body_inertia[3 * b + 2]);
  return r * diag.asDiagonal() * r.transpose();
}

}  // namespace

void ExpectSamePhysics(const mjModel* ref, const mjModel* ours, const CompareOptions& opt) {
  // moving mass
  const double ref_mass = MovingMass(ref);
  EXPECT_LE(RelDiff(MovingMass(ours), ref_mass, 0), kPhysicsRelTol)
      << "moving mass: ours " << MovingMass(ours) << ", MuJoCo's import " << ref_mass;

  // joints by name: same type, range, axis; per-body mass properties
  std::vector<int> ours_of_ref(ref->njnt, -1);
  for (int j = 0; j < ref->njnt; ++j) {
    const char* name = mj_id2name(ref, mjOBJ_JOINT, j);
    ASSERT_NE(name, nullptr);
    const int k = mj_name2id(ours, mjOBJ_JOINT, name);
    ASSERT_GE(k, 0) << "joint " << name << " of MuJoCo's import is not in ours";
    ours_of_ref[j] = k;
    EXPECT_EQ(ours->jnt_type[k], ref->jnt_type[j]) << name;
    const auto& skip = opt.continuous_with_limits;
    if (std::find(skip.begin(), skip.end(), name) != skip.end()) {
      EXPECT_FALSE(ours->jnt_limited[k]) << name;
    } else {
      EXPECT_EQ(ours->jnt_limited[k], ref->jnt_limited[j]) << name;
    }
    if (ref->jnt_limited[j] && ours->jnt_limited[k]) {
      EXPECT_EQ(ours->jnt_range[2 * k], ref->jnt_range[2 * j]) << name;
      EXPECT_EQ(ours->jnt_range[2 * k + 1], ref->jnt_range[2 * j + 1]) << name;
    }
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(ours->jnt_axis[3 * k + c], ref->jnt_axis[3 * j + c], kAxisTol) << name;
    }
    if (!opt.per_body) continue;
    const int rb = ref->jnt_bodyid[j], ob = ours->jnt_bodyid[k];
    EXPECT_LE(RelDiff(ours->body_mass[ob], ref->body_mass[rb], 0), kPhysicsRelTol)
        << "body of joint " << name << ": mass " << ours->body_mass[ob] << " vs "
        << ref->body_mass[rb];
    for (int c = 0; c < 3; ++c) {
      EXPECT_LE(RelDiff(ours->body_ipos[3 * ob + c], ref->body_ipos[3 * rb + c], 1.0),
                kPhysicsRelTol)
          << "body of joint " << name << ": centre of mass " << c;
    }
    const Eigen::Matrix3d io = BodyInertia(ours, ob), ir = BodyInertia(ref, rb);
    const double iscale = ir.norm();
    EXPECT_LE((io - ir).norm() / std::max(iscale, 1e-300), opt.inertia_tol)
        << "body of joint " << name << ": inertia\n"
        << io << "\nvs\n"
        << ir;
  }
  ASSERT_EQ(ours->nv >= ref->nv, true);

  // mass matrix at random poses, rows/columns matched through joint names
  DataPtr dr = MakeData(ref), dq = MakeData(ours);
  std::mt19937 rng(12345);
  std::vector<mjtNum> mr(ref->nv * ref->nv), mo(ours->nv * ours->nv);
  for (int pose = 0; pose < opt.poses; ++pose) {
    mj_resetData(ref, dr.get());
    mj_resetData(ours, dq.get());
    for (int j = 0; j < ref->njnt; ++j) {
      const int k = ours_of_ref[j];
      if (ref->jnt_type[j] == mjJNT_FREE || ref->jnt_type[j] == mjJNT_BALL) continue;
      double lo = -M_PI, hi = M_PI;
      if (ref->jnt_limited[j]) {
        lo = ref->jnt_range[2 * j];
        hi = ref->jnt_range[2 * j + 1];
      }
      const double q = std::uniform_real_distribution<double>(lo, hi)(rng);
      dr->qpos[ref->jnt_qposadr[j]] = q;
      dq->qpos[ours->jnt_qposadr[k]] = q;
    }
    mj_forward(ref, dr.get());
    mj_forward(ours, dq.get());
    mj_fullM(ref, mr.data(), dr->qM);
    mj_fullM(ours, mo.data(), dq->qM);
    double scale = 0;
    for (double v : mr) scale = std::max(scale, std::abs(v));
    for (int a = 0; a < ref->njnt; ++a) {
      if (ref->jnt_type[a] == mjJNT_FREE || ref->jnt_type[a] == mjJNT_BALL) continue;
      for (int b = 0; b < ref->njnt; ++b) {
        if (ref->jnt_type[b] == mjJNT_FREE || ref->jnt_type[b] == mjJNT_BALL) continue;
        const int ra = ref->jnt_dofadr[a], rb = ref->jnt_dofadr[b];
        const int oa = ours->jnt_dofadr[ours_of_ref[a]], ob = ours->jnt_dofadr[ours_of_ref[b]];
        const double vr = mr[ra * ref->nv + rb], vo = mo[oa * ours->nv + ob];
        EXPECT_LE(std::abs(vr - vo), opt.mass_matrix_tol * std::max(scale, 1e-300))
            << "mj_fullM(" << mj_id2name(ref, mjOBJ_JOINT, a) << ", "
            << mj_id2name(ref, mjOBJ_JOINT, b) << ") at pose " << pose << ": ours " << vo
            << ", MuJoCo's import " << vr;
      }
    }
  }
}

}  // namespace armenv::convert::testing
