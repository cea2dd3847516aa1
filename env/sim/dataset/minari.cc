// Minari's layout (env/sim/dataset/layout.h): a dataset directory, data/main_data.hdf5 with
// /episode_N (observations, the flags as HDF5 booleans, infos an observation each) and
// data/metadata.json (dataset id, totals, spaces, env spec), the same metadata as root attributes.
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "env/sim/dataset/layout.h"

namespace armenv::sim::internal {

namespace {

namespace fs = std::filesystem;

// the Minari format version this writer follows (its documentation's dataset standards)
constexpr char kMinariVersion[] = "0.5.3";

// JSON number, with Python json's spelling of infinities (json.loads reads them)
std::string JsonNumber(double v) {
  if (std::isinf(v)) return v > 0 ? "Infinity" : "-Infinity";
  if (std::isnan(v)) return "NaN";
  return FormatDouble(v);
}

std::string JsonArray(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + JsonNumber(v[i]);
  return s + "]";
}

// a Gymnasium Box as Minari serialises spaces (type, dtype, shape, low, high)
std::string BoxJson(const std::vector<int>& shape, const std::vector<double>& low,
                    const std::vector<double>& high, const char* dtype) {
  std::string s = "{\"type\": \"Box\", \"dtype\": \"" + std::string(dtype) + "\", \"shape\": [";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "], \"low\": " + JsonArray(low) + ", \"high\": " + JsonArray(high) + "}";
}

// (path, text, the path errors name) => the file written
void WriteTextFile(const std::string& path, const std::string& text, const std::string& shown) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();  // a full disk shows at the close
  if (f.fail()) throw std::runtime_error("cannot write " + shown + ": " + std::strerror(errno));
}

std::string ReadTextFile(const std::string& path) {
  std::string bytes;
  const std::string error = ReadInputFile(path, &bytes);
  if (!error.empty()) throw std::invalid_argument(error);
  return bytes;
}

}  // namespace

std::string DefaultDatasetId(const ArmModel& arm, const std::string& policy) {
  // the policy's kind: "random", "python", "actions", ...
  std::string p;
  for (char c : policy.substr(0, policy.find(':'))) {
    p += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  }
  return std::string("armenv/") + arm.config().task.name + "/" + p + "-v0";
}

MinariSpaces MakeMinariSpaces(const ArmModel& arm, const DatasetInfo& info,
                              const nlohmann::json& kwargs) {
  MinariSpaces out;
  const ObservationSpec& os = arm.observation_spec();
  std::vector<double> low, high;
  for (const auto& f : os.fields) {
    low.insert(low.end(), f.low.begin(), f.low.end());
    high.insert(high.end(), f.high.begin(), f.high.end());
  }
  const std::string state_box = BoxJson({os.size}, low, high, "float64");
  if (info.image_width > 0) {
    const size_t n = static_cast<size_t>(info.image_width) * info.image_height * 3;
    out.observation_space =
        "{\"type\": \"Dict\", \"subspaces\": {\"image\": " +
        BoxJson({info.image_height, info.image_width, 3}, std::vector<double>(n, 0),
                std::vector<double>(n, 255), "uint8") +
        ", \"state\": " + state_box + "}}";
  } else {
    out.observation_space = state_box;
  }
  const ActionSpec& as = arm.action_spec(info.action_mode);
  out.action_space = BoxJson({as.size}, as.low, as.high, "float64");
  nlohmann::json spec = {{"id", info.dataset_id.substr(0, info.dataset_id.rfind('/'))},
                         {"entry_point", "armenv_client.env:ArmEnv"},
                         {"reward_threshold", nullptr},
                         {"nondeterministic", false},
                         {"max_episode_steps", arm.config().max_episode_steps},
                         {"order_enforce", true},
                         {"disable_env_checker", true},
                         {"kwargs", kwargs},
                         {"additional_wrappers", nlohmann::json::array()},
                         {"vector_entry_point", nullptr}};
  out.env_spec = spec.dump();
  return out;
}

nlohmann::json MinariMetadata(const DatasetInfo& info, const MinariSpaces& spaces) {
  return {{"dataset_id", info.dataset_id},
          {"minari_version", kMinariVersion},
          {"data_format", "hdf5"},
          {"observation_space", spaces.observation_space},
          {"action_space", spaces.action_space},
          {"env_spec", spaces.env_spec},
          {"algorithm_name", info.policy},
          {"author", "armenv rollout"},
          {"code_permalink", "armenv rollout"},
          {"requirements", nlohmann::json::array()}};
}

nlohmann::json ReadMinariMetadata(const std::string& dir) {
  nlohmann::json metadata = nlohmann::json::parse(
      ReadTextFile((fs::path(dir) / "data" / "metadata.json").string()), nullptr, false);
  if (metadata.is_discarded()) {
    throw std::invalid_argument("merge: " + dir + "/data/metadata.json is not JSON");
  }
  return metadata;
}

void WriteMinariEpisode(const EpisodeContext& ctx, hid_t g, const EpisodeData& e) {
  const int obs_size = ctx.obs_size, nu = ctx.nu;
  const hsize_t t = static_cast<hsize_t>(e.steps());
  const hid_t f64 = H5T_IEEE_F64LE;
  const bool images = ctx.info.image_width > 0 && !e.images.empty();
  const hid_t b = ctx.bool_type;
  if (images) {
    H5Handle o(H5Gcreate2(g, "observations", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
               "create group observations");
    WriteImages(ctx, o.get(), "image", e, 0, t + 1);
    Dataset(o.get(), "state", H5T_NATIVE_DOUBLE, f64, e.observations.data(),
            {t + 1, static_cast<hsize_t>(obs_size)});
  } else {
    Dataset(g, "observations", H5T_NATIVE_DOUBLE, f64, e.observations.data(),
            {t + 1, static_cast<hsize_t>(obs_size)});
  }
  Dataset(g, "actions", H5T_NATIVE_DOUBLE, f64, e.actions.data(), {t, static_cast<hsize_t>(nu)});
  Dataset(g, "rewards", H5T_NATIVE_DOUBLE, f64, e.rewards.data(), {t});
  Dataset(g, "terminations", b, b, e.terminated.data(), {t});
  Dataset(g, "truncations", b, b, e.truncated.data(), {t});
  // infos: one per observation (the reset's first), as Minari stacks them
  H5Handle infos(H5Gcreate2(g, "infos", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                 "create group infos");
  for (auto [name, flags] :
       {std::pair{"success", &e.success}, std::pair{"diverged", &e.diverged}}) {
    std::vector<uint8_t> v(t + 1, 0);
    std::copy(flags->begin(), flags->end(), v.begin() + 1);
    Dataset(infos.get(), name, b, b, v.data(), {t + 1});
  }
  ScalarAttribute<int64_t>(g, "id", H5T_NATIVE_INT64, e.index);
  ScalarAttribute<int64_t>(g, "total_steps", H5T_NATIVE_INT64, static_cast<int64_t>(t));
}

std::string MinariEpisodeShape(hid_t g, const std::string& group, int index, const RunShape& shape,
                               int64_t* steps, ExpectedDatasets* expect) {
  // the step count: total_steps
  const int64_t t = ReadIntAttribute(g, "total_steps", -1);
  if (t < 0) return group + " has no total_steps attribute";
  if (t < 1) return group + " has no steps";
  if (ReadIntAttribute(g, "id", -1) != index) {
    return group + " has an id attribute other than " + std::to_string(index);
  }
  const int64_t w = shape.image_width, h = shape.image_height, obs = shape.obs_size;
  if (w > 0) {
    *expect = {{"observations/image", {t + 1, h, w, 3}}, {"observations/state", {t + 1, obs}}};
  } else {
    *expect = {{"observations", {t + 1, obs}}};
  }
  for (auto& e : ExpectedDatasets{{"actions", {t, kNuDim}},
                                  {"rewards", {t}},
                                  {"terminations", {t}},
                                  {"truncations", {t}},
                                  {"infos/success", {t + 1}},
                                  {"infos/diverged", {t + 1}}}) {
    expect->push_back(e);
  }
  *steps = t;
  return "";
}

void WriteMinariTotals(hid_t file, size_t episodes, int64_t total_steps, const std::string& out,
                       const std::string& json_path, nlohmann::json metadata) {
  metadata["total_episodes"] = episodes;
  metadata["total_steps"] = total_steps;
  for (auto it = metadata.begin(); it != metadata.end(); ++it) {
    if (it.value().is_string()) {
      StringAttribute(file, it.key().c_str(), it.value().get<std::string>());
    } else if (it.value().is_number_integer()) {
      ScalarAttribute<int64_t>(file, it.key().c_str(), H5T_NATIVE_INT64, it.value().get<int64_t>());
    }
  }
  WriteTextFile(json_path, metadata.dump(2) + "\n",
                (fs::path(out) / "data" / "metadata.json").string());
}

}  // namespace armenv::sim::internal
