// The dataset writer (env/sim/dataset.h) and the names of formats, files and episode groups.
// The rest is in env/sim/dataset/: one file per layout (armenv.cc, robomimic.cc, minari.cc behind
// layout.h), the merge (merge.cc), the readers (read.cc), and what they share: the HDF5 helpers
// (hdf5.h: hdf5.cc, the digests in digest.cc, the output files in output.cc).
#include "env/sim/dataset.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "env/sim/dataset/hdf5.h"
#include "env/sim/dataset/layout.h"
#include "env/sim/env_config.h"

namespace armenv::sim {

using internal::BeginRobomimic;
using internal::DatasetOutput;
using internal::DefaultDatasetId;
using internal::EpisodeContext;
using internal::GroupDigest;
using internal::H5Handle;
using internal::Hdf5Output;
using internal::kDigestAttr;
using internal::MakeBoolType;
using internal::MakeMinariSpaces;
using internal::MinariMetadata;
using internal::MinariSpaces;
using internal::ScalarAttribute;
using internal::StringAttribute;
using internal::WriteArmenvEpisode;
using internal::WriteMinariEpisode;
using internal::WriteRobomimicEpisode;
using internal::WriteTotals;

namespace internal {

void WriteImages(const EpisodeContext& ctx, hid_t where, const char* name, const EpisodeData& e,
                 size_t first, hsize_t count) {
  const hsize_t ih = ctx.info.image_height, iw = ctx.info.image_width;
  const hsize_t image_chunk[4] = {1, ih, iw, 3};
  Dataset(where, name, H5T_NATIVE_UINT8, H5T_STD_U8LE, e.images.data() + first * ih * iw * 3,
          {count, ih, iw, 3}, image_chunk, ctx.info.gzip_level);
}

void WriteTotals(hid_t file, DatasetFormat format, std::vector<int> episodes, int64_t total_steps,
                 const std::string& out, const std::string& json_path, nlohmann::json metadata) {
  std::sort(episodes.begin(), episodes.end());
  if (format == DatasetFormat::kRobomimic) WriteRobomimicTotals(file, episodes, total_steps);
  if (format == DatasetFormat::kMinari) {
    WriteMinariTotals(file, episodes.size(), total_steps, out, json_path, std::move(metadata));
  }
  // last: the root digest, which says the file is complete
  StringAttribute(file, kDigestAttr, GroupDigest(file, true));
}

}  // namespace internal

namespace {

namespace fs = std::filesystem;

// (arm) => its actuated joints' names in action order, as a JSON array of strings (the root
// attribute joint_names: names may hold any character, JSON quotes them)
std::string JointNamesJson(const ArmModel& arm) {
  nlohmann::json names = nlohmann::json::array();
  for (const auto& j : arm.joints()) names.push_back(j.name);
  return names.dump();
}

// (observation spec) => "name:offset:size,..." (the root attribute observation_fields)
std::string ObservationFields(const ObservationSpec& spec) {
  std::string fields;
  for (const auto& f : spec.fields) {
    fields += (fields.empty() ? "" : ",") + f.name + ":" + std::to_string(f.offset) + ":" +
              std::to_string(f.size);
  }
  return fields;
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

struct DatasetWriter::Impl {
  std::shared_ptr<const ArmModel> arm;
  DatasetInfo info;
  std::string path;                       // the HDF5 file
  std::unique_ptr<DatasetOutput> output;  // its temporaries, renamed into place by Finish
  std::unique_ptr<Hdf5Output> file;       // the temporary HDF5 file, open
  std::unique_ptr<H5Handle> bool_type;
  std::vector<int> written;  // episode indices
  int64_t total_steps = 0;
  std::string config_yaml;
  MinariSpaces spaces;  // Minari's observation and action spaces and env spec
  bool finished = false;
};

DatasetWriter::DatasetWriter(std::shared_ptr<const ArmModel> arm, const DatasetInfo& info)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.arm = std::move(arm);
  w.info = info;
  if (w.info.dataset_id.empty()) w.info.dataset_id = DefaultDatasetId(*w.arm, info.policy);
  w.path = DatasetHdf5Path(info.format, info.out);
  // written beside the target and renamed over it by Finish: a failed run leaves the old file
  w.output = std::make_unique<DatasetOutput>(info.format, info.out);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  w.file = std::make_unique<Hdf5Output>(w.output->hdf5_temp(), w.path);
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
  StringAttribute(root, "joint_names", JointNamesJson(*w.arm));
  ScalarAttribute<int64_t>(root, "episodes", H5T_NATIVE_INT64, info.episodes);
  ScalarAttribute<int64_t>(root, "shard_index", H5T_NATIVE_INT64, info.shard_index);
  ScalarAttribute<int64_t>(root, "shard_count", H5T_NATIVE_INT64, info.shard_count);
  ScalarAttribute<int64_t>(root, "image_width", H5T_NATIVE_INT64, info.image_width);
  ScalarAttribute<int64_t>(root, "image_height", H5T_NATIVE_INT64, info.image_height);

  // the spaces and the env spec, as Minari serialises them, and robomimic's /data
  nlohmann::json kwargs = {{"model", info.model_path},
                           {"controllers", info.controllers_path},
                           {"config", w.config_yaml},
                           {"action_mode", ActionModeName(info.action_mode)}};
  w.spaces = MakeMinariSpaces(*w.arm, w.info, kwargs);
  if (info.format == DatasetFormat::kRobomimic) {
    BeginRobomimic(root, w.path, w.arm->config().task.name, kwargs);
  }
}

DatasetWriter::~DatasetWriter() {
  // unfinished (an error on the way): every HDF5 id closed before the temporaries go
  Impl& w = *impl_;
  w.bool_type.reset();
  w.file.reset();
  w.output.reset();
}

void DatasetWriter::Write(const EpisodeData& e) {
  try {
    WriteEpisode(e);
  } catch (const std::runtime_error& x) {
    // named by the file: "HDF5: cannot write dataset actions" alone does not say which
    throw std::runtime_error("cannot write " + impl_->path + ": " + x.what());
  }
}

void DatasetWriter::WriteEpisode(const EpisodeData& e) {
  Impl& w = *impl_;
  const ArmModel& arm = *w.arm;
  // the actions have the rollout mode's length
  const EpisodeContext ctx{arm,
                           w.info,
                           w.config_yaml,
                           w.bool_type->get(),
                           arm.observation_spec().size,
                           arm.action_spec(w.info.action_mode).size};
  const std::string group = EpisodeGroup(w.info.format, e.index);
  H5Handle g(H5Gcreate2(w.file->get(), group.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Gclose, "create group " + group + " in " + w.path);
  switch (w.info.format) {
    case DatasetFormat::kArmenv:
      WriteArmenvEpisode(ctx, g.get(), e);
      break;
    case DatasetFormat::kRobomimic:
      WriteRobomimicEpisode(ctx, g.get(), e);
      break;
    case DatasetFormat::kMinari:
      WriteMinariEpisode(ctx, g.get(), e);
      break;
  }
  ScalarAttribute<uint64_t>(g.get(), "seed", H5T_NATIVE_UINT64, e.seed);
  // last: the digest of everything above, read back as a reader will
  StringAttribute(g.get(), kDigestAttr, GroupDigest(g.get(), false));
  w.written.push_back(e.index);
  w.total_steps += e.steps();
}

void DatasetWriter::Finish() {
  Impl& w = *impl_;
  if (w.finished) return;
  w.finished = true;
  nlohmann::json metadata;
  if (w.info.format == DatasetFormat::kMinari) metadata = MinariMetadata(w.info, w.spaces);
  WriteTotals(w.file->get(), w.info.format, w.written, w.total_steps, w.info.out,
              w.output->json_temp(), metadata);
  w.bool_type.reset();
  w.file->Close();
  w.output->Commit();
}

}  // namespace armenv::sim
