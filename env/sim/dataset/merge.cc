// Shards merged into one dataset (env/sim/dataset.h MergeDatasets): each shard checked against
// its digests and its layout's shapes, then every episode copied through the library.
#include <algorithm>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "base/io/input_file.h"
#include "env/sim/dataset.h"
#include "env/sim/dataset/hdf5.h"
#include "env/sim/dataset/layout.h"

namespace armenv::sim {

using internal::ArmenvEpisodeShape;
using internal::Check;
using internal::CopyRobomimicData;
using internal::DatasetDims;
using internal::DatasetOutput;
using internal::DeleteAttribute;
using internal::ExpectedDatasets;
using internal::ForRowBlocks;
using internal::H5Handle;
using internal::Hdf5Output;
using internal::kAnyDim;
using internal::kNoSizeLimit;
using internal::kNuDim;
using internal::MinariEpisodeShape;
using internal::ReadIntAttribute;
using internal::ReadMinariMetadata;
using internal::ReadRunShape;
using internal::ReadStringAttribute;
using internal::ReadTypeOf;
using internal::RobomimicEpisodeShape;
using internal::RunShape;
using internal::ScalarAttribute;
using internal::StringAttribute;
using internal::VerifyDigest;
using internal::WriteTotals;

namespace {

namespace fs = std::filesystem;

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
    // the writer's own spelling only: digits, at most 9 (an int)
    const std::string digits = s.substr(prefix.size());
    if (digits.empty() || digits.size() > 9 ||
        digits.find_first_not_of("0123456789") != std::string::npos ||
        EpisodeGroup(format, std::stoi(digits)) !=
            (format == DatasetFormat::kRobomimic ? "/data/" : "/") + s) {
      throw std::invalid_argument("group " + s + " is not an episode this writer names");
    }
    out.push_back(std::stoi(digits));
  }
  std::sort(out.begin(), out.end());
  return out;
}

// ---- copying (merge): read and written through the library, never HDF5's H5Ocopy, which
// crashes in its own error path when the destination cannot be written (a full disk)

// (source object, destination object) => every attribute copied, strings as variable UTF-8
void CopyAttributes(hid_t src, hid_t dst) {
  H5O_info_t info;
  Check(H5Oget_info2(src, &info, H5O_INFO_NUM_ATTRS), "read attributes");
  for (hsize_t i = 0; i < info.num_attrs; ++i) {
    H5Handle a(H5Aopen_by_idx(src, ".", H5_INDEX_NAME, H5_ITER_INC, i, H5P_DEFAULT, H5P_DEFAULT),
               H5Aclose, "open an attribute");
    char name[256];
    if (H5Aget_name(a.get(), sizeof(name), name) < 0) {
      throw std::runtime_error("HDF5: cannot read an attribute's name");
    }
    H5Handle type(H5Aget_type(a.get()), H5Tclose, "read a type");
    H5Handle space(H5Aget_space(a.get()), H5Sclose, "read a space");
    if (H5Tget_class(type.get()) == H5T_STRING) {
      StringAttribute(dst, name, ReadStringAttribute(src, name));
      continue;
    }
    const hssize_t n = H5Sget_simple_extent_npoints(space.get());
    if (n < 0) throw std::runtime_error(std::string("HDF5: cannot size attribute ") + name);
    std::vector<uint8_t> buf(static_cast<size_t>(n) * H5Tget_size(type.get()) + 1);
    Check(H5Aread(a.get(), type.get(), buf.data()), std::string("read attribute ") + name);
    DeleteAttribute(dst, name);
    H5Handle b(H5Acreate2(dst, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
               std::string("create attribute ") + name);
    Check(H5Awrite(b.get(), type.get(), buf.data()), std::string("write attribute ") + name);
  }
}

// (source group, destination group) => its attributes, datasets (same type, shape, chunks and
// filters) and groups copied
void CopyGroup(hid_t src, hid_t dst) {
  CopyAttributes(src, dst);
  H5G_info_t info;
  Check(H5Gget_info(src, &info), "list a group");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[256];
    if (H5Lget_name_by_idx(src, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof(name),
                           H5P_DEFAULT) < 0) {
      throw std::runtime_error("HDF5: cannot read a link's name");
    }
    H5O_info_t oinfo;
    Check(H5Oget_info_by_name2(src, name, &oinfo, H5O_INFO_BASIC, H5P_DEFAULT),
          std::string("read ") + name);
    if (oinfo.type == H5O_TYPE_GROUP) {
      H5Handle from(H5Gopen2(src, name, H5P_DEFAULT), H5Gclose, std::string("open ") + name);
      H5Handle to(H5Gcreate2(dst, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                  std::string("create group ") + name);
      CopyGroup(from.get(), to.get());
      continue;
    }
    if (oinfo.type != H5O_TYPE_DATASET) {
      throw std::runtime_error(std::string(name) + " is neither a group nor a dataset");
    }
    H5Handle from(H5Dopen2(src, name, H5P_DEFAULT), H5Dclose, std::string("open ") + name);
    H5Handle type(H5Dget_type(from.get()), H5Tclose, std::string("read the type of ") + name);
    H5Handle mem(ReadTypeOf(type.get()), H5Tclose, std::string("read the type of ") + name);
    H5Handle space(H5Dget_space(from.get()), H5Sclose, std::string("read the space of ") + name);
    H5Handle dcpl(H5Dget_create_plist(from.get()), H5Pclose, "read dataset properties");
    H5Handle to(
        H5Dcreate2(dst, name, type.get(), space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
        H5Dclose, std::string("create dataset ") + name);
    ForRowBlocks(from.get(), mem.get(), name,
                 [&](const uint8_t* bytes, size_t, hid_t mspace, hid_t fspace) {
                   Check(H5Dwrite(to.get(), mem.get(), mspace, fspace, H5P_DEFAULT, bytes),
                         std::string("write dataset ") + name);
                 });
    CopyAttributes(from.get(), to.get());
  }
}

std::string DimsText(const std::vector<int64_t>& dims) {
  std::string s;
  for (int64_t d : dims)
    s += (s.empty() ? "" : " x ") + (d < 0 ? std::string("any") : std::to_string(d));
  return s.empty() ? "a scalar" : s;
}

// (file, format, episode index, shape (its nu set by the first episode)) => "" when the episode
// holds every dataset of its layout at the sizes its step count and the run give, else the
// first problem. *steps = its step count.
std::string CheckEpisodeShape(hid_t file, DatasetFormat format, int j, RunShape* shape,
                              int64_t* steps) {
  const std::string group = EpisodeGroup(format, j);
  H5Handle g(H5Gopen2(file, group.c_str(), H5P_DEFAULT), H5Gclose, "open " + group);
  // the step count and the datasets of the episode's layout
  int64_t t = -1;
  ExpectedDatasets expect;
  std::string problem;
  switch (format) {
    case DatasetFormat::kArmenv:
      problem = ArmenvEpisodeShape(g.get(), group, j, *shape, &t, &expect);
      break;
    case DatasetFormat::kRobomimic:
      problem = RobomimicEpisodeShape(g.get(), group, j, *shape, &t, &expect);
      break;
    case DatasetFormat::kMinari:
      problem = MinariEpisodeShape(g.get(), group, j, *shape, &t, &expect);
      break;
  }
  if (!problem.empty()) return problem;
  for (const auto& [name, want] : expect) {
    std::vector<hsize_t> dims;
    if (!DatasetDims(g.get(), name, &dims)) return group + "/" + name + " is missing";
    std::vector<int64_t> got(dims.begin(), dims.end());
    bool ok = got.size() == want.size();
    for (size_t k = 0; ok && k < want.size(); ++k) {
      if (want[k] == kNuDim && shape->nu < 0 && got[k] > 0) shape->nu = got[k];
      const int64_t need = want[k] == kNuDim ? shape->nu : want[k];
      ok = need == kAnyDim || got[k] == need;
    }
    if (!ok) {
      std::vector<int64_t> shown = want;
      for (int64_t& d : shown) d = d == kNuDim ? shape->nu : d;
      return group + "/" + name + " is " + DimsText(got) + ", expected " + DimsText(shown) +
             " for its " + std::to_string(t) + " steps";
    }
  }
  *steps = t;
  return "";
}

}  // namespace

int MergeDatasets(const std::string& out, const std::vector<std::string>& shards) {
  if (shards.empty()) throw std::invalid_argument("merge: no shards given");
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);

  // the first shard's file says the format; every shard must be of the same run
  auto open_shard = [](const std::string& path, DatasetFormat* format) {
    std::string file = path;
    if (fs::is_directory(path)) file = DatasetHdf5Path(DatasetFormat::kMinari, path);
    // a regular file (a FIFO would block the open); HDF5 reads it in place, so no size limit
    if (std::string e = CheckInputFile(file, kNoSizeLimit); !e.empty()) {
      throw std::invalid_argument("merge: " + file + " " + e);
    }
    hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id < 0) throw std::invalid_argument("merge: cannot open " + file + " as HDF5");
    auto h = std::make_unique<H5Handle>(id, H5Fclose, "open " + file);
    const std::string name = ReadStringAttribute(id, "format");
    if (!ParseDatasetFormat(name.empty() ? "armenv" : name, format)) {
      throw std::invalid_argument("merge: " + file + " has an unknown format '" + name + "'");
    }
    // the root digest, written last: the shard was finished and its attributes are as written
    if (std::string e = VerifyDigest(id, "its root", true); !e.empty()) {
      throw std::invalid_argument("merge: " + file + ": " + e);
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
      for (const char* attr :
           {"model_hash", "config", "policy", "action_mode", "format", "observation_fields"}) {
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
    try {
      s.episodes = ListEpisodes(id, format);
    } catch (const std::exception& e) {
      throw std::invalid_argument("merge: " + path + ": " + e.what());
    }
    in.push_back(std::move(s));
  }

  // as many episodes as the run claims, before any memory is sized by the claim
  size_t held = 0;
  for (const Shard& s : in) held += s.episodes.size();
  if (episodes < 1 || static_cast<size_t>(episodes) != held) {
    throw std::invalid_argument("merge: the shards say the run has " + std::to_string(episodes) +
                                " episodes, they hold " + std::to_string(held) +
                                (held < static_cast<size_t>(std::max<int64_t>(episodes, 0))
                                     ? " (some are in no shard)"
                                     : ""));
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

  // every episode: the datasets its format has, at the sizes of its steps and of the run, and
  // the values its digest was made of
  RunShape shape;
  if (std::string e = ReadRunShape(in[0].file->get(), &shape); !e.empty()) {
    throw std::invalid_argument("merge: " + in[0].path + ": " + e);
  }
  std::vector<int64_t> steps(static_cast<size_t>(episodes), 0);
  for (int j = 0; j < episodes; ++j) {
    const Shard& s = in[owner[j]];
    std::string e;
    try {
      e = CheckEpisodeShape(s.file->get(), format, j, &shape, &steps[j]);
      if (e.empty()) {
        const std::string group = EpisodeGroup(format, j);
        H5Handle g(H5Gopen2(s.file->get(), group.c_str(), H5P_DEFAULT), H5Gclose, "open " + group);
        e = VerifyDigest(g.get(), group, false);
      }
    } catch (const std::exception& x) {
      e = x.what();
    }
    if (!e.empty()) throw std::invalid_argument("merge: " + s.path + ": " + e);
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
  if (format == DatasetFormat::kMinari) metadata = ReadMinariMetadata(in[0].path);
  // written beside the target and renamed over it at the end: a merge that fails midway leaves
  // the old OUT (or none), never a partial one
  DatasetOutput output(format, out);
  Hdf5Output file(output.hdf5_temp(), path);
  const hid_t first = in[0].file->get();
  CopyAttributes(first, file.get());
  ScalarAttribute<int64_t>(file.get(), "shard_index", H5T_NATIVE_INT64, 0);
  ScalarAttribute<int64_t>(file.get(), "shard_count", H5T_NATIVE_INT64, 1);
  if (format == DatasetFormat::kRobomimic) CopyRobomimicData(first, file.get(), path);
  int64_t total_steps = 0;
  std::vector<int> all;
  for (int j = 0; j < episodes; ++j) {
    const std::string group = EpisodeGroup(format, j);
    const hid_t src = in[owner[j]].file->get();
    {
      H5Handle from(H5Gopen2(src, group.c_str(), H5P_DEFAULT), H5Gclose, "open " + group);
      H5Handle to(H5Gcreate2(file.get(), group.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                  H5Gclose, "create group " + group + " in " + path);
      CopyGroup(from.get(), to.get());
    }
    total_steps += steps[j];
    all.push_back(j);
  }
  WriteTotals(file.get(), format, all, total_steps, out, output.json_temp(), metadata);
  file.Close();
  output.Commit();
  return static_cast<int>(episodes);
}

}  // namespace armenv::sim
