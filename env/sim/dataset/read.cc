// Datasets read back (env/sim/dataset.h): one episode's actions for a replay, one armenv-format
// episode for the identification, and the run's shape both and the merge check against.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/io/input_file.h"
#include "env/sim/dataset.h"
#include "env/sim/dataset/hdf5.h"
#include "env/sim/dataset/layout.h"

namespace armenv::sim {

using internal::Check;
using internal::H5Handle;
using internal::kDigestAttr;
using internal::kNoSizeLimit;
using internal::ReadIntAttribute;
using internal::ReadRunShape;
using internal::ReadStringAttribute;
using internal::RunShape;
using internal::VerifyDigest;

namespace internal {

std::string ReadRunShape(hid_t file, RunShape* shape) {
  const std::string text = ReadStringAttribute(file, "observation_fields");
  size_t at = 0;
  while (at < text.size()) {
    size_t end = text.find(',', at);
    if (end == std::string::npos) end = text.size();
    const std::string f = text.substr(at, end - at);
    const size_t a = f.find(':'), b = f.rfind(':');
    long long size = -1;
    if (a == std::string::npos || a == b || b + 1 >= f.size() ||
        f.find_first_not_of("0123456789", b + 1) != std::string::npos || f.size() - b > 7) {
      return "its observation_fields attribute is malformed at '" + f + "'";
    }
    size = std::stoll(f.substr(b + 1));
    shape->fields.emplace_back(f.substr(0, a), size);
    shape->obs_size += size;
    at = end + 1;
  }
  if (shape->fields.empty()) return "it has no observation_fields attribute";
  shape->image_width = ReadIntAttribute(file, "image_width", 0);
  shape->image_height = ReadIntAttribute(file, "image_height", 0);
  if (shape->image_width < 0 || shape->image_height < 0 ||
      shape->image_width > kMaxDatasetImageSide || shape->image_height > kMaxDatasetImageSide) {
    return "its image size attributes are out of range";
  }
  return "";
}

}  // namespace internal

namespace {

namespace fs = std::filesystem;

}  // namespace

std::vector<double> ReadEpisodeActions(const std::string& path, int episode, int nu,
                                       ActionMode* mode) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  std::string file = fs::is_directory(path) ? DatasetHdf5Path(DatasetFormat::kMinari, path) : path;
  // a regular file (a FIFO would block the open); HDF5 reads it in place, so no size limit
  if (std::string e = CheckInputFile(file, kNoSizeLimit); !e.empty()) {
    throw std::invalid_argument("actions: " + file + " " + e);
  }
  const hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) throw std::invalid_argument("actions: cannot open " + file + " as HDF5");
  H5Handle f(id, H5Fclose, "open " + file);
  DatasetFormat format;
  const std::string name = ReadStringAttribute(id, "format");
  if (!ParseDatasetFormat(name.empty() ? "armenv" : name, &format)) {
    throw std::invalid_argument("actions: " + file + " has an unknown format '" + name + "'");
  }
  const std::string mode_name = ReadStringAttribute(id, "action_mode");
  if (H5Aexists(id, "action_mode") <= 0) {
    throw std::invalid_argument("actions: " + file + " has no action_mode attribute");
  }
  if (!ParseActionMode(mode_name.c_str(), mode)) {
    throw std::invalid_argument("actions: " + file + " has action_mode '" + mode_name +
                                "', which is no action mode");
  }
  // the mode's length: the joints for the joint modes, 3 or 6 for the Cartesian ones
  nu = ActionModeLength(*mode, nu);
  const std::string set = EpisodeGroup(format, episode) + "/actions";
  if (H5Lexists(id, EpisodeGroup(format, episode).c_str(), H5P_DEFAULT) <= 0) {
    throw std::invalid_argument("actions: " + file + " has no episode " + std::to_string(episode));
  }
  // a digested episode (every one this writer makes) is replayed only as it was written
  {
    const std::string group = EpisodeGroup(format, episode);
    H5Handle g(H5Gopen2(id, group.c_str(), H5P_DEFAULT), H5Gclose, "open " + group + " in " + file);
    if (H5Aexists(g.get(), kDigestAttr) > 0) {
      if (std::string e = VerifyDigest(g.get(), group, false); !e.empty()) {
        throw std::invalid_argument("actions: " + file + ": " + e);
      }
    }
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

RecordedEpisode ReadRecordedEpisode(const std::string& path, int episode) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (std::string e = CheckInputFile(path, kNoSizeLimit); !e.empty()) {
    throw std::invalid_argument(path + " " + e);
  }
  const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) throw std::invalid_argument("cannot open " + path + " as HDF5");
  H5Handle f(id, H5Fclose, "open " + path);
  const std::string format = ReadStringAttribute(id, "format");
  if (format != "armenv") {
    throw std::invalid_argument(path + " has format '" + format +
                                "'; only armenv-format rollouts are read (armenv rollout "
                                "--format armenv)");
  }
  RecordedEpisode out;
  RunShape shape;
  if (std::string e = ReadRunShape(id, &shape); !e.empty()) {
    throw std::invalid_argument(path + ": " + e);
  }
  for (const auto& [name, size] : shape.fields)
    out.fields.emplace_back(name, static_cast<int>(size));
  out.obs_size = static_cast<int>(shape.obs_size);
  out.config_yaml = ReadStringAttribute(id, "config");
  out.action_mode = ReadStringAttribute(id, "action_mode");
  out.model_path = ReadStringAttribute(id, "model");
  out.controllers_path = ReadStringAttribute(id, "controllers");
  if (H5Aexists(id, "joint_names") > 0) {
    const std::string text = ReadStringAttribute(id, "joint_names");
    const nlohmann::json names = nlohmann::json::parse(text, nullptr, false);
    bool ok = names.is_array() && !names.empty();
    for (const auto& n : names) ok = ok && n.is_string();
    if (!ok) {
      throw std::invalid_argument(path +
                                  ": its joint_names attribute is not a JSON array of "
                                  "strings ('" +
                                  text.substr(0, 80) + "')");
    }
    for (const auto& n : names) out.joint_names.push_back(n.get<std::string>());
    out.has_joint_names = true;
  }
  out.episodes = static_cast<int>(ReadIntAttribute(id, "episodes", 0));
  if (H5Aexists(id, "seed") > 0) {
    H5Handle a(H5Aopen(id, "seed", H5P_DEFAULT), H5Aclose, "open attribute seed");
    Check(H5Aread(a.get(), H5T_NATIVE_UINT64, &out.seed), "read seed");
  }
  const std::string group = EpisodeGroup(DatasetFormat::kArmenv, episode);
  if (episode < 0 || H5Lexists(id, group.c_str(), H5P_DEFAULT) <= 0) {
    throw std::invalid_argument(path + " has no episode " + std::to_string(episode));
  }
  {
    H5Handle g(H5Gopen2(id, group.c_str(), H5P_DEFAULT), H5Gclose, "open " + group + " in " + path);
    if (H5Aexists(g.get(), kDigestAttr) > 0) {
      if (std::string e = VerifyDigest(g.get(), group, false); !e.empty()) {
        throw std::invalid_argument(path + ": " + e);
      }
    }
  }
  // (dataset, columns) => its rows, all read
  auto read = [&](const std::string& set, int64_t cols, std::vector<double>* v) {
    H5Handle d(H5Dopen2(id, set.c_str(), H5P_DEFAULT), H5Dclose, "open " + set + " in " + path);
    H5Handle space(H5Dget_space(d.get()), H5Sclose, "read a space");
    hsize_t dims[2] = {0, 0};
    if (H5Sget_simple_extent_ndims(space.get()) != 2 ||
        H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0 ||
        (cols >= 0 && dims[1] != static_cast<hsize_t>(cols))) {
      throw std::invalid_argument(set + " in " + path + " is not a T x " + std::to_string(cols) +
                                  " table");
    }
    v->resize(dims[0] * dims[1]);
    if (!v->empty()) {
      Check(H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v->data()),
            "read " + set + " in " + path);
    }
    return static_cast<int64_t>(dims[1]);
  };
  read(group + "/observations", out.obs_size, &out.observations);
  const std::string actions = group + "/actions";
  if (H5Lexists(id, actions.c_str(), H5P_DEFAULT) > 0) {
    out.nu = static_cast<int>(read(actions, -1, &out.actions));
  }
  return out;
}

}  // namespace armenv::sim
