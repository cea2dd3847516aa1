// armenv's own layout (env/sim/dataset/layout.h): one group an episode, the observations with
// the reset's first, the flags as uint8, the camera frames beside them.
#include <string>

#include "env/sim/dataset/layout.h"

namespace armenv::sim::internal {

void WriteArmenvEpisode(const EpisodeContext& ctx, hid_t g, const EpisodeData& e) {
  const hsize_t t = static_cast<hsize_t>(e.steps());
  const hid_t f64 = H5T_IEEE_F64LE, u8 = H5T_STD_U8LE;
  const bool images = ctx.info.image_width > 0 && !e.images.empty();
  Dataset(g, "observations", H5T_NATIVE_DOUBLE, f64, e.observations.data(),
          {t + 1, static_cast<hsize_t>(ctx.obs_size)});
  Dataset(g, "actions", H5T_NATIVE_DOUBLE, f64, e.actions.data(),
          {t, static_cast<hsize_t>(ctx.nu)});
  Dataset(g, "rewards", H5T_NATIVE_DOUBLE, f64, e.rewards.data(), {t});
  Dataset(g, "terminated", H5T_NATIVE_UINT8, u8, e.terminated.data(), {t});
  Dataset(g, "truncated", H5T_NATIVE_UINT8, u8, e.truncated.data(), {t});
  Dataset(g, "diverged", H5T_NATIVE_UINT8, u8, e.diverged.data(), {t});
  if (images) WriteImages(ctx, g, "images", e, 0, t + 1);
  ScalarAttribute<int64_t>(g, "env", H5T_NATIVE_INT64, e.env);
  StringAttribute(g, "model_hash", ctx.arm.model_hash());
  StringAttribute(g, "config", ctx.config_yaml);
}

std::string ArmenvEpisodeShape(hid_t g, const std::string& group, int, const RunShape& shape,
                               int64_t* steps, ExpectedDatasets* expect) {
  // the step count: the rewards'
  std::vector<hsize_t> dims;
  if (!DatasetDims(g, "rewards", &dims)) return group + "/rewards is missing";
  const int64_t t = dims.size() == 1 ? static_cast<int64_t>(dims[0]) : -1;
  if (t < 1) return group + " has no steps";
  const int64_t w = shape.image_width, h = shape.image_height, obs = shape.obs_size;
  *expect = {{"observations", {t + 1, obs}},
             {"actions", {t, kNuDim}},
             {"rewards", {t}},
             {"terminated", {t}},
             {"truncated", {t}},
             {"diverged", {t}}};
  if (w > 0) expect->push_back({"images", {t + 1, h, w, 3}});
  *steps = t;
  return "";
}

}  // namespace armenv::sim::internal
