// Collision passes (mjcf/convert/collision_pass.h) on the paper arm: pruning is deterministic,
// every exclude says why, on fresh samples no pair excluded as "never" touches and the kept
// pairs' contacts are exactly those of the unpruned model; capsule colliders change the shapes
// and nothing else.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "mjcf/convert/collision_pass.h"
#include "mjcf/convert/convert.h"
#include "mjcf/convert/urdf_reader.h"
#include "tests/mjcf/convert/convert_test_util.h"

namespace armenv::convert {
namespace {

namespace fs = std::filesystem;

const std::string kPaperUrdf =
    (fs::path(ARMENV_SOURCE_DIR) / "mjcf" / "models" / "paper_arm5.urdf").string();
// samples of the pruning runs here, and fresh samples (another seed) of the checks
constexpr int kPruneSamples = 3000;
constexpr int kFreshSamples = 3000;
constexpr uint64_t kFreshSeed = 20261216;
// the pruned and unpruned models compute the same contacts with the same arithmetic
constexpr double kContactTol = 0;

ConvertOptions Pruned(uint64_t seed) {
  ConvertOptions o;
  o.prune.enabled = true;
  o.prune.samples = kPruneSamples;
  o.prune.seed = seed;
  return o;
}

// one contact as a comparable vector: geoms, distance, position, frame, condim, friction,
// solref, solimp (what the constraint solver reads)
using ContactKey = std::vector<double>;

// (model, data with qpos) => the contacts now, with their body pairs (a < b)
std::vector<std::pair<std::pair<int, int>, ContactKey>> Contacts(const mjModel* m, mjData* d) {
  mj_kinematics(m, d);
  mj_collision(m, d);
  std::vector<std::pair<std::pair<int, int>, ContactKey>> out;
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& k = d->contact[c];
    int a = m->geom_bodyid[k.geom1], b = m->geom_bodyid[k.geom2];
    if (a > b) std::swap(a, b);
    ContactKey key{static_cast<double>(k.geom1), static_cast<double>(k.geom2), k.dist,
                   static_cast<double>(k.dim)};
    key.insert(key.end(), k.pos, k.pos + 3);
    key.insert(key.end(), k.frame, k.frame + 9);
    key.insert(key.end(), k.friction, k.friction + 5);
    key.insert(key.end(), k.solref, k.solref + mjNREF);
    key.insert(key.end(), k.solimp, k.solimp + mjNIMP);
    out.push_back({{a, b}, key});
  }
  return out;
}

TEST(PruneCollisions, SameSeedSameExcludesEachWithItsReason) {
  const ConvertResult a = ConvertUrdfFile(kPaperUrdf, Pruned(7));
  const ConvertResult b = ConvertUrdfFile(kPaperUrdf, Pruned(7));
  EXPECT_EQ(a.mjcf, b.mjcf);
  // every exclude follows a comment naming its bodies and how it was decided
  size_t at = 0, excludes = 0;
  while ((at = a.mjcf.find("<exclude ", at)) != std::string::npos) {
    const size_t comment = a.mjcf.rfind("<!--", at);
    ASSERT_NE(comment, std::string::npos);
    const std::string text = a.mjcf.substr(comment, at - comment);
    EXPECT_TRUE(text.find("adjacent") != std::string::npos ||
                text.find("never in contact") != std::string::npos ||
                text.find("always in contact") != std::string::npos)
        << text;
    ++excludes;
    ++at;
  }
  EXPECT_GT(excludes, 0u);
  EXPECT_NE(a.mjcf.find("urdf2mjcf prune-collisions: 3000 samples, seed 7"), std::string::npos);
  // well-formed XML: no "--" inside a comment (tinyxml2 and MuJoCo accept it, expat does not)
  for (size_t open = a.mjcf.find("<!--"); open != std::string::npos;
       open = a.mjcf.find("<!--", open + 4)) {
    const size_t close = a.mjcf.find("-->", open + 4);
    ASSERT_NE(close, std::string::npos);
    EXPECT_EQ(a.mjcf.substr(open + 4, close - open - 4).find("--"), std::string::npos)
        << a.mjcf.substr(open, close + 3 - open);
  }
  testing::LoadAndRun(a.mjcf);
}

// with and without explicit <pair>s (--contact-pairs)
class FreshSamples : public ::testing::TestWithParam<bool> {};

TEST_P(FreshSamples, NeverTouchExcludedPairsAndKeepTheOthersContacts) {
  // the verdicts, from the IR pass itself
  ParsedUrdf urdf = ReadUrdfFile(kPaperUrdf);
  MjcfModel ir = BuildMjcfModel(urdf, ConvertOptions());
  ConvertOptions pruned_options = Pruned(1);
  pruned_options.prune.explicit_pairs = GetParam();
  const PruneReport report = PruneCollisions(&ir, pruned_options.prune, "", kPaperUrdf);
  ASSERT_FALSE(report.pairs.empty());
  int adjacent = 0, never = 0;
  for (const PairVerdict& v : report.pairs) {
    adjacent += v.decision == PairDecision::kAdjacent;
    never += v.decision == PairDecision::kNever;
  }
  // the paper arm is a chain of 6 bodies with collision geoms: 5 parent/child pairs (base_link
  // and link_01 among them, which MuJoCo itself would test: base_link is welded to the world)
  EXPECT_EQ(adjacent, 5);
  EXPECT_GT(never, 0);

  ModelPtr full = LoadModelString(ConvertUrdfFile(kPaperUrdf, ConvertOptions()).mjcf);
  ModelPtr pruned = LoadModelString(ConvertUrdfFile(kPaperUrdf, pruned_options).mjcf);
  ASSERT_EQ(full->nq, pruned->nq);
  DataPtr df = MakeData(full.get()), dp = MakeData(pruned.get());
  std::set<std::pair<int, int>> excluded, never_pairs;
  for (const PairVerdict& v : report.pairs) {
    const int a = mj_name2id(full.get(), mjOBJ_BODY, v.body1.c_str());
    const int b = mj_name2id(full.get(), mjOBJ_BODY, v.body2.c_str());
    ASSERT_GE(a, 0);
    ASSERT_GE(b, 0);
    const std::pair<int, int> key{std::min(a, b), std::max(a, b)};
    if (v.decision != PairDecision::kKept) excluded.insert(key);
    if (v.decision == PairDecision::kNever) never_pairs.insert(key);
  }

  std::mt19937_64 rng(kFreshSeed);
  int kept_contacts = 0;
  for (int s = 0; s < kFreshSamples; ++s) {
    SampleConfiguration(full.get(), &rng, df->qpos);
    std::copy(df->qpos, df->qpos + full->nq, dp->qpos);
    std::vector<ContactKey> expected, got;
    for (const auto& [pair, c] : Contacts(full.get(), df.get())) {
      EXPECT_EQ(never_pairs.count(pair), 0u)
          << "sample " << s << ": bodies " << pair.first << " and " << pair.second
          << " were pruned as never in contact, and touch";
      if (excluded.count(pair) == 0) expected.push_back(c);
    }
    for (const auto& [pair, c] : Contacts(pruned.get(), dp.get())) got.push_back(c);
    std::sort(expected.begin(), expected.end());
    std::sort(got.begin(), got.end());
    ASSERT_EQ(expected.size(), got.size()) << "sample " << s;
    for (size_t i = 0; i < got.size(); ++i) {
      ASSERT_EQ(got[i].size(), expected[i].size());
      for (size_t f = 0; f < got[i].size(); ++f) {
        EXPECT_NEAR(got[i][f], expected[i][f], kContactTol) << "sample " << s << ", field " << f;
      }
    }
    kept_contacts += static_cast<int>(got.size());
  }
  // the check has teeth only if kept pairs do touch somewhere in the samples
  bool any_kept = false;
  for (const PairVerdict& v : report.pairs) any_kept |= v.decision == PairDecision::kKept;
  if (any_kept) {
    EXPECT_GT(kept_contacts, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(PruneCollisions, FreshSamples, ::testing::Bool());

TEST(PruneCollisions, SamplesStayWithinTheJointLimits) {
  ModelPtr m = LoadModelString(ConvertUrdfFile(kPaperUrdf, ConvertOptions()).mjcf);
  DataPtr d = MakeData(m.get());
  std::mt19937_64 rng(3);
  for (int s = 0; s < 1000; ++s) {
    SampleConfiguration(m.get(), &rng, d->qpos);
    for (int j = 0; j < m->njnt; ++j) {
      const double q = d->qpos[m->jnt_qposadr[j]];
      if (m->jnt_limited[j]) {
        EXPECT_GE(q, m->jnt_range[2 * j]);
        EXPECT_LE(q, m->jnt_range[2 * j + 1]);
      } else {
        EXPECT_GE(q, -mjPI);
        EXPECT_LE(q, mjPI);
      }
    }
  }
}

TEST(CollisionShapes, CapsuleReplacesCollisionCylindersOnly) {
  ConvertOptions capsule;
  capsule.collision_shapes = CollisionShapes::kCapsule;
  ModelPtr cyl = testing::LoadAndRun(ConvertUrdfFile(kPaperUrdf, ConvertOptions()).mjcf);
  ModelPtr cap = testing::LoadAndRun(ConvertUrdfFile(kPaperUrdf, capsule).mjcf);
  ASSERT_EQ(cyl->ngeom, cap->ngeom);
  int capsules = 0;
  for (int g = 0; g < cyl->ngeom; ++g) {
    const bool collision = cyl->geom_contype[g] != 0 || cyl->geom_conaffinity[g] != 0;
    if (collision && cyl->geom_type[g] == mjGEOM_CYLINDER) {
      EXPECT_EQ(cap->geom_type[g], mjGEOM_CAPSULE);
      ++capsules;
    } else {
      EXPECT_EQ(cap->geom_type[g], cyl->geom_type[g]);
    }
    // same radius and half-length
    EXPECT_EQ(cap->geom_size[3 * g], cyl->geom_size[3 * g]);
    EXPECT_EQ(cap->geom_size[3 * g + 1], cyl->geom_size[3 * g + 1]);
  }
  EXPECT_EQ(capsules, 5);
  // mass properties are the URDF's, not the shapes'
  for (int b = 0; b < cyl->nbody; ++b) {
    EXPECT_EQ(cap->body_mass[b], cyl->body_mass[b]);
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(cap->body_inertia[3 * b + i], cyl->body_inertia[3 * b + i]);
  }
}

}  // namespace
}  // namespace armenv::convert
