#include "env/sim/dataset.h"

#include <hdf5.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "env/sim/env_config.h"

namespace armenv::sim {

namespace {

namespace fs = std::filesystem;

// the Minari format version this writer follows (its documentation's dataset standards)
constexpr char kMinariVersion[] = "0.5.3";
// robomimic's EnvType for gym-style environments
constexpr int kRobomimicGymType = 2;
// robomimic validation split: every tenth demo (index % 10 == 9)
constexpr int kValidEvery = 10;

// one HDF5 handle, closed with the right function
class H5Handle {
 public:
  H5Handle(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
    if (id < 0) throw std::runtime_error("HDF5: cannot " + what);
  }
  ~H5Handle() {
    if (id_ >= 0) close_(id_);
  }
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  hid_t get() const { return id_; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void Check(herr_t rc, const std::string& what) {
  if (rc < 0) throw std::runtime_error("HDF5: cannot " + what);
}

void DeleteAttribute(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) > 0) Check(H5Adelete(obj, name), std::string("replace ") + name);
}

void StringAttribute(hid_t obj, const char* name, const std::string& value) {
  DeleteAttribute(obj, name);
  H5Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "make a string type");
  Check(H5Tset_size(type.get(), H5T_VARIABLE), "size a string type");
  Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "set UTF-8");
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "make a scalar space");
  H5Handle attr(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                std::string("create attribute ") + name);
  const char* text = value.c_str();
  Check(H5Awrite(attr.get(), type.get(), &text), std::string("write attribute ") + name);
}

template <typename T>
void ScalarAttribute(hid_t obj, const char* name, hid_t type, T value) {
  DeleteAttribute(obj, name);
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "make a scalar space");
  H5Handle attr(H5Acreate2(obj, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                std::string("create attribute ") + name);
  Check(H5Awrite(attr.get(), type, &value), std::string("write attribute ") + name);
}

std::string ReadStringAttribute(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) return "";
  H5Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose, std::string("open attribute ") + name);
  H5Handle type(H5Aget_type(attr.get()), H5Tclose, "read a type");
  if (H5Tget_class(type.get()) != H5T_STRING) return "";
  if (H5Tis_variable_str(type.get()) > 0) {
    H5Handle mem(H5Tcopy(H5T_C_S1), H5Tclose, "make a string type");
    Check(H5Tset_size(mem.get(), H5T_VARIABLE), "size a string type");
    Check(H5Tset_cset(mem.get(), H5Tget_cset(type.get())), "set a charset");
    char* text = nullptr;
    Check(H5Aread(attr.get(), mem.get(), &text), std::string("read attribute ") + name);
    std::string value = text ? text : "";
    H5free_memory(text);
    return value;
  }
  std::string value(H5Tget_size(type.get()), '\0');
  Check(H5Aread(attr.get(), type.get(), value.data()), std::string("read attribute ") + name);
  return value.substr(0, value.find('\0'));
}

int64_t ReadIntAttribute(hid_t obj, const char* name, int64_t fallback) {
  if (H5Aexists(obj, name) <= 0) return fallback;
  H5Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose, std::string("open attribute ") + name);
  int64_t v = fallback;
  Check(H5Aread(attr.get(), H5T_NATIVE_INT64, &v), std::string("read attribute ") + name);
  return v;
}

// (group, name, memory type, file type, data, dims, chunk (null = contiguous), gzip level
// (-1 = none)) => dataset written
void Dataset(hid_t group, const char* name, hid_t mem_type, hid_t file_type, const void* data,
             const std::vector<hsize_t>& dims, const hsize_t* chunk = nullptr,
             int gzip_level = -1) {
  H5Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                 "make a data space");
  H5Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "make dataset properties");
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  if (chunk && n > 0) {
    Check(H5Pset_chunk(dcpl.get(), static_cast<int>(dims.size()), chunk), "set chunks");
    if (gzip_level >= 0) {
      Check(H5Pset_shuffle(dcpl.get()), "set the shuffle filter");
      Check(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(gzip_level)), "set gzip");
    }
  }
  H5Handle set(
      H5Dcreate2(group, name, file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
      H5Dclose, std::string("create dataset ") + name);
  if (n > 0) {
    Check(H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
          std::string("write dataset ") + name);
  }
}

// HDF5's spelling of a boolean that h5py reads as numpy bool (an int8 enum FALSE = 0, TRUE = 1)
hid_t MakeBoolType() {
  hid_t t = H5Tenum_create(H5T_NATIVE_INT8);
  if (t < 0) throw std::runtime_error("HDF5: cannot make a bool type");
  int8_t v = 0;
  H5Tenum_insert(t, "FALSE", &v);
  v = 1;
  H5Tenum_insert(t, "TRUE", &v);
  return t;
}

// (rows of `cols` values, first row, count) => those rows
std::vector<double> Rows(const std::vector<double>& v, int cols, int first, int count) {
  return std::vector<double>(v.begin() + static_cast<size_t>(first) * cols,
                             v.begin() + static_cast<size_t>(first + count) * cols);
}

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

std::string ObservationFields(const ObservationSpec& spec) {
  std::string fields;
  for (const auto& f : spec.fields) {
    fields += (fields.empty() ? "" : ",") + f.name + ":" + std::to_string(f.offset) + ":" +
              std::to_string(f.size);
  }
  return fields;
}

std::string DefaultDatasetId(const ArmModel& arm, const std::string& policy) {
  // the policy's kind: "random", "python", "actions", ...
  std::string p;
  for (char c : policy.substr(0, policy.find(':'))) {
    p += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  }
  return std::string("armenv/") + TaskKindName(arm.config().task.kind) + "/" + p + "-v0";
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!(f << text)) throw std::runtime_error("cannot write " + path);
}

std::string ReadTextFile(const std::string& path) {
  std::string bytes;
  const std::string error = ReadInputFile(path, &bytes);
  if (!error.empty()) throw std::invalid_argument(error);
  return bytes;
}

// (format, index) => the path of episode `index`'s group
std::string EpisodeGroup(DatasetFormat format, int index) {
  char name[48];
  switch (format) {
    case DatasetFormat::kRobomimic:
      std::snprintf(name, sizeof(name), "/data/demo_%d", index);
      break;
    case DatasetFormat::kMinari:
      std::snprintf(name, sizeof(name), "/episode_%d", index);
      break;
    default:
      std::snprintf(name, sizeof(name), "/episode_%06d", index);
  }
  return name;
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

// (file, format) => indices of the episodes it holds, from the group names
std::vector<int> ListEpisodes(hid_t file, DatasetFormat format) {
  const char* where = format == DatasetFormat::kRobomimic ? "/data" : "/";
  const std::string prefix = format == DatasetFormat::kRobomimic ? "demo_" : "episode_";
  std::vector<int> out;
  if (H5Lexists(file, "data", H5P_DEFAULT) <= 0 && format == DatasetFormat::kRobomimic) return out;
  H5Handle g(H5Gopen2(file, where, H5P_DEFAULT), H5Gclose, std::string("open ") + where);
  H5G_info_t info;
  Check(H5Gget_info(g.get(), &info), "list a group");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[256];
    if (H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof(name),
                           H5P_DEFAULT) < 0) {
      continue;
    }
    const std::string s = name;
    if (s.rfind(prefix, 0) != 0) continue;
    out.push_back(std::stoi(s.substr(prefix.size())));
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

const char* DatasetFormatName(DatasetFormat format) {
  switch (format) {
    case DatasetFormat::kRobomimic:
      return "robomimic";
    case DatasetFormat::kMinari:
      return "minari";
    default:
      return "armenv";
  }
}

bool ParseDatasetFormat(const std::string& name, DatasetFormat* format) {
  for (DatasetFormat f :
       {DatasetFormat::kArmenv, DatasetFormat::kRobomimic, DatasetFormat::kMinari}) {
    if (name == DatasetFormatName(f)) {
      *format = f;
      return true;
    }
  }
  return false;
}

std::string DatasetHdf5Path(DatasetFormat format, const std::string& out) {
  if (format == DatasetFormat::kMinari) return (fs::path(out) / "data" / "main_data.hdf5").string();
  return out;
}

struct DatasetWriter::Impl {
  std::shared_ptr<const ArmModel> arm;
  DatasetInfo info;
  std::string path;  // the HDF5 file
  std::unique_ptr<H5Handle> file;
  std::unique_ptr<H5Handle> bool_type;
  std::vector<int> written;  // episode indices
  int64_t total_steps = 0;
  std::string config_yaml;
  std::string observation_space, action_space, env_spec;
  bool finished = false;
};

DatasetWriter::DatasetWriter(std::shared_ptr<const ArmModel> arm, const DatasetInfo& info)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.arm = std::move(arm);
  w.info = info;
  if (w.info.dataset_id.empty()) w.info.dataset_id = DefaultDatasetId(*w.arm, info.policy);
  w.path = DatasetHdf5Path(info.format, info.out);
  if (info.format == DatasetFormat::kMinari) {
    std::error_code ec;
    fs::create_directories(fs::path(w.path).parent_path(), ec);
    if (ec) throw std::runtime_error("cannot create " + fs::path(w.path).parent_path().string());
  }
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  w.file =
      std::make_unique<H5Handle>(H5Fcreate(w.path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                                 H5Fclose, "create " + w.path);
  w.bool_type = std::make_unique<H5Handle>(MakeBoolType(), H5Tclose, "make a bool type");
  w.config_yaml = WriteEnvConfigYaml(w.arm->config());

  // armenv's root attributes, in every format
  const hid_t root = w.file->get();
  StringAttribute(root, "format", DatasetFormatName(info.format));
  StringAttribute(root, "model_hash", w.arm->model_hash());
  StringAttribute(root, "config", w.config_yaml);
  ScalarAttribute<uint64_t>(root, "seed", H5T_NATIVE_UINT64, info.seed);
  StringAttribute(root, "policy", info.policy);
  StringAttribute(root, "action_mode", ActionModeName(info.action_mode));
  StringAttribute(root, "model", info.model_path);
  StringAttribute(root, "controllers", info.controllers_path);
  StringAttribute(root, "observation_fields", ObservationFields(w.arm->observation_spec()));
  ScalarAttribute<int64_t>(root, "episodes", H5T_NATIVE_INT64, info.episodes);
  ScalarAttribute<int64_t>(root, "shard_index", H5T_NATIVE_INT64, info.shard_index);
  ScalarAttribute<int64_t>(root, "shard_count", H5T_NATIVE_INT64, info.shard_count);
  ScalarAttribute<int64_t>(root, "image_width", H5T_NATIVE_INT64, info.image_width);
  ScalarAttribute<int64_t>(root, "image_height", H5T_NATIVE_INT64, info.image_height);

  // the spaces and the env spec, as Minari serialises them
  const ObservationSpec& os = w.arm->observation_spec();
  std::vector<double> low, high;
  for (const auto& f : os.fields) {
    low.insert(low.end(), f.low.begin(), f.low.end());
    high.insert(high.end(), f.high.begin(), f.high.end());
  }
  const std::string state_box = BoxJson({os.size}, low, high, "float64");
  if (info.image_width > 0) {
    const size_t n = static_cast<size_t>(info.image_width) * info.image_height * 3;
    w.observation_space = "{\"type\": \"Dict\", \"subspaces\": {\"image\": " +
                          BoxJson({info.image_height, info.image_width, 3},
                                  std::vector<double>(n, 0), std::vector<double>(n, 255), "uint8") +
                          ", \"state\": " + state_box + "}}";
  } else {
    w.observation_space = state_box;
  }
  const ActionSpec& as = w.arm->action_spec(info.action_mode);
  w.action_space = BoxJson({as.size}, as.low, as.high, "float64");
  nlohmann::json kwargs = {{"model", info.model_path},
                           {"controllers", info.controllers_path},
                           {"config", w.config_yaml},
                           {"action_mode", ActionModeName(info.action_mode)}};
  nlohmann::json spec = {{"id", w.info.dataset_id.substr(0, w.info.dataset_id.rfind('/'))},
                         {"entry_point", "armenv_client.env:ArmEnv"},
                         {"reward_threshold", nullptr},
                         {"nondeterministic", false},
                         {"max_episode_steps", w.arm->config().max_episode_steps},
                         {"order_enforce", true},
                         {"disable_env_checker", true},
                         {"kwargs", kwargs},
                         {"additional_wrappers", nlohmann::json::array()},
                         {"vector_entry_point", nullptr}};
  w.env_spec = spec.dump();

  if (info.format == DatasetFormat::kRobomimic) {
    H5Handle data(H5Gcreate2(root, "data", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                  "create group data in " + w.path);
    nlohmann::json env_args = {
        {"env_name", std::string("armenv-") + TaskKindName(w.arm->config().task.kind)},
        {"type", kRobomimicGymType},
        {"env_kwargs", kwargs}};
    StringAttribute(data.get(), "env_args", env_args.dump());
    ScalarAttribute<int64_t>(data.get(), "total", H5T_NATIVE_INT64, 0);
  }
}

DatasetWriter::~DatasetWriter() = default;

void DatasetWriter::Write(const EpisodeData& e) {
  Impl& w = *impl_;
  const ArmModel& arm = *w.arm;
  const int obs_size = arm.observation_spec().size, nu = arm.nu();
  const hsize_t t = static_cast<hsize_t>(e.steps());
  const hid_t f64 = H5T_IEEE_F64LE, u8 = H5T_STD_U8LE;
  const std::string group = EpisodeGroup(w.info.format, e.index);
  H5Handle g(H5Gcreate2(w.file->get(), group.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Gclose, "create group " + group + " in " + w.path);
  const hsize_t ih = w.info.image_height, iw = w.info.image_width;
  const hsize_t image_chunk[4] = {1, ih, iw, 3};
  const bool images = iw > 0 && !e.images.empty();
  auto write_images = [&](hid_t where, const char* name, size_t first, hsize_t count) {
    Dataset(where, name, H5T_NATIVE_UINT8, u8, e.images.data() + first * ih * iw * 3,
            {count, ih, iw, 3}, image_chunk, w.info.gzip_level);
  };

  switch (w.info.format) {
    case DatasetFormat::kArmenv: {
      Dataset(g.get(), "observations", H5T_NATIVE_DOUBLE, f64, e.observations.data(),
              {t + 1, static_cast<hsize_t>(obs_size)});
      Dataset(g.get(), "actions", H5T_NATIVE_DOUBLE, f64, e.actions.data(),
              {t, static_cast<hsize_t>(nu)});
      Dataset(g.get(), "rewards", H5T_NATIVE_DOUBLE, f64, e.rewards.data(), {t});
      Dataset(g.get(), "terminated", H5T_NATIVE_UINT8, u8, e.terminated.data(), {t});
      Dataset(g.get(), "truncated", H5T_NATIVE_UINT8, u8, e.truncated.data(), {t});
      Dataset(g.get(), "diverged", H5T_NATIVE_UINT8, u8, e.diverged.data(), {t});
      if (images) write_images(g.get(), "images", 0, t + 1);
      ScalarAttribute<int64_t>(g.get(), "env", H5T_NATIVE_INT64, e.env);
      StringAttribute(g.get(), "model_hash", arm.model_hash());
      StringAttribute(g.get(), "config", w.config_yaml);
      break;
    }
    case DatasetFormat::kRobomimic: {
      // obs/<field> rows 0..T-1, next_obs/<field> rows 1..T
      for (const char* which : {"obs", "next_obs"}) {
        const int first = std::string(which) == "obs" ? 0 : 1;
        H5Handle o(H5Gcreate2(g.get(), which, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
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
        if (images) write_images(o.get(), "agentview_image", first, t);
      }
      const int state_size = 1 + arm.nq() + arm.mj()->nv;
      const std::vector<double> states = Rows(e.states, state_size, 0, static_cast<int>(t));
      Dataset(g.get(), "states", H5T_NATIVE_DOUBLE, f64, states.data(),
              {t, static_cast<hsize_t>(state_size)});
      Dataset(g.get(), "actions", H5T_NATIVE_DOUBLE, f64, e.actions.data(),
              {t, static_cast<hsize_t>(nu)});
      Dataset(g.get(), "rewards", H5T_NATIVE_DOUBLE, f64, e.rewards.data(), {t});
      std::vector<uint8_t> dones(t, 0);
      for (hsize_t r = 0; r < t; ++r) dones[r] = e.terminated[r] || e.truncated[r];
      Dataset(g.get(), "dones", H5T_NATIVE_UINT8, u8, dones.data(), {t});
      ScalarAttribute<int64_t>(g.get(), "num_samples", H5T_NATIVE_INT64, static_cast<int64_t>(t));
      ScalarAttribute<int64_t>(g.get(), "env", H5T_NATIVE_INT64, e.env);
      break;
    }
    case DatasetFormat::kMinari: {
      const hid_t b = w.bool_type->get();
      if (images) {
        H5Handle o(H5Gcreate2(g.get(), "observations", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                   H5Gclose, "create group observations");
        write_images(o.get(), "image", 0, t + 1);
        Dataset(o.get(), "state", H5T_NATIVE_DOUBLE, f64, e.observations.data(),
                {t + 1, static_cast<hsize_t>(obs_size)});
      } else {
        Dataset(g.get(), "observations", H5T_NATIVE_DOUBLE, f64, e.observations.data(),
                {t + 1, static_cast<hsize_t>(obs_size)});
      }
      Dataset(g.get(), "actions", H5T_NATIVE_DOUBLE, f64, e.actions.data(),
              {t, static_cast<hsize_t>(nu)});
      Dataset(g.get(), "rewards", H5T_NATIVE_DOUBLE, f64, e.rewards.data(), {t});
      Dataset(g.get(), "terminations", b, b, e.terminated.data(), {t});
      Dataset(g.get(), "truncations", b, b, e.truncated.data(), {t});
      // infos: one per observation (the reset's first), as Minari stacks them
      H5Handle infos(H5Gcreate2(g.get(), "infos", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                     "create group infos");
      for (auto [name, flags] :
           {std::pair{"success", &e.success}, std::pair{"diverged", &e.diverged}}) {
        std::vector<uint8_t> v(t + 1, 0);
        std::copy(flags->begin(), flags->end(), v.begin() + 1);
        Dataset(infos.get(), name, b, b, v.data(), {t + 1});
      }
      ScalarAttribute<int64_t>(g.get(), "id", H5T_NATIVE_INT64, e.index);
      ScalarAttribute<int64_t>(g.get(), "total_steps", H5T_NATIVE_INT64, static_cast<int64_t>(t));
      break;
    }
  }
  ScalarAttribute<uint64_t>(g.get(), "seed", H5T_NATIVE_UINT64, e.seed);
  w.written.push_back(e.index);
  w.total_steps += static_cast<int64_t>(t);
}

namespace {

// (file, format, episodes, total steps, dataset directory, metadata) => the totals of a format
// written: robomimic's data/total and masks, Minari's root attributes and metadata.json
void WriteTotals(hid_t file, DatasetFormat format, std::vector<int> episodes, int64_t total_steps,
                 const std::string& out, nlohmann::json metadata) {
  std::sort(episodes.begin(), episodes.end());
  if (format == DatasetFormat::kRobomimic) {
    H5Handle data(H5Gopen2(file, "data", H5P_DEFAULT), H5Gclose, "open group data");
    ScalarAttribute<int64_t>(data.get(), "total", H5T_NATIVE_INT64, total_steps);
    WriteMask(file, episodes);
  }
  if (format == DatasetFormat::kMinari) {
    metadata["total_episodes"] = episodes.size();
    metadata["total_steps"] = total_steps;
    for (auto it = metadata.begin(); it != metadata.end(); ++it) {
      if (it.value().is_string()) {
        StringAttribute(file, it.key().c_str(), it.value().get<std::string>());
      } else if (it.value().is_number_integer()) {
        ScalarAttribute<int64_t>(file, it.key().c_str(), H5T_NATIVE_INT64,
                                 it.value().get<int64_t>());
      }
    }
    WriteTextFile((fs::path(out) / "data" / "metadata.json").string(), metadata.dump(2) + "\n");
  }
}

}  // namespace

void DatasetWriter::Finish() {
  Impl& w = *impl_;
  if (w.finished) return;
  w.finished = true;
  nlohmann::json metadata;
  if (w.info.format == DatasetFormat::kMinari) {
    metadata = {{"dataset_id", w.info.dataset_id},
                {"minari_version", kMinariVersion},
                {"data_format", "hdf5"},
                {"observation_space", w.observation_space},
                {"action_space", w.action_space},
                {"env_spec", w.env_spec},
                {"algorithm_name", w.info.policy},
                {"author", "armenv rollout"},
                {"code_permalink", "armenv rollout"},
                {"requirements", nlohmann::json::array()}};
  }
  WriteTotals(w.file->get(), w.info.format, w.written, w.total_steps, w.info.out, metadata);
  Check(H5Fflush(w.file->get(), H5F_SCOPE_GLOBAL), "flush " + w.path);
  w.file.reset();
}

int MergeDatasets(const std::string& out, const std::vector<std::string>& shards) {
  if (shards.empty()) throw std::invalid_argument("merge: no shards given");
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);

  // the first shard's file says the format; every shard must be of the same run
  auto open_shard = [](const std::string& path, DatasetFormat* format) {
    std::string file = path;
    if (fs::is_directory(path)) file = DatasetHdf5Path(DatasetFormat::kMinari, path);
    hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id < 0) throw std::invalid_argument("merge: cannot open " + file + " as HDF5");
    auto h = std::make_unique<H5Handle>(id, H5Fclose, "open " + file);
    const std::string name = ReadStringAttribute(id, "format");
    if (!ParseDatasetFormat(name.empty() ? "armenv" : name, format)) {
      throw std::invalid_argument("merge: " + file + " has an unknown format '" + name + "'");
    }
    return h;
  };
  struct Shard {
    std::string path;
    std::unique_ptr<H5Handle> file;
    std::vector<int> episodes;
  };
  std::vector<Shard> in;
  DatasetFormat format = DatasetFormat::kArmenv;
  int64_t episodes = 0, shard_count = 0;
  std::vector<int> seen_shard;
  for (const std::string& path : shards) {
    DatasetFormat f;
    Shard s{path, open_shard(path, &f), {}};
    const hid_t id = s.file->get();
    const int64_t count = ReadIntAttribute(id, "shard_count", 1);
    const int64_t index = ReadIntAttribute(id, "shard_index", 0);
    if (in.empty()) {
      format = f;
      episodes = ReadIntAttribute(id, "episodes", 0);
      shard_count = count;
      seen_shard.assign(static_cast<size_t>(std::max<int64_t>(count, 1)), 0);
    } else {
      const hid_t first = in[0].file->get();
      for (const char* attr : {"model_hash", "config", "policy", "action_mode", "format"}) {
        if (ReadStringAttribute(id, attr) != ReadStringAttribute(first, attr)) {
          throw std::invalid_argument("merge: " + path + " is not of the same run as " +
                                      in[0].path + " (" + attr + " differs)");
        }
      }
      if (ReadIntAttribute(id, "episodes", 0) != episodes || count != shard_count ||
          ReadIntAttribute(id, "image_width", 0) != ReadIntAttribute(first, "image_width", 0) ||
          ReadIntAttribute(id, "image_height", 0) != ReadIntAttribute(first, "image_height", 0)) {
        throw std::invalid_argument("merge: " + path + " is not of the same run as " + in[0].path +
                                    " (episodes, shard count or image size differ)");
      }
      uint64_t sa = 0, sb = 0;
      H5Handle a(H5Aopen(id, "seed", H5P_DEFAULT), H5Aclose, "open attribute seed");
      H5Handle b(H5Aopen(first, "seed", H5P_DEFAULT), H5Aclose, "open attribute seed");
      Check(H5Aread(a.get(), H5T_NATIVE_UINT64, &sa), "read seed");
      Check(H5Aread(b.get(), H5T_NATIVE_UINT64, &sb), "read seed");
      if (sa != sb) {
        throw std::invalid_argument("merge: " + path + " has seed " + std::to_string(sa) + ", " +
                                    in[0].path + " has " + std::to_string(sb));
      }
    }
    if (index < 0 || index >= static_cast<int64_t>(seen_shard.size()) || seen_shard[index]) {
      throw std::invalid_argument("merge: " + path + " is shard " + std::to_string(index) + "/" +
                                  std::to_string(count) + ", given twice or out of range");
    }
    seen_shard[index] = 1;
    s.episodes = ListEpisodes(id, format);
    in.push_back(std::move(s));
  }

  // every episode 0..E-1 exactly once
  std::vector<int> owner(static_cast<size_t>(episodes), -1);
  for (size_t k = 0; k < in.size(); ++k) {
    for (int j : in[k].episodes) {
      if (j < 0 || j >= episodes) {
        throw std::invalid_argument("merge: " + in[k].path + " holds episode " + std::to_string(j) +
                                    ", outside 0.." + std::to_string(episodes - 1));
      }
      if (owner[j] >= 0) {
        throw std::invalid_argument("merge: episode " + std::to_string(j) + " is in both " +
                                    in[owner[j]].path + " and " + in[k].path);
      }
      owner[j] = static_cast<int>(k);
    }
  }
  const auto missing = std::count(owner.begin(), owner.end(), -1);
  if (missing > 0) {
    throw std::invalid_argument(
        "merge: " + std::to_string(missing) + " of " + std::to_string(episodes) +
        " episodes are in no shard (first: " +
        std::to_string(std::find(owner.begin(), owner.end(), -1) - owner.begin()) + ")");
  }

  // the output: the first shard's root metadata, then every episode copied in index order
  const std::string path = DatasetHdf5Path(format, out);
  for (const Shard& s : in) {
    std::error_code ec;
    if (fs::equivalent(path, fs::is_directory(s.path) ? DatasetHdf5Path(format, s.path) : s.path,
                       ec)) {
      throw std::invalid_argument("merge: the output " + out + " is one of the shards");
    }
  }
  nlohmann::json metadata;
  if (format == DatasetFormat::kMinari) {
    metadata = nlohmann::json::parse(
        ReadTextFile((fs::path(in[0].path) / "data" / "metadata.json").string()), nullptr, false);
    if (metadata.is_discarded()) {
      throw std::invalid_argument("merge: " + in[0].path + "/data/metadata.json is not JSON");
    }
    std::error_code ec;
    fs::create_directories(fs::path(path).parent_path(), ec);
  }
  H5Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                "create " + path);
  const hid_t first = in[0].file->get();
  {
    H5O_info_t oinfo;
    Check(H5Oget_info2(first, &oinfo, H5O_INFO_NUM_ATTRS), "read root attributes");
    for (hsize_t i = 0; i < oinfo.num_attrs; ++i) {
      H5Handle a(
          H5Aopen_by_idx(first, ".", H5_INDEX_NAME, H5_ITER_INC, i, H5P_DEFAULT, H5P_DEFAULT),
          H5Aclose, "open a root attribute");
      char name[256];
      H5Aget_name(a.get(), sizeof(name), name);
      H5Handle type(H5Aget_type(a.get()), H5Tclose, "read a type");
      H5Handle space(H5Aget_space(a.get()), H5Sclose, "read a space");
      if (H5Tget_class(type.get()) == H5T_STRING) {
        StringAttribute(file.get(), name, ReadStringAttribute(first, name));
      } else {
        std::vector<uint8_t> buf(H5Aget_storage_size(a.get()) + 16);
        Check(H5Aread(a.get(), type.get(), buf.data()), std::string("read attribute ") + name);
        H5Handle b(H5Acreate2(file.get(), name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                   H5Aclose, std::string("create attribute ") + name);
        Check(H5Awrite(b.get(), type.get(), buf.data()), std::string("write attribute ") + name);
      }
    }
  }
  ScalarAttribute<int64_t>(file.get(), "shard_index", H5T_NATIVE_INT64, 0);
  ScalarAttribute<int64_t>(file.get(), "shard_count", H5T_NATIVE_INT64, 1);
  if (format == DatasetFormat::kRobomimic) {
    H5Handle data(H5Gcreate2(file.get(), "data", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                  "create group data in " + path);
    StringAttribute(data.get(), "env_args", [&] {
      H5Handle d(H5Gopen2(first, "data", H5P_DEFAULT), H5Gclose, "open group data");
      return ReadStringAttribute(d.get(), "env_args");
    }());
  }
  int64_t total_steps = 0;
  std::vector<int> all;
  for (int j = 0; j < episodes; ++j) {
    const std::string group = EpisodeGroup(format, j);
    const hid_t src = in[owner[j]].file->get();
    Check(H5Ocopy(src, group.c_str(), file.get(), group.c_str(), H5P_DEFAULT, H5P_DEFAULT),
          "copy " + group + " from " + in[owner[j]].path);
    H5Handle g(H5Gopen2(src, group.c_str(), H5P_DEFAULT), H5Gclose, "open " + group);
    const char* steps_attr = format == DatasetFormat::kRobomimic ? "num_samples" : "total_steps";
    int64_t t = ReadIntAttribute(g.get(), steps_attr, -1);
    if (t < 0) {
      H5Handle r(H5Dopen2(g.get(), "rewards", H5P_DEFAULT), H5Dclose, "open rewards");
      H5Handle sp(H5Dget_space(r.get()), H5Sclose, "read a space");
      t = H5Sget_simple_extent_npoints(sp.get());
    }
    total_steps += t;
    all.push_back(j);
  }
  WriteTotals(file.get(), format, all, total_steps, out, metadata);
  Check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "flush " + path);
  return static_cast<int>(episodes);
}

std::vector<double> ReadEpisodeActions(const std::string& path, int episode, int nu,
                                       ActionMode* mode) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  std::string file = fs::is_directory(path) ? DatasetHdf5Path(DatasetFormat::kMinari, path) : path;
  const hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) throw std::invalid_argument("actions: cannot open " + file + " as HDF5");
  H5Handle f(id, H5Fclose, "open " + file);
  DatasetFormat format;
  const std::string name = ReadStringAttribute(id, "format");
  if (!ParseDatasetFormat(name.empty() ? "armenv" : name, &format)) {
    throw std::invalid_argument("actions: " + file + " has an unknown format '" + name + "'");
  }
  const std::string mode_name = ReadStringAttribute(id, "action_mode");
  if (mode_name == ActionModeName(ActionMode::kPosition)) {
    *mode = ActionMode::kPosition;
  } else if (mode_name == ActionModeName(ActionMode::kTorque)) {
    *mode = ActionMode::kTorque;
  } else {
    throw std::invalid_argument("actions: " + file + " has no action_mode attribute");
  }
  const std::string set = EpisodeGroup(format, episode) + "/actions";
  if (H5Lexists(id, EpisodeGroup(format, episode).c_str(), H5P_DEFAULT) <= 0) {
    throw std::invalid_argument("actions: " + file + " has no episode " + std::to_string(episode));
  }
  H5Handle d(H5Dopen2(id, set.c_str(), H5P_DEFAULT), H5Dclose, "open " + set + " in " + file);
  H5Handle space(H5Dget_space(d.get()), H5Sclose, "read a space");
  hsize_t dims[2] = {0, 0};
  if (H5Sget_simple_extent_ndims(space.get()) != 2 ||
      H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0 ||
      dims[1] != static_cast<hsize_t>(nu)) {
    throw std::invalid_argument("actions: " + set + " in " + file + " is not T x " +
                                std::to_string(nu));
  }
  std::vector<double> v(dims[0] * dims[1]);
  if (!v.empty()) {
    Check(H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
          "read " + set + " in " + file);
  }
  return v;
}

}  // namespace armenv::sim
