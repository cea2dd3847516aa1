// robomimic's layout (env/sim/dataset/layout.h): /data/demo_N with obs/ and next_obs/ a field
// each, MuJoCo states, dones; /data's env_args and total; /mask/{train,valid}.
#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>

#include "env/sim/dataset/layout.h"

namespace armenv::sim::internal {

namespace {

// robomimic's EnvType for gym-style environments
constexpr int kRobomimicGymType = 2;
// robomimic validation split: every tenth demo (index % 10 == 9)
constexpr int kValidEvery = 10;

// (rows of `cols` values, first row, count) => those rows
std::vector<double> Rows(const std::vector<double>& v, int cols, int first, int count) {
  return std::vector<double>(v.begin() + static_cast<size_t>(first) * cols,
                             v.begin() + static_cast<size_t>(first + count) * cols);
}

// the gripper's joints as robomimic's robot0_gripper_qpos / _qvel order them: the driven
// finger, then every joint that follows it by a joint equality (the mimic fingers)
struct GripperJoints {
  std::vector<int> qpos_adr, dof_adr;  // into qpos (nq) and qvel (nv)
};

// (arm) => its gripper's joints; empty for an arm without a gripper
GripperJoints FindGripperJoints(const ArmModel& arm) {
  GripperJoints out;
  if (arm.physics().gripper < 0) return out;
  const mjModel* m = arm.mj();
  const ActuatedJoint& driven = arm.joints()[arm.physics().gripper];
  out.qpos_adr.push_back(driven.qpos_adr);
  out.dof_adr.push_back(driven.dof_adr);
  for (int e = 0; e < m->neq; ++e) {
    if (m->eq_type[e] != mjEQ_JOINT || m->eq_obj2id[e] != driven.joint_id) continue;
    out.qpos_adr.push_back(m->jnt_qposadr[m->eq_obj1id[e]]);
    out.dof_adr.push_back(m->jnt_dofadr[m->eq_obj1id[e]]);
  }
  return out;
}

// robomimic's filter keys: demo names as fixed-length byte strings (h5py reads numpy bytes)
void WriteMask(hid_t file, const std::vector<int>& indices) {
  if (H5Lexists(file, "mask", H5P_DEFAULT) > 0) Check(H5Ldelete(file, "mask", H5P_DEFAULT), "mask");
  H5Handle mask(H5Gcreate2(file, "mask", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                "create group mask");
  std::vector<std::string> train, valid;
  for (int j : indices) {
    (j % kValidEvery == kValidEvery - 1 ? valid : train).push_back("demo_" + std::to_string(j));
  }
  for (auto [name, list] : {std::pair{"train", &train}, std::pair{"valid", &valid}}) {
    size_t width = 1;
    for (const auto& s : *list) width = std::max(width, s.size());
    std::string bytes(width * list->size(), '\0');
    for (size_t i = 0; i < list->size(); ++i) (*list)[i].copy(bytes.data() + i * width, width);
    H5Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "make a string type");
    Check(H5Tset_size(type.get(), width), "size a string type");
    Check(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), "pad a string type");
    Dataset(mask.get(), name, type.get(), type.get(), bytes.data(), {list->size()});
  }
}

}  // namespace

void WriteRobomimicEpisode(const EpisodeContext& ctx, hid_t g, const EpisodeData& e) {
  const ArmModel& arm = ctx.arm;
  const int obs_size = ctx.obs_size, nu = ctx.nu;
  const hsize_t t = static_cast<hsize_t>(e.steps());
  const hid_t f64 = H5T_IEEE_F64LE, u8 = H5T_STD_U8LE;
  const bool images = ctx.info.image_width > 0 && !e.images.empty();
  // obs/<field> rows 0..T-1, next_obs/<field> rows 1..T
  const GripperJoints gripper = FindGripperJoints(arm);
  const int state_cols = 1 + arm.nq() + arm.mj()->nv;
  for (const char* which : {"obs", "next_obs"}) {
    const int first = std::string(which) == "obs" ? 0 : 1;
    H5Handle o(H5Gcreate2(g, which, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
               std::string("create group ") + which);
    for (const auto& field : arm.observation_spec().fields) {
      std::vector<double> v(t * field.size);
      for (hsize_t r = 0; r < t; ++r) {
        const double* row = e.observations.data() + (r + first) * obs_size + field.offset;
        std::copy(row, row + field.size, v.begin() + r * field.size);
      }
      Dataset(o.get(), field.name.c_str(), H5T_NATIVE_DOUBLE, f64, v.data(),
              {t, static_cast<hsize_t>(field.size)});
    }
    // the gripper as robomimic names it: its joints' positions (m) and velocities (m/s),
    // read from the state rows (time, qpos, qvel); none without a gripper
    for (const auto& [name, adr, base] :
         {std::tuple{"robot0_gripper_qpos", &gripper.qpos_adr, 1},
          std::tuple{"robot0_gripper_qvel", &gripper.dof_adr, 1 + arm.nq()}}) {
      if (adr->empty()) continue;
      const size_t k = adr->size();
      std::vector<double> v(t * k);
      for (hsize_t r = 0; r < t; ++r) {
        const double* row = e.states.data() + (r + first) * state_cols + base;
        for (size_t c = 0; c < k; ++c) v[r * k + c] = row[(*adr)[c]];
      }
      Dataset(o.get(), name, H5T_NATIVE_DOUBLE, f64, v.data(), {t, static_cast<hsize_t>(k)});
    }
    if (images) WriteImages(ctx, o.get(), "agentview_image", e, first, t);
  }
  const int state_size = 1 + arm.nq() + arm.mj()->nv;
  const std::vector<double> states = Rows(e.states, state_size, 0, static_cast<int>(t));
  Dataset(g, "states", H5T_NATIVE_DOUBLE, f64, states.data(),
          {t, static_cast<hsize_t>(state_size)});
  Dataset(g, "actions", H5T_NATIVE_DOUBLE, f64, e.actions.data(), {t, static_cast<hsize_t>(nu)});
  Dataset(g, "rewards", H5T_NATIVE_DOUBLE, f64, e.rewards.data(), {t});
  std::vector<uint8_t> dones(t, 0);
  for (hsize_t r = 0; r < t; ++r) dones[r] = e.terminated[r] || e.truncated[r];
  Dataset(g, "dones", H5T_NATIVE_UINT8, u8, dones.data(), {t});
  ScalarAttribute<int64_t>(g, "num_samples", H5T_NATIVE_INT64, static_cast<int64_t>(t));
  ScalarAttribute<int64_t>(g, "env", H5T_NATIVE_INT64, e.env);
}

std::string RobomimicEpisodeShape(hid_t g, const std::string& group, int, const RunShape& shape,
                                  int64_t* steps, ExpectedDatasets* expect) {
  // the step count: num_samples
  const int64_t t = ReadIntAttribute(g, "num_samples", -1);
  if (t < 0) return group + " has no num_samples attribute";
  if (t < 1) return group + " has no steps";
  const int64_t w = shape.image_width, h = shape.image_height;
  expect->clear();
  for (const char* which : {"obs", "next_obs"}) {
    for (const auto& [name, size] : shape.fields) {
      expect->push_back({std::string(which) + "/" + name, {t, size}});
    }
    if (w > 0) expect->push_back({std::string(which) + "/agentview_image", {t, h, w, 3}});
  }
  expect->push_back({"states", {t, kAnyDim}});
  expect->push_back({"actions", {t, kNuDim}});
  expect->push_back({"rewards", {t}});
  expect->push_back({"dones", {t}});
  *steps = t;
  return "";
}

void BeginRobomimic(hid_t root, const std::string& path, const std::string& task,
                    const nlohmann::json& kwargs) {
  H5Handle data(H5Gcreate2(root, "data", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                "create group data in " + path);
  nlohmann::json env_args = {
      {"env_name", "armenv-" + task}, {"type", kRobomimicGymType}, {"env_kwargs", kwargs}};
  StringAttribute(data.get(), "env_args", env_args.dump());
  ScalarAttribute<int64_t>(data.get(), "total", H5T_NATIVE_INT64, 0);
}

void CopyRobomimicData(hid_t from, hid_t to, const std::string& path) {
  H5Handle data(H5Gcreate2(to, "data", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                "create group data in " + path);
  StringAttribute(data.get(), "env_args", [&] {
    H5Handle d(H5Gopen2(from, "data", H5P_DEFAULT), H5Gclose, "open group data");
    return ReadStringAttribute(d.get(), "env_args");
  }());
}

void WriteRobomimicTotals(hid_t file, const std::vector<int>& episodes, int64_t total_steps) {
  H5Handle data(H5Gopen2(file, "data", H5P_DEFAULT), H5Gclose, "open group data");
  ScalarAttribute<int64_t>(data.get(), "total", H5T_NATIVE_INT64, total_steps);
  WriteMask(file, episodes);
}

}  // namespace armenv::sim::internal
