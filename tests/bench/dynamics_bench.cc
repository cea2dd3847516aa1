// Dynamics benchmarks on the paper arm: ours (env/dynamics) against MuJoCo and Orocos KDL in the
// same run. MuJoCo loads the same URDF through its own importer, constraints off. Each MuJoCo
// and KDL figure includes the kinematics its call needs, as ours does (ours always starts from
// q); "kernel" variants time MuJoCo's call alone on precomputed kinematics.
//   build/bin/dynamics_bench [--benchmark_repetitions=5 --benchmark_report_aggregates_only]
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <memory>
#include <string>
#include <vector>

#include "base/mujoco/mujoco_handles.h"
#include "env/dynamics/dynamics.h"
#include "env/dynamics/urdf_model.h"
#include "tests/env/dynamics_kdl_chain.h"

namespace {

namespace dyn = armenv::dynamics;

const std::string kUrdf = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.urdf";
const char* kTipLink = "link_05";

// one set-up shared by all benchmarks: the three models and a fixed state
struct Fixture {
  Fixture() {
    armenv::InitMujoco();
    model = dyn::ModelFromUrdfFile(kUrdf);
    data = std::make_unique<dyn::Data>(model);
    nv = model.nv();
    q = Eigen::VectorXd::LinSpaced(nv, 0.3, 1.1);
    qd = Eigen::VectorXd::LinSpaced(nv, -0.5, 0.7);
    qdd = Eigen::VectorXd::LinSpaced(nv, 0.2, -0.9);
    tau = Eigen::VectorXd::LinSpaced(nv, 5, -3);
    frame = model.FrameIndex(kTipLink);
    // MuJoCo
    m = armenv::LoadModelFile(kUrdf);
    m->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT;
    d = armenv::MakeData(m.get());
    for (int i = 0; i < nv; ++i) {
      const int j = mj_name2id(m.get(), mjOBJ_JOINT, model.bodies[i].joint_name.c_str());
      d->qpos[m->jnt_qposadr[j]] = q[i];
      d->qvel[m->jnt_dofadr[j]] = qd[i];
      d->qacc[m->jnt_dofadr[j]] = qdd[i];
      d->qfrc_applied[m->jnt_dofadr[j]] = tau[i];
    }
    mj_forward(m.get(), d.get());
    body = mj_name2id(m.get(), mjOBJ_BODY, kTipLink);
    jacp.resize(3 * m->nv);
    jacr.resize(3 * m->nv);
    full.resize(m->nv * m->nv);
    result.resize(m->nv);
    // KDL
    urdf = urdf::parseURDFFile(kUrdf);
    std::vector<std::string> names;
    chain = dyn::testing::KdlChainTo(*urdf, kTipLink, &names);
    kq = KDL::JntArray(nv);
    kqd = KDL::JntArray(nv);
    kqdd = KDL::JntArray(nv);
    ktau = KDL::JntArray(nv);
    kout = KDL::JntArray(nv);
    for (int i = 0; i < nv; ++i) {
      const int b = model.BodyIndex(names[i]);
      kq(i) = q[b];
      kqd(i) = qd[b];
      kqdd(i) = qdd[b];
      ktau(i) = tau[b];
    }
    wrenches.assign(chain.getNrOfSegments(), KDL::Wrench::Zero());
    kmass = KDL::JntSpaceInertiaMatrix(nv);
    kjac = KDL::Jacobian(nv);
  }
  dyn::Model model;
  std::unique_ptr<dyn::Data> data;
  int nv = 0, frame = -1, body = -1;
  Eigen::VectorXd q, qd, qdd, tau;
  armenv::ModelPtr m;
  armenv::DataPtr d;
  std::vector<mjtNum> jacp, jacr, full, result;
  urdf::ModelInterfaceSharedPtr urdf;
  KDL::Chain chain;
  KDL::JntArray kq, kqd, kqdd, ktau, kout;
  KDL::Wrenches wrenches;
  KDL::JntSpaceInertiaMatrix kmass;
  KDL::Jacobian kjac;
};

Fixture& F() {
  static Fixture f;
  return f;
}

// ---- ours
void BM_Ours_FK(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    dyn::ForwardKinematics(f.model, *f.data, f.q);
    benchmark::DoNotOptimize(f.data->position.back());
  }
}
void BM_Ours_Jacobian(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    dyn::ForwardKinematics(f.model, *f.data, f.q);
    dyn::ComputeFrameJacobian(f.model, *f.data, f.frame);
    benchmark::DoNotOptimize(f.data->jacobian.data());
  }
}
void BM_Ours_Rnea(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    dyn::Rnea(f.model, *f.data, f.q, f.qd, f.qdd);
    benchmark::DoNotOptimize(f.data->tau.data());
  }
}
void BM_Ours_MassMatrixCrba(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    dyn::ComputeMassMatrix(f.model, *f.data, f.q);
    benchmark::DoNotOptimize(f.data->M.data());
  }
}
void BM_Ours_MassMatrixJacobians(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    dyn::ComputeMassMatrixFromJacobians(f.model, *f.data, f.q);
    benchmark::DoNotOptimize(f.data->M.data());
  }
}
void BM_Ours_CoriolisMatrix(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    dyn::ComputeCoriolisMatrix(f.model, *f.data, f.q, f.qd);
    benchmark::DoNotOptimize(f.data->C.data());
  }
}
void BM_Ours_ForwardDynamics(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    const bool ok = dyn::ForwardDynamics(f.model, *f.data, f.q, f.qd, f.tau);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(f.data->qdd.data());
  }
}

// ---- MuJoCo (the kinematics each call needs, then the call)
void BM_Mujoco_FK(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    mj_kinematics(f.m.get(), f.d.get());
    benchmark::DoNotOptimize(f.d->xpos);
  }
}
void BM_Mujoco_Jacobian(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    mj_kinematics(f.m.get(), f.d.get());
    mj_comPos(f.m.get(), f.d.get());
    mj_jacBody(f.m.get(), f.d.get(), f.jacp.data(), f.jacr.data(), f.body);
    benchmark::DoNotOptimize(f.jacp.data());
  }
}
void BM_Mujoco_Rne(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    mj_kinematics(f.m.get(), f.d.get());
    mj_comPos(f.m.get(), f.d.get());
    mj_comVel(f.m.get(), f.d.get());
    mj_rne(f.m.get(), f.d.get(), 1, f.result.data());
    benchmark::DoNotOptimize(f.result.data());
  }
}
void BM_Mujoco_RneKernel(benchmark::State& st) {
  auto& f = F();
  mj_forward(f.m.get(), f.d.get());
  for (auto _ : st) {
    mj_rne(f.m.get(), f.d.get(), 1, f.result.data());
    benchmark::DoNotOptimize(f.result.data());
  }
}
void BM_Mujoco_FullM(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    mj_kinematics(f.m.get(), f.d.get());
    mj_comPos(f.m.get(), f.d.get());
    mj_crb(f.m.get(), f.d.get());
    mj_fullM(f.m.get(), f.full.data(), f.d->qM);
    benchmark::DoNotOptimize(f.full.data());
  }
}
void BM_Mujoco_FullMKernel(benchmark::State& st) {
  auto& f = F();
  mj_forward(f.m.get(), f.d.get());
  for (auto _ : st) {
    mj_crb(f.m.get(), f.d.get());
    mj_fullM(f.m.get(), f.full.data(), f.d->qM);
    benchmark::DoNotOptimize(f.full.data());
  }
}
void BM_Mujoco_Forward(benchmark::State& st) {
  auto& f = F();
  for (auto _ : st) {
    mj_forward(f.m.get(), f.d.get());
    benchmark::DoNotOptimize(f.d->qacc);
  }
}

// ---- KDL
void BM_Kdl_FK(benchmark::State& st) {
  auto& f = F();
  KDL::ChainFkSolverPos_recursive solver(f.chain);
  KDL::Frame out;
  for (auto _ : st) {
    solver.JntToCart(f.kq, out);
    benchmark::DoNotOptimize(out);
  }
}
void BM_Kdl_Jacobian(benchmark::State& st) {
  auto& f = F();
  KDL::ChainJntToJacSolver solver(f.chain);
  for (auto _ : st) {
    solver.JntToJac(f.kq, f.kjac);
    benchmark::DoNotOptimize(f.kjac.data.data());
  }
}
void BM_Kdl_Rne(benchmark::State& st) {
  auto& f = F();
  KDL::ChainIdSolver_RNE solver(f.chain, KDL::Vector(0, 0, -9.81));
  for (auto _ : st) {
    solver.CartToJnt(f.kq, f.kqd, f.kqdd, f.wrenches, f.kout);
    benchmark::DoNotOptimize(f.kout.data.data());
  }
}
void BM_Kdl_Mass(benchmark::State& st) {
  auto& f = F();
  KDL::ChainDynParam solver(f.chain, KDL::Vector(0, 0, -9.81));
  for (auto _ : st) {
    solver.JntToMass(f.kq, f.kmass);
    benchmark::DoNotOptimize(f.kmass.data.data());
  }
}
void BM_Kdl_Coriolis(benchmark::State& st) {
  auto& f = F();
  KDL::ChainDynParam solver(f.chain, KDL::Vector(0, 0, -9.81));
  for (auto _ : st) {
    solver.JntToCoriolis(f.kq, f.kqd, f.kout);
    benchmark::DoNotOptimize(f.kout.data.data());
  }
}
void BM_Kdl_ForwardDynamics(benchmark::State& st) {
  auto& f = F();
  KDL::ChainFdSolver_RNE solver(f.chain, KDL::Vector(0, 0, -9.81));
  for (auto _ : st) {
    solver.CartToJnt(f.kq, f.kqd, f.ktau, f.wrenches, f.kout);
    benchmark::DoNotOptimize(f.kout.data.data());
  }
}

BENCHMARK(BM_Ours_FK);
BENCHMARK(BM_Mujoco_FK);
BENCHMARK(BM_Kdl_FK);
BENCHMARK(BM_Ours_Jacobian);
BENCHMARK(BM_Mujoco_Jacobian);
BENCHMARK(BM_Kdl_Jacobian);
BENCHMARK(BM_Ours_Rnea);
BENCHMARK(BM_Mujoco_Rne);
BENCHMARK(BM_Mujoco_RneKernel);
BENCHMARK(BM_Kdl_Rne);
BENCHMARK(BM_Ours_MassMatrixCrba);
BENCHMARK(BM_Ours_MassMatrixJacobians);
BENCHMARK(BM_Mujoco_FullM);
BENCHMARK(BM_Mujoco_FullMKernel);
BENCHMARK(BM_Kdl_Mass);
BENCHMARK(BM_Ours_CoriolisMatrix);
BENCHMARK(BM_Kdl_Coriolis);
BENCHMARK(BM_Ours_ForwardDynamics);
BENCHMARK(BM_Mujoco_Forward);
BENCHMARK(BM_Kdl_ForwardDynamics);

}  // namespace

BENCHMARK_MAIN();
