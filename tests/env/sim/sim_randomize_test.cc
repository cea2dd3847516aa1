// Domain randomisation (randomize.h): each distribution passes a Kolmogorov-Smirnov test, the
// env's draws are those distributions applied to the nominal values, drawn masses, inertias and
// centres of mass agree with MuJoCo's own compiler on the same numbers (mass matrix and inverse
// dynamics at random states), results are bit-identical across thread counts and batch splits,
// and an empty section is exactly no randomisation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <stdexcept>

#include "base/io/yaml_input.h"
#include "env/sim/batch.h"
#include "env/sim/env.h"
#include "env/sim/random.h"
#include "env/sim/randomize.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

// Kolmogorov-Smirnov: the asymptotic critical value of sqrt(n) D at α = 0.01 (1.628); a correct
// sampler fails one test in a hundred seeds, and the seeds are fixed
constexpr double kKsAlpha001 = 1.628;
// samples per distribution
constexpr int kSamples = 4000;
// drawn physics against the compiled model: relative, for values that went through one
// multiplication (compiler and in-place edit round the same products differently)
constexpr double kCompiledTol = 1e-12;
// resets whose draws feed the env-level KS tests
constexpr int kEpisodes = 400;

// (samples, cdf) => sqrt(n) times the KS statistic sup |F_n - F|
template <typename Cdf>
double KsStatistic(std::vector<double> x, Cdf cdf) {
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double d = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double f = cdf(x[i]);
    d = std::max({d, std::abs(f - i / n), std::abs((i + 1) / n - f)});
  }
  return std::sqrt(n) * d;
}

Distribution Dist(double a, double b, DistKind kind = DistKind::kUniform) {
  Distribution d;
  d.kind = kind;
  d.a = a;
  d.b = b;
  return d;
}

TEST(SimRandomize, EachDistributionPassesKolmogorovSmirnov) {
  std::mt19937_64 rng(11);
  Distribution normal = Dist(0.3, 0.2, DistKind::kNormal);
  for (const Distribution& d : {Dist(0.8, 1.2), Dist(0.5, 2.0, DistKind::kLogUniform), normal}) {
    std::vector<double> x(kSamples);
    for (double& v : x) v = Draw(d, &rng);
    const double ks = KsStatistic(x, [&](double v) { return DistributionCdf(d, v); });
    EXPECT_LT(ks, kKsAlpha001) << "kind " << static_cast<int>(d.kind);
    // and a wrong hypothesis is caught: the same samples against a shifted distribution
    Distribution shifted = d;
    shifted.a *= 1.1;
    if (d.kind == DistKind::kUniform) shifted.b *= 1.1;
    EXPECT_GT(KsStatistic(x, [&](double v) { return DistributionCdf(shifted, v); }), kKsAlpha001);
  }
  // the clipped normal: every draw inside, the atoms at the bounds have the tails' weights
  // (binomial, within 4 standard deviations), the inside follows the normal
  Distribution clipped = normal;
  clipped.clip_low = 0.1;
  clipped.clip_high = 0.6;
  std::vector<double> inside;
  int at_low = 0, at_high = 0;
  for (int k = 0; k < kSamples; ++k) {
    const double v = Draw(clipped, &rng);
    ASSERT_GE(v, 0.1);
    ASSERT_LE(v, 0.6);
    if (v == 0.1) {
      ++at_low;
    } else if (v == 0.6) {
      ++at_high;
    } else {
      inside.push_back(v);
    }
  }
  const double p_low = DistributionCdf(normal, 0.1), p_high = 1 - DistributionCdf(normal, 0.6);
  EXPECT_NEAR(at_low, kSamples * p_low, 4 * std::sqrt(kSamples * p_low * (1 - p_low)));
  EXPECT_NEAR(at_high, kSamples * p_high, 4 * std::sqrt(kSamples * p_high * (1 - p_high)));
  const double mass_inside = 1 - p_low - p_high;
  EXPECT_LT(
      KsStatistic(inside,
                  [&](double v) { return (DistributionCdf(normal, v) - p_low) / mass_inside; }),
      kKsAlpha001);
}

const char* kRandomizeYaml = R"(randomize:
  mass: {scale: {uniform: [0.8, 1.2]}}
  com: {offset: {normal: [0, 0.01], clip: [-0.02, 0.02]}, bodies: [link2, link3]}
  damping: {scale: {log_uniform: [0.5, 2]}}
  armature: {value: {uniform: [0.005, 0.02]}}
  pid_p: {scale: {uniform: [0.9, 1.1]}, joints: [joint2]}
  effort_limit: {scale: {uniform: [0.7, 1.0]}, shared: true}
  gravity: {scale: {uniform: [0.9, 1.1]}}
  actuator_lag: {value: {uniform: [0.001, 0.01]}}
  target_region: {scale: {uniform: [0.3, 1.0]}}
  action_noise: {value: {uniform: [0, 0.02]}}
  observation_noise: {qpos: {uniform: [0, 0.001]}, qvel: {normal: [0.01, 0.002], clip: [0, 1]}}
task: {kind: reach}
max_episode_steps: 15
)";

std::shared_ptr<const ArmModel> RandomArm(const std::string& yaml = kRandomizeYaml) {
  return testing::TestArm(ParseEnvConfigYaml(yaml, "randomize.yaml"));
}

// (arm, field name) => its offset and size in the observation
const ObservationField& Field(const ArmModel& arm, const std::string& name) {
  for (const auto& f : arm.observation_spec().fields) {
    if (f.name == name) return f;
  }
  throw std::invalid_argument("no field " + name);
}

TEST(SimRandomize, EpisodeDrawsFollowTheirDistributionsAndStayConsistent) {
  auto arm = RandomArm();
  const mjModel* m0 = arm->mj();
  Env env(arm);
  ASSERT_NE(env.mj(), m0);  // a private copy
  const ObservationField& mass = Field(*arm, "dr_mass");
  const ObservationField& damping = Field(*arm, "dr_damping");
  const ObservationField& com = Field(*arm, "dr_com");
  ASSERT_EQ(mass.size, 5);  // every body with mass
  ASSERT_EQ(com.size, 6);   // two bodies, three axes
  std::vector<double> mass_scale, damping_scale, com_offset;
  const int link2 = mj_name2id(m0, mjOBJ_BODY, "link2");
  for (int e = 0; e < kEpisodes; ++e) {
    env.Reset(1000 + e);
    const std::vector<double> obs = env.Observe();
    const mjModel* m = env.mj();
    for (int b = 1; b < m->nbody; ++b) {
      const double s = m->body_mass[b] / m0->body_mass[b];
      EXPECT_EQ(obs[mass.offset + b - 1], m->body_mass[b]);
      // a density scale: the inertia scales with the mass, exactly the same factor
      for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(m->body_inertia[3 * b + a], m0->body_inertia[3 * b + a] * s,
                    kCompiledTol * m0->body_inertia[3 * b + a]);
      }
      mass_scale.push_back(s);
    }
    for (int k = 0; k < arm->nu(); ++k) {
      const int dof = arm->joints()[k].dof_adr;
      EXPECT_EQ(obs[damping.offset + k], m->dof_damping[dof]);
      damping_scale.push_back(m->dof_damping[dof] / m0->dof_damping[dof]);
    }
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(obs[com.offset + a], m->body_ipos[3 * link2 + a]);
      com_offset.push_back(m->body_ipos[3 * link2 + a] - m0->body_ipos[3 * link2 + a]);
    }
    // the drawn fields are not noisy, the target is inside the arm's reach box
    EXPECT_GE(obs[Field(*arm, "dr_target_region").offset], 0.3);
  }
  EXPECT_LT(KsStatistic(mass_scale, [](double v) { return DistributionCdf(Dist(0.8, 1.2), v); }),
            kKsAlpha001);
  EXPECT_LT(
      KsStatistic(damping_scale,
                  [](double v) { return DistributionCdf(Dist(0.5, 2, DistKind::kLogUniform), v); }),
      kKsAlpha001);
  Distribution com_dist = Dist(0, 0.01, DistKind::kNormal);
  com_dist.clip_low = -0.02;
  com_dist.clip_high = 0.02;
  // the offsets as drawn: a clipped normal (atoms tested above), here its interior's law
  std::vector<double> inside;
  for (double v : com_offset) {
    if (std::abs(v) < 0.02 - 1e-12) inside.push_back(v);
  }
  const double p = DistributionCdf(com_dist, -0.02 + 1e-12);
  EXPECT_LT(KsStatistic(inside,
                        [&](double v) { return (DistributionCdf(com_dist, v) - p) / (1 - 2 * p); }),
            2 * kKsAlpha001);  // offsets rounded by the addition to ipos: a looser bound
}

// (the test arm's MJCF, the env's drawn model) => the same MJCF with every body's drawn inertial
// and the drawn joint damping / armature and gravity written out, for MuJoCo's compiler
std::string DrawnArmXml(const mjModel* m) {
  std::string xml = testing::TestArmXml();
  char buf[512];
  for (int b = 1; b < m->nbody; ++b) {
    const std::string open = "<body name=\"" + std::string(mj_id2name(m, mjOBJ_BODY, b)) + "\"";
    size_t at = xml.find(open);
    at = xml.find('>', at) + 1;
    std::snprintf(buf, sizeof buf,
                  "<inertial pos=\"%.17g %.17g %.17g\" quat=\"%.17g %.17g %.17g %.17g\" "
                  "mass=\"%.17g\" diaginertia=\"%.17g %.17g %.17g\"/>",
                  m->body_ipos[3 * b], m->body_ipos[3 * b + 1], m->body_ipos[3 * b + 2],
                  m->body_iquat[4 * b], m->body_iquat[4 * b + 1], m->body_iquat[4 * b + 2],
                  m->body_iquat[4 * b + 3], m->body_mass[b], m->body_inertia[3 * b],
                  m->body_inertia[3 * b + 1], m->body_inertia[3 * b + 2]);
    xml.insert(at, buf);
    // the joint right after carries the drawn damping and armature
    const size_t joint = xml.find("<joint ", at);
    std::snprintf(buf, sizeof buf, "<joint damping=\"%.17g\" armature=\"%.17g\" ",
                  m->dof_damping[b - 1], m->dof_armature[b - 1]);
    xml.replace(joint, 7, buf);
  }
  std::snprintf(buf, sizeof buf, "gravity=\"%.17g %.17g %.17g\"", m->opt.gravity[0],
                m->opt.gravity[1], m->opt.gravity[2]);
  xml.replace(xml.find("gravity=\"0 0 -9.81\""), 19, buf);
  return xml;
}

TEST(SimRandomize, DrawnArmMatchesMujocosCompiledModel) {
  auto arm = RandomArm();
  Env env(arm);
  std::mt19937_64 rng(5);
  for (uint64_t seed : {3u, 4u, 5u}) {
    env.Reset(seed);
    const mjModel* m = env.mj();
    ModelPtr compiled = LoadModelString(DrawnArmXml(m), "drawn.xml");
    compiled->opt.timestep = m->opt.timestep;
    ASSERT_EQ(compiled->nbody, m->nbody);
    for (int b = 1; b < m->nbody; ++b) {
      EXPECT_NEAR(compiled->body_mass[b], m->body_mass[b], kCompiledTol * m->body_mass[b]);
      EXPECT_NEAR(compiled->body_subtreemass[b], m->body_subtreemass[b],
                  kCompiledTol * m->body_subtreemass[b]);
      for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(compiled->body_ipos[3 * b + a], m->body_ipos[3 * b + a], 1e-15);
        EXPECT_NEAR(compiled->body_inertia[3 * b + a], m->body_inertia[3 * b + a],
                    kCompiledTol * m->body_inertia[3 * b + a]);
      }
    }
    // MuJoCo's constants of qpos0 (mj_setConst on the copy, the compiler on the text)
    for (int i = 0; i < m->nv; ++i) {
      EXPECT_NEAR(compiled->dof_invweight0[i], m->dof_invweight0[i], 1e-9 * m->dof_invweight0[i]);
    }
    // the mass matrix and the inverse dynamics at random states
    DataPtr a = MakeData(m), c = MakeData(compiled.get());
    for (int trial = 0; trial < 5; ++trial) {
      for (int i = 0; i < m->nq; ++i) {
        a->qpos[i] = c->qpos[i] = Uniform(&rng, -1.5, 1.5);
        a->qvel[i] = c->qvel[i] = Uniform(&rng, -2, 2);
        a->qacc[i] = c->qacc[i] = Uniform(&rng, -5, 5);
      }
      mj_forward(m, a.get());
      mj_forward(compiled.get(), c.get());
      std::vector<mjtNum> ma(m->nv * m->nv), mc(m->nv * m->nv), ra(m->nv), rc(m->nv);
      mj_fullM(m, ma.data(), a->qM);
      mj_fullM(compiled.get(), mc.data(), c->qM);
      for (size_t i = 0; i < ma.size(); ++i)
        EXPECT_NEAR(ma[i], mc[i], 1e-12 * (1 + std::abs(mc[i])));
      for (int i = 0; i < m->nv; ++i) {
        a->qacc[i] = c->qacc[i] = Uniform(&rng, -5, 5);
      }
      mj_rne(m, a.get(), 1, ra.data());
      mj_rne(compiled.get(), c.get(), 1, rc.data());
      for (int i = 0; i < m->nv; ++i) EXPECT_NEAR(ra[i], rc[i], 1e-10 * (1 + std::abs(rc[i])));
      for (int i = 0; i < m->nv; ++i) {
        EXPECT_NEAR(a->qfrc_passive[i], c->qfrc_passive[i],
                    1e-12 * (1 + std::abs(c->qfrc_passive[i])));
      }
    }
  }
}

// (batch of n envs on t threads, seeded, steps) => every observation of a random-action run
std::vector<double> BatchRun(const std::shared_ptr<const ArmModel>& arm, int n, int threads,
                             int steps) {
  Batch batch(arm, n, threads);
  const int obs = batch.observation_size(), nu = batch.action_size();
  std::vector<double> out(n * obs), all;
  batch.ResetAll(21, out.data());
  all = out;
  std::vector<double> actions(n * nu);
  std::vector<StepResult> results(n);
  for (int k = 0; k < steps; ++k) {
    for (int i = 0; i < n * nu; ++i) actions[i] = 0.5 * std::sin(0.3 * k + i);
    batch.StepAll(ActionMode::kPosition, actions.data(), results.data(), out.data());
    all.insert(all.end(), out.begin(), out.end());
  }
  return all;
}

TEST(SimRandomize, BitIdenticalAcrossThreadsAndSplits) {
  auto arm = RandomArm();
  const std::vector<double> one = BatchRun(arm, 4, 1, 40);
  EXPECT_EQ(one, BatchRun(arm, 4, 2, 40));
  // env 2 of the batch alone, seeded as the batch seeds it
  Env env(arm);
  env.Reset(DeriveEnvSeed(21, 2));
  const int obs = env.observation_size(), nu = env.action_size();
  std::vector<double> o = env.Observe();
  EXPECT_TRUE(std::equal(o.begin(), o.end(), one.begin() + 2 * obs));
  for (int k = 0; k < 40; ++k) {
    std::vector<double> a(nu);
    for (int i = 0; i < nu; ++i) a[i] = 0.5 * std::sin(0.3 * k + 2 * nu + i);
    env.Step(ActionMode::kPosition, a);
    o = env.Observe();
    ASSERT_TRUE(std::equal(o.begin(), o.end(), one.begin() + (4 * (k + 1) + 2) * obs))
        << "step " << k;
  }
}

TEST(SimRandomize, AnEmptySectionIsNoRandomisation) {
  EnvConfig plain_config;
  plain_config.task.name = "reach";
  plain_config.max_episode_steps = 15;
  auto plain = testing::TestArm(plain_config);
  auto empty = RandomArm("randomize: {}\ntask: {kind: reach}\nmax_episode_steps: 15\n");
  EXPECT_TRUE(empty->randomize_plan().empty());
  EXPECT_EQ(empty->observation_spec().size, plain->observation_spec().size);
  EXPECT_EQ(WriteEnvConfigYaml(empty->config()), WriteEnvConfigYaml(plain_config));
  EXPECT_EQ(BatchRun(plain, 3, 2, 30), BatchRun(empty, 3, 1, 30));
  Env env(empty);
  EXPECT_EQ(env.mj(), empty->mj());
}

// the randomisation file itself (--randomize): a duplicate key, and a file over the config-file
// limit, each refused naming the file
TEST(SimRandomize, TheFileRefusesDuplicateKeysAndHugeFiles) {
  const std::string path = ::testing::TempDir() + "/sim_randomize_dup.yaml";
  auto refusal = [&](const std::string& text) {
    { std::ofstream(path) << text; }
    try {
      (void)LoadRandomizeFile(path);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(refusal("randomize:\n  mass: {scale: {uniform: [0.5, 0.6]}}\n"
                    "  damping: {scale: {uniform: [1, 2]}}\n"
                    "  mass: {scale: {uniform: [1.5, 1.6]}}\n"),
            path + ":4: duplicate key 'mass' in randomize (first at line 2)");
  EXPECT_EQ(refusal("mass: {scale: {uniform: [0.5, 0.6]}}\n"), "");
  const std::string huge = "# " + std::string(kMaxConfigFileBytes, 'x') + "\n";
  EXPECT_EQ(refusal(huge), path + ": cannot read the randomisation file: is " +
                               std::to_string(huge.size()) +
                               " bytes, over the 1048576-byte (1 MiB) input limit");
  std::remove(path.c_str());
}

TEST(SimRandomize, TheSectionRoundTripsAndBadEntriesNameTheirLine) {
  const EnvConfig c = ParseEnvConfigYaml(kRandomizeYaml, "r.yaml");
  const std::string text = WriteEnvConfigYaml(c);
  EXPECT_EQ(WriteEnvConfigYaml(ParseEnvConfigYaml(text)), text);
  auto expect_error = [](const std::string& yaml, const std::string& needle) {
    try {
      (void)RandomArm(yaml);
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error("randomize:\n  mas: {scale: {uniform: [1, 2]}}\n", "randomize.yaml:2");
  expect_error("randomize:\n  mass: {scale: {uniform: [2, 1]}}\n", "low must be <= high");
  expect_error("randomize:\n  mass: {scale: {log_uniform: [0, 1]}}\n", "low must be > 0");
  expect_error("randomize:\n  mass: {scale: {normal: [1, 0]}}\n", "standard deviation");
  expect_error("randomize:\n  com: {scale: {uniform: [1, 2]}}\n", "not an operation of com");
  expect_error("randomize:\n  mass: {scale: {uniform: [1, 2]}, bodies: [nope]}\n",
               "randomize.yaml:2: randomize.mass: unknown body 'nope'");
  expect_error("randomize:\n  damping: {scale: {uniform: [1, 2]}, joints: [nope]}\n",
               "unknown actuated joint 'nope'");
  expect_error("randomize:\n  observation_noise: {qpoz: {uniform: [0, 1]}}\n",
               "unknown observation field 'qpoz'");
  expect_error("randomize:\n  mass: {scale: {uniform: [1, 2]}, value: {uniform: [1, 2]}}\n",
               "exactly one of scale, offset, value");
  expect_error("randomize:\n  mass: {scale: {uniform: [1, 2]}, bodies: [link2, link2]}\n",
               "randomize.yaml:2: randomize.mass.bodies: 'link2' given twice");
  expect_error("randomize:\n  mass: {scale: {uniform: [1, 2]}, joints: [j1]}\n",
               "unknown key 'randomize.mass.joints'");
  expect_error("randomize:\n  gravity: {offset: {uniform: [0, 1]}, shared: maybe}\n",
               "randomize.gravity.shared must be true or false");
  // the target region is a fraction: below 0 is refused like above 1
  expect_error("randomize:\n  target_region: {value: {uniform: [-1, -0.5]}}\n",
               "randomize.yaml:2: randomize.target_region: the region is a fraction in [0, 1], "
               "drawn in [-1, -0.5]");
  expect_error("randomize:\n  target_region: {scale: {uniform: [-0.5, 1]}}\n",
               "the region is a fraction in [0, 1], drawn in [-0.5, 1]");
  expect_error("randomize:\n  target_region: {value: {uniform: [0.5, 1.5]}}\n",
               "the region is a fraction in [0, 1], drawn in [0.5, 1.5]");
  // a key given twice is an error naming both lines, never "the last one wins"
  expect_error(
      "randomize:\n  mass: {scale: {uniform: [1, 2]}}\n  mass: {scale: {uniform: [3, "
      "4]}}\n",
      "randomize.yaml:3: duplicate key 'mass' in randomize (first at line 2)");
  expect_error("randomize:\n  mass: {scale: {uniform: [1, 2]}, scale: {uniform: [3, 4]}}\n",
               "randomize.yaml:2: duplicate key 'scale' in randomize.mass (first at line 2)");
  expect_error("max_episode_steps: 10\nmax_episode_steps: 20\n",
               "randomize.yaml:2: duplicate key 'max_episode_steps' (first at line 1)");
}

// scene objects: object_size scales each selected object's solid (shape and density kept) and it
// rests at its drawn height; object_friction sets its sliding friction and its contact pairs
// follow MuJoCo's rule (the larger of the two); both seeded, within their bounds, in the drawn
// observation fields; a name that is no scene object is an error naming the line
const char* kObjectsYaml = R"(scene:
  table: {size: [0.5, 0.8], height: 0.3, position: [0.65, 0], friction: 0.7}
  objects:
    - {name: cube, shape: box, size: [0.05, 0.05, 0.05], mass: 0.1,
       region: {low: [0.55, -0.2], high: [0.75, 0.2]}}
    - {name: ball, shape: sphere, size: [0.03], density: 500, region: {low: [0.55, -0.2], high: [0.75, 0.2]}}
randomize:
  object_size: {scale: {uniform: [0.6, 1.4]}, objects: [cube]}
  object_friction: {value: {uniform: [0.2, 1.5]}}
max_episode_steps: 200
)";
// a resting cube's centre at the table's top plus half its drawn height, within this (m)
constexpr double kRestTolerance = 1e-3;

TEST(SimRandomize, ObjectSizesAndFrictionsAreDrawnConsistently) {
  auto arm = testing::TestArm(ParseEnvConfigYaml(kObjectsYaml, "objects.yaml"), true);
  const mjModel* m0 = arm->mj();
  const auto& objects = arm->physics().objects;
  const int cube = objects[0].geom_id, ball = objects[1].geom_id;
  const int table = mj_name2id(m0, mjOBJ_GEOM, "scene_table");
  const ObservationField& size_field = Field(*arm, "dr_object_size");
  const ObservationField& friction_field = Field(*arm, "dr_object_friction");
  ASSERT_EQ(size_field.size, 1);
  ASSERT_EQ(friction_field.size, 2);
  EXPECT_EQ(size_field.low[0], 0.6 * 0.05);
  EXPECT_EQ(size_field.high[0], 1.4 * 0.05);
  Env a(arm), b(arm);
  std::vector<double> sizes;
  for (uint64_t seed = 0; seed < 12; ++seed) {
    SCOPED_TRACE(seed);
    a.Reset(seed);
    b.Reset(seed);
    EXPECT_TRUE(testing::Snap(a) == testing::Snap(b));
    const std::vector<double> obs = a.Observe();
    const double edge = obs[size_field.offset], ratio = edge / 0.05;
    sizes.push_back(edge);
    EXPECT_GE(edge, 0.6 * 0.05);
    EXPECT_LE(edge, 1.4 * 0.05);
    // the private model: the cube's solid scaled, density kept; the ball as it was
    const mjModel* m = a.mj();
    for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(m->geom_size[3 * cube + i], 0.025 * ratio);
    EXPECT_DOUBLE_EQ(m->body_mass[objects[0].body_id], 0.1 * ratio * ratio * ratio);
    EXPECT_DOUBLE_EQ(m->body_inertia[3 * objects[0].body_id],
                     m0->body_inertia[3 * objects[0].body_id] * std::pow(ratio, 5));
    EXPECT_EQ(m->geom_size[3 * ball], 0.03);
    // frictions: the geoms' and the pairs' (the larger of the two geoms')
    for (int k = 0; k < 2; ++k) {
      const double f = obs[friction_field.offset + k];
      EXPECT_GE(f, 0.2);
      EXPECT_LE(f, 1.5);
      EXPECT_EQ(m->geom_friction[3 * objects[k].geom_id], f);
    }
    for (int p = 0; p < m->npair; ++p) {
      const int g1 = m->pair_geom1[p], g2 = m->pair_geom2[p];
      if ((g1 == cube && g2 == table) || (g1 == table && g2 == cube)) {
        EXPECT_EQ(m->pair_friction[5 * p], std::max(obs[friction_field.offset], 0.7));
      }
    }
    // placed at its drawn size: it rests on the table at its drawn height
    const double z0 = a.data()->qpos[objects[0].qpos_adr + 2];
    EXPECT_NEAR(z0, 0.3 + edge / 2 + kSceneDropClearance, 1e-12);
  }
  // the draws differ between seeds
  EXPECT_NE(sizes[0], sizes[1]);
  // at rest after a second, the cube sits on the table at its drawn height
  a.Reset(5);
  std::vector<double> hold(arm->nu());
  for (int k = 0; k < arm->nu(); ++k) hold[k] = a.data()->qpos[arm->joints()[k].qpos_adr];
  for (int t = 0; t < 50; ++t) a.Step(ActionMode::kPosition, hold);
  const double edge = a.Observe()[size_field.offset];
  EXPECT_NEAR(a.data()->qpos[objects[0].qpos_adr + 2], 0.3 + edge / 2, kRestTolerance);
  // bad names
  try {
    std::string yaml = kObjectsYaml;
    yaml.replace(yaml.find("objects: [cube]"), 15, "objects: [nope]");
    (void)testing::TestArm(ParseEnvConfigYaml(yaml, "objects.yaml"), true);
    ADD_FAILURE() << "accepted an unknown object";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "objects.yaml:8: randomize.object_size: unknown scene object 'nope'"),
              std::string::npos)
        << e.what();
  }
  try {
    (void)RandomArm("randomize:\n  object_friction: {value: {uniform: [0, 1]}}\n");
    ADD_FAILURE() << "accepted object_friction without a scene";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("randomize.yaml:2: randomize.object_friction: the scene "
                                         "has no objects"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace armenv::sim
