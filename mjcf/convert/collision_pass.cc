#include "mjcf/convert/collision_pass.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <utility>

#include "base/mujoco/mujoco_handles.h"
#include "mjcf/convert/error.h"
#include "mjcf/convert/mjcf_writer.h"

namespace armenv::convert {

namespace {

namespace fs = std::filesystem;

// contacts preallocated per candidate geom pair while sampling (box-box makes up to 8), capped
constexpr int kSampleContactsPerGeomPair = 8;
constexpr int kSampleMinContacts = 1000;
constexpr int kSampleMaxContacts = 50000;

// (engine) => uniform in [0, 1) from the top 53 bits: the same numbers on every standard library
double Uniform01(std::mt19937_64* rng) { return static_cast<double>((*rng)() >> 11) * 0x1.0p-53; }

// (model, mesh folder) => the collision geometry alone, mesh files absolute, contact buffer
// large enough for every pair at once, ready to compile from a string
MjcfModel CollisionOnlyCopy(const MjcfModel& model, const std::string& mesh_directory) {
  MjcfModel copy = model;
  std::set<std::string> meshes;
  int geoms = 0;
  for (Body& b : copy.bodies) {
    b.geoms.erase(
        std::remove_if(b.geoms.begin(), b.geoms.end(), [](const Geom& g) { return g.visual; }),
        b.geoms.end());
    for (Geom& g : b.geoms) {
      g.material.clear();
      if (g.kind == GeomKind::kMesh) meshes.insert(g.mesh);
    }
    geoms += static_cast<int>(b.geoms.size());
  }
  copy.meshes.erase(std::remove_if(copy.meshes.begin(), copy.meshes.end(),
                                   [&](const MeshAsset& a) { return meshes.count(a.name) == 0; }),
                    copy.meshes.end());
  for (MeshAsset& a : copy.meshes) {
    if (fs::path(a.file).is_relative() && !mesh_directory.empty()) {
      a.file = (fs::path(mesh_directory) / a.file).lexically_normal().string();
    }
  }
  copy.materials.clear();
  const long long pairs = static_cast<long long>(geoms) * (geoms - 1) / 2;
  copy.options.nconmax = static_cast<int>(std::clamp<long long>(
      kSampleContactsPerGeomPair * pairs, kSampleMinContacts, kSampleMaxContacts));
  return copy;
}

// (model, body a, body b) => whether some geom of a and some geom of b may collide under
// MuJoCo's contype/conaffinity rule
bool CanCollide(const mjModel* m, int a, int b) {
  for (int g1 = m->body_geomadr[a]; g1 >= 0 && g1 < m->body_geomadr[a] + m->body_geomnum[a]; ++g1) {
    for (int g2 = m->body_geomadr[b]; g2 >= 0 && g2 < m->body_geomadr[b] + m->body_geomnum[b];
         ++g2) {
      if ((m->geom_contype[g1] & m->geom_conaffinity[g2]) ||
          (m->geom_contype[g2] & m->geom_conaffinity[g1])) {
        return true;
      }
    }
  }
  return false;
}

// (model, body a, body b) => whether MuJoCo 2.2 never tests the pair by itself: bodies welded
// together, or a weld group and its parent's when neither is the world (mjDSBL_FILTERPARENT off)
bool FilteredByMujoco(const mjModel* m, int a, int b) {
  const int wa = m->body_weldid[a], wb = m->body_weldid[b];
  if (wa == wb) return true;
  if (m->opt.disableflags & mjDSBL_FILTERPARENT) return false;
  const int pa = m->body_weldid[m->body_parentid[wa]];
  const int pb = m->body_weldid[m->body_parentid[wb]];
  return wa != 0 && wb != 0 && (wa == pb || wb == pa);
}

// (model, body a, body b) => whether one is the other's parent (a URDF joint connects their
// links: MoveIt's "Adjacent"), whatever MuJoCo's filter makes of it
bool Adjacent(const mjModel* m, int a, int b) {
  return m->body_parentid[a] == b || m->body_parentid[b] == a;
}

std::string Name(const mjModel* m, int body) {
  const char* n = mj_id2name(m, mjOBJ_BODY, body);
  return n ? n : "world";
}

// (model, data with qpos set, pair -> index) => which candidate pairs touch now
void Touching(const mjModel* m, mjData* d, const std::map<std::pair<int, int>, int>& index,
              const std::string& source, std::vector<char>* touching) {
  std::fill(touching->begin(), touching->end(), 0);
  const int full_before = d->warning[mjWARN_CONTACTFULL].number;
  mj_kinematics(m, d);
  mj_collision(m, d);
  if (d->warning[mjWARN_CONTACTFULL].number != full_before) {
    throw ConvertError(source, 0, "",
                       "--prune-collisions: a sample filled MuJoCo's contact buffer (" +
                           std::to_string(m->nconmax) + " contacts)");
  }
  for (int c = 0; c < d->ncon; ++c) {
    int a = m->geom_bodyid[d->contact[c].geom1], b = m->geom_bodyid[d->contact[c].geom2];
    if (a > b) std::swap(a, b);
    auto it = index.find({a, b});
    if (it != index.end()) (*touching)[it->second] = 1;
  }
}

std::string Comment(const PairVerdict& v, const PruneReport& r) {
  const std::string pair = v.body1 + " and " + v.body2;
  const std::string seed = std::to_string(r.seed);
  const std::string of = std::to_string(r.samples) +
                         " configurations sampled within the joint limits (seed " + seed + ")";
  switch (v.decision) {
    case PairDecision::kAdjacent:
      return pair + (v.filtered ? ": adjacent (parent and child, or welded together); MuJoCo's "
                                  "parent filter skips them too"
                                : ": adjacent (parent and child); MuJoCo would test them, the "
                                  "parent being welded to the world");
    case PairDecision::kAlways:
      return pair + ": always in contact, at rest and in all " + of;
    case PairDecision::kNever:
      return pair + ": never in contact, in none of " + of + " nor at rest";
    case PairDecision::kKept:
      break;
  }
  return pair + ": kept, in contact in " + std::to_string(v.hits) + " of " + of +
         (v.at_rest ? " and at rest" : "");
}

}  // namespace

void UseCapsuleColliders(MjcfModel* model) {
  for (Body& b : model->bodies) {
    for (Geom& g : b.geoms) {
      if (!g.visual && g.kind == GeomKind::kCylinder) g.kind = GeomKind::kCapsule;
    }
  }
}

void SampleConfiguration(const mjModel* m, std::mt19937_64* rng, double* qpos) {
  std::copy(m->qpos0, m->qpos0 + m->nq, qpos);
  for (int j = 0; j < m->njnt; ++j) {
    const int type = m->jnt_type[j];
    if (type != mjJNT_HINGE && type != mjJNT_SLIDE) continue;
    double low = -mjPI, high = mjPI;
    if (m->jnt_limited[j]) {
      low = m->jnt_range[2 * j];
      high = m->jnt_range[2 * j + 1];
    } else if (type == mjJNT_SLIDE) {
      continue;
    }
    qpos[m->jnt_qposadr[j]] = low + (high - low) * Uniform01(rng);
  }
  // joint equalities: joint1 - joint1_0 = poly(joint2 - joint2_0), as MuJoCo's constraint holds
  for (int e = 0; e < m->neq; ++e) {
    if (m->eq_type[e] != mjEQ_JOINT || !m->eq_active[e]) continue;
    const int a1 = m->jnt_qposadr[m->eq_obj1id[e]];
    const mjtNum* c = m->eq_data + mjNEQDATA * e;
    double x = 0;
    if (m->eq_obj2id[e] >= 0) {
      const int a2 = m->jnt_qposadr[m->eq_obj2id[e]];
      x = qpos[a2] - m->qpos0[a2];
    }
    qpos[a1] = m->qpos0[a1] + c[0] + x * (c[1] + x * (c[2] + x * (c[3] + x * c[4])));
  }
}

PruneReport PruneCollisions(MjcfModel* model, const PruneOptions& options,
                            const std::string& mesh_directory, const std::string& source) {
  if (options.samples < 1 || options.samples > kMaxPruneSamples) {
    throw ConvertError(source, 0, "",
                       "--samples: expected 1.." + std::to_string(kMaxPruneSamples) + ", got " +
                           std::to_string(options.samples));
  }
  // compile the collision geometry alone
  ModelPtr compiled;
  try {
    compiled = LoadModelString(WriteMjcf(CollisionOnlyCopy(*model, mesh_directory)), "prune.xml");
  } catch (const MujocoError& e) {
    throw ConvertError(source, 0, "",
                       std::string("--prune-collisions: MuJoCo rejects the model: ") + e.what());
  }
  const mjModel* m = compiled.get();
  DataPtr data = MakeData(m);
  mjData* d = data.get();

  // the pairs: every body pair with geoms that may collide and no exclude yet
  std::set<std::pair<std::string, std::string>> excluded;
  for (const ContactExclude& x : model->excludes) {
    excluded.insert({x.body1, x.body2});
    excluded.insert({x.body2, x.body1});
  }
  PruneReport report;
  report.samples = options.samples;
  report.seed = options.seed;
  std::map<std::pair<int, int>, int> index;  // (body a < body b) -> index into report.pairs
  for (int a = 0; a < m->nbody; ++a) {
    for (int b = a + 1; b < m->nbody; ++b) {
      if (!CanCollide(m, a, b) || excluded.count({Name(m, a), Name(m, b)})) continue;
      PairVerdict v;
      v.body1 = Name(m, a);
      v.body2 = Name(m, b);
      v.filtered = FilteredByMujoco(m, a, b);
      if (v.filtered || Adjacent(m, a, b)) {
        v.decision = PairDecision::kAdjacent;
      } else {
        index[{a, b}] = static_cast<int>(report.pairs.size());
      }
      report.pairs.push_back(v);
    }
  }

  // the rest pose, then the samples
  std::vector<char> touching(report.pairs.size());
  std::copy(m->qpos0, m->qpos0 + m->nq, d->qpos);
  Touching(m, d, index, source, &touching);
  for (size_t i = 0; i < touching.size(); ++i) report.pairs[i].at_rest = touching[i] != 0;
  std::mt19937_64 rng(options.seed);
  for (int s = 0; s < options.samples; ++s) {
    SampleConfiguration(m, &rng, d->qpos);
    Touching(m, d, index, source, &touching);
    for (size_t i = 0; i < touching.size(); ++i) report.pairs[i].hits += touching[i];
  }

  // decide, and write the excludes with their reasons and the kept pairs as notes
  for (PairVerdict& v : report.pairs) {
    if (v.decision == PairDecision::kAdjacent) continue;
    if (v.hits == 0 && !v.at_rest) {
      v.decision = PairDecision::kNever;
    } else if (v.hits == options.samples && v.at_rest) {
      v.decision = PairDecision::kAlways;
    } else {
      v.decision = PairDecision::kKept;
    }
  }
  model->contact_notes.push_back("urdf2mjcf prune-collisions: " + std::to_string(options.samples) +
                                 " samples, seed " + std::to_string(options.seed));
  for (const PairVerdict& v : report.pairs) {
    if (v.decision != PairDecision::kKept) {
      model->excludes.push_back({v.body1, v.body2, Comment(v, report)});
    } else if (!options.explicit_pairs) {
      model->contact_notes.push_back(Comment(v, report));
    } else {
      // every geom pair of the two bodies that MuJoCo's contype/conaffinity rule lets collide
      const int a = mj_name2id(m, mjOBJ_BODY, v.body1.c_str());
      const int b = mj_name2id(m, mjOBJ_BODY, v.body2.c_str());
      std::string comment = Comment(v, report);
      for (int g1 = m->body_geomadr[a]; g1 >= 0 && g1 < m->body_geomadr[a] + m->body_geomnum[a];
           ++g1) {
        for (int g2 = m->body_geomadr[b]; g2 >= 0 && g2 < m->body_geomadr[b] + m->body_geomnum[b];
             ++g2) {
          if (!(m->geom_contype[g1] & m->geom_conaffinity[g2]) &&
              !(m->geom_contype[g2] & m->geom_conaffinity[g1])) {
            continue;
          }
          const char* n1 = mj_id2name(m, mjOBJ_GEOM, g1);
          const char* n2 = mj_id2name(m, mjOBJ_GEOM, g2);
          if (!n1 || !n2) {
            throw ConvertError(source, 0, "",
                               "--contact-pairs: a collision geom of " + v.body1 + " or " +
                                   v.body2 + " has no name");
          }
          model->pairs.push_back({n1, n2, comment});
          comment.clear();
        }
      }
    }
  }
  if (options.explicit_pairs) {
    model->options.collision = "predefined";
    model->contact_notes.push_back(
        "collision=\"predefined\": MuJoCo tests only the pairs below (urdf2mjcf "
        "contact-pairs)");
  }
  return report;
}

}  // namespace armenv::convert
