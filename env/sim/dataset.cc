#include "env/sim/dataset.h"

#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <tuple>

#include "base/io/input_file.h"
#include "base/io/output_file.h"
#include "base/io/text_io.h"
#include "base/vocab/fnv1a.h"
#include "env/sim/env_config.h"

namespace armenv::sim {

namespace {

namespace fs = std::filesystem;

// the Minari format version this writer follows (its documentation's dataset standards)
constexpr char kMinariVersion[] = "0.5.3";
// robomimic's EnvType for gym-style environments
constexpr int kRobomimicGymType = 2;
// HDF5 files are read in place, never slurped: the input-file rule without its size limit
constexpr uint64_t kNoSizeLimit = ~uint64_t{0};
// robomimic validation split: every tenth demo (index % 10 == 9)
constexpr int kValidEvery = 10;

// => the operating system's reason for the failure on HDF5's error stack ("No space left on
// device", "File too large"), "" when there is none
std::string Hdf5SystemReason() {
  std::string reason;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* e, void* data) -> herr_t {
        auto* out = static_cast<std::string*>(data);
        const char* at = e->desc ? std::strstr(e->desc, "error message = '") : nullptr;
        if (at && out->empty()) {
          const std::string rest = at + std::strlen("error message = '");
          *out = rest.substr(0, rest.find('\''));
        }
        return 0;
      },
      &reason);
  return reason;
}

// ("cannot " + what) => the error line, with the system's reason when HDF5 has one
std::runtime_error Hdf5Error(const std::string& what) {
  const std::string reason = Hdf5SystemReason();
  return std::runtime_error("HDF5: cannot " + what + (reason.empty() ? "" : ": " + reason));
}

// one HDF5 handle, closed with the right function
class H5Handle {
 public:
  H5Handle(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
    if (id < 0) throw Hdf5Error(what);
  }
  ~H5Handle() {
    if (id_ >= 0) close_(id_);
  }
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  hid_t get() const { return id_; }
  // => the id closed now, HDF5's result (a file's close is where its last writes fail)
  herr_t Close() {
    const herr_t rc = id_ >= 0 ? close_(id_) : 0;
    id_ = -1;
    return rc;
  }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void Check(herr_t rc, const std::string& what) {
  if (rc < 0) throw Hdf5Error(what);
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

// (arm) => its actuated joints' names in action order, as a JSON array of strings (the root
// attribute joint_names: names may hold any character, JSON quotes them)
std::string JointNamesJson(const ArmModel& arm) {
  nlohmann::json names = nlohmann::json::array();
  for (const auto& j : arm.joints()) names.push_back(j.name);
  return names.dump();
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
  return std::string("armenv/") + arm.config().task.name + "/" + p + "-v0";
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

// ---- digests: every episode group carries one over its datasets and attributes, the root one
// over the file's attributes, small datasets and the episodes' digests; the root's is written
// last, so a shard that was never finished has none

constexpr char kDigestAttr[] = "digest";
// datasets are hashed in blocks of rows of at most this many bytes (images can be gigabytes)
constexpr size_t kDigestBlockBytes = size_t{16} << 20;

class Digest {
 public:
  void Bytes(const void* data, size_t n) {
    h_ = Fnv1a64(static_cast<const uint8_t*>(data), static_cast<int64_t>(n), h_);
  }
  void Int(int64_t v) { Bytes(&v, sizeof(v)); }
  void Text(const std::string& s) {
    Int(static_cast<int64_t>(s.size()));
    Bytes(s.data(), s.size());
  }
  std::string Hex() const {
    char s[17];
    std::snprintf(s, sizeof(s), "%016llx", static_cast<unsigned long long>(h_));
    return s;
  }

 private:
  uint64_t h_ = kFnv1aOffset;
};

// (file type) => the type its values are read in: strings as stored, the rest native
hid_t ReadTypeOf(hid_t file_type) {
  if (H5Tget_class(file_type) == H5T_STRING) return H5Tcopy(file_type);
  return H5Tget_native_type(file_type, H5T_DIR_ASCEND);
}

// (object, attribute name, digest) => the attribute's name, class and value hashed
void DigestAttribute(hid_t obj, const std::string& name, Digest* d) {
  H5Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "open attribute " + name);
  H5Handle type(H5Aget_type(attr.get()), H5Tclose, "read the type of attribute " + name);
  d->Text(name);
  const H5T_class_t cls = H5Tget_class(type.get());
  d->Int(cls);
  if (cls == H5T_STRING) {
    d->Text(ReadStringAttribute(obj, name.c_str()));
    return;
  }
  H5Handle mem(ReadTypeOf(type.get()), H5Tclose, "read the type of attribute " + name);
  H5Handle space(H5Aget_space(attr.get()), H5Sclose, "read the space of attribute " + name);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) throw std::runtime_error("HDF5: cannot size attribute " + name);
  std::vector<uint8_t> bytes(static_cast<size_t>(n) * H5Tget_size(mem.get()));
  if (!bytes.empty()) Check(H5Aread(attr.get(), mem.get(), bytes.data()), "read attribute " + name);
  d->Bytes(bytes.data(), bytes.size());
}

// (object, digest) => every attribute but the digest hashed, in name order
void DigestAttributes(hid_t obj, Digest* d) {
  H5O_info_t info;
  Check(H5Oget_info2(obj, &info, H5O_INFO_NUM_ATTRS), "read attributes");
  for (hsize_t i = 0; i < info.num_attrs; ++i) {
    char name[256];
    if (H5Aget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof(name),
                           H5P_DEFAULT) < 0) {
      throw std::runtime_error("HDF5: cannot read an attribute's name");
    }
    if (std::string(name) != kDigestAttr) DigestAttribute(obj, name, d);
  }
}

// (dataset, memory type, name, fn(bytes, size, memory space, file space)) => the dataset read
// in blocks of whole rows (its first dimension), at most kDigestBlockBytes each, and each
// block handed to fn with the selection it was read from (H5S_ALL for the whole dataset)
template <typename Fn>
void ForRowBlocks(hid_t set, hid_t mem, const std::string& name, Fn fn) {
  H5Handle space(H5Dget_space(set), H5Sclose, "read the space of " + name);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) throw std::runtime_error("HDF5: cannot read the shape of " + name);
  std::vector<hsize_t> dims(static_cast<size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  size_t row = H5Tget_size(mem);  // bytes of one index of the first dimension
  for (int k = 1; k < rank; ++k) row *= dims[k];
  const hsize_t rows = rank == 0 ? 1 : dims[0];
  if (rows == 0 || row == 0) return;
  const hsize_t block = std::max<hsize_t>(1, kDigestBlockBytes / row);
  std::vector<uint8_t> bytes(static_cast<size_t>(std::min(block, rows)) * row);
  for (hsize_t first = 0; first < rows; first += block) {
    const hsize_t count = std::min(block, rows - first);
    if (rank == 0 || (first == 0 && count == rows)) {
      Check(H5Dread(set, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()), "read " + name);
      fn(bytes.data(), static_cast<size_t>(count) * row, H5S_ALL, H5S_ALL);
      continue;
    }
    std::vector<hsize_t> start(dims.size(), 0), size = dims;
    start[0] = first;
    size[0] = count;
    Check(H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, size.data(),
                              nullptr),
          "select rows of " + name);
    H5Handle mspace(H5Screate_simple(rank, size.data(), nullptr), H5Sclose, "make a space");
    Check(H5Dread(set, mem, mspace.get(), space.get(), H5P_DEFAULT, bytes.data()), "read " + name);
    fn(bytes.data(), static_cast<size_t>(count) * row, mspace.get(), space.get());
  }
}

// (dataset, name, digest) => its type, shape and every value hashed, row blocks at a time
void DigestDataset(hid_t set, const std::string& name, Digest* d) {
  H5Handle type(H5Dget_type(set), H5Tclose, "read the type of " + name);
  H5Handle mem(ReadTypeOf(type.get()), H5Tclose, "read the type of " + name);
  H5Handle space(H5Dget_space(set), H5Sclose, "read the space of " + name);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) throw std::runtime_error("HDF5: cannot read the shape of " + name);
  std::vector<hsize_t> dims(static_cast<size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  d->Text(name);
  d->Int(H5Tget_class(type.get()));
  d->Int(static_cast<int64_t>(H5Tget_size(mem.get())));
  d->Int(rank);
  for (hsize_t n : dims) d->Int(static_cast<int64_t>(n));
  ForRowBlocks(set, mem.get(), name,
               [d](const uint8_t* bytes, size_t n, hid_t, hid_t) { d->Bytes(bytes, n); });
}

// (group, digest, shallow) => its attributes, then its links in name order: datasets hashed
// whole, groups descended into; with `shallow` a group that carries a digest (an episode)
// counts by that digest alone
void DigestGroup(hid_t group, Digest* d, bool shallow) {
  DigestAttributes(group, d);
  H5G_info_t info;
  Check(H5Gget_info(group, &info), "list a group");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[256];
    if (H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof(name),
                           H5P_DEFAULT) < 0) {
      throw std::runtime_error("HDF5: cannot read a link's name");
    }
    H5L_info_t link;
    if (H5Lget_info(group, name, &link, H5P_DEFAULT) < 0 || link.type != H5L_TYPE_HARD) {
      throw std::runtime_error(std::string(name) + " is not a plain HDF5 object (a soft or " +
                               "external link?)");
    }
    H5O_info_t oinfo;
    Check(H5Oget_info_by_name2(group, name, &oinfo, H5O_INFO_BASIC, H5P_DEFAULT),
          std::string("read ") + name);
    if (oinfo.type == H5O_TYPE_GROUP) {
      H5Handle g(H5Gopen2(group, name, H5P_DEFAULT), H5Gclose, std::string("open ") + name);
      d->Text(std::string("group ") + name);
      if (shallow && H5Aexists(g.get(), kDigestAttr) > 0) {
        d->Text(ReadStringAttribute(g.get(), kDigestAttr));
      } else {
        DigestGroup(g.get(), d, shallow);
      }
    } else if (oinfo.type == H5O_TYPE_DATASET) {
      H5Handle set(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose, std::string("open ") + name);
      DigestDataset(set.get(), name, d);
    } else {
      throw std::runtime_error(std::string(name) + " is neither a group nor a dataset");
    }
  }
}

// (group) => its digest as written: whole for an episode, shallow for the root
std::string GroupDigest(hid_t group, bool shallow) {
  Digest d;
  DigestGroup(group, &d, shallow);
  return d.Hex();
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

// (group, what, shallow) => "" when its digest attribute matches its contents, else the problem
std::string VerifyDigest(hid_t group, const std::string& what, bool shallow) {
  if (H5Aexists(group, kDigestAttr) <= 0) {
    return what + " has no digest (not finished, or written by an older armenv)";
  }
  const std::string stored = ReadStringAttribute(group, kDigestAttr);
  std::string actual;
  try {
    actual = GroupDigest(group, shallow);
  } catch (const std::exception& e) {
    return what + " cannot be read: " + e.what();
  }
  if (actual != stored) {
    return what + " does not match its digest (" + actual + ", recorded " + stored +
           "): a value was changed or damaged";
  }
  return "";
}

// ---- what a shard's episodes must hold, from its root attributes

// the sizes a run's episodes have
struct RunShape {
  std::vector<std::pair<std::string, int64_t>> fields;  // observation fields: name, size
  int64_t obs_size = 0;
  int64_t image_width = 0, image_height = 0;
  int64_t nu = -1;  // the action size: the first episode's, then the same in every one
};

// (file) => its run's shape; "" or the problem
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

// (location, path) => its dims, false when no dataset is there
bool DatasetDims(hid_t loc, const std::string& path, std::vector<hsize_t>* dims) {
  // every group on the way must exist before H5Lexists may be asked about the next
  for (size_t slash = path.find('/', 1);; slash = path.find('/', slash + 1)) {
    const std::string prefix = path.substr(0, slash);
    if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) break;
  }
  H5O_info_t info;
  if (H5Oget_info_by_name2(loc, path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0 ||
      info.type != H5O_TYPE_DATASET) {
    return false;
  }
  H5Handle set(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), H5Dclose, "open " + path);
  H5Handle space(H5Dget_space(set.get()), H5Sclose, "read the space of " + path);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) return false;
  dims->assign(static_cast<size_t>(rank), 0);
  return H5Sget_simple_extent_dims(space.get(), dims->data(), nullptr) >= 0;
}

std::string DimsText(const std::vector<int64_t>& dims) {
  std::string s;
  for (int64_t d : dims)
    s += (s.empty() ? "" : " x ") + (d < 0 ? std::string("any") : std::to_string(d));
  return s.empty() ? "a scalar" : s;
}

// (file, format, episode index, shape (its nu set by the first episode)) => "" when the episode
// holds every dataset of its format at the sizes its step count and the run give, else the
// first problem. *steps = its step count.
std::string CheckEpisodeShape(hid_t file, DatasetFormat format, int j, RunShape* shape,
                              int64_t* steps) {
  constexpr int64_t kAny = -1, kNu = -2;
  const std::string group = EpisodeGroup(format, j);
  H5Handle g(H5Gopen2(file, group.c_str(), H5P_DEFAULT), H5Gclose, "open " + group);
  // the step count: robomimic's num_samples, Minari's total_steps, else the rewards
  int64_t t = -1;
  if (format == DatasetFormat::kArmenv) {
    std::vector<hsize_t> dims;
    if (!DatasetDims(g.get(), "rewards", &dims)) return group + "/rewards is missing";
    if (dims.size() == 1) t = static_cast<int64_t>(dims[0]);
  } else {
    const char* attr = format == DatasetFormat::kRobomimic ? "num_samples" : "total_steps";
    t = ReadIntAttribute(g.get(), attr, -1);
    if (t < 0) return group + " has no " + attr + " attribute";
  }
  if (t < 1) return group + " has no steps";
  if (format == DatasetFormat::kMinari && ReadIntAttribute(g.get(), "id", -1) != j) {
    return group + " has an id attribute other than " + std::to_string(j);
  }
  const int64_t w = shape->image_width, h = shape->image_height, obs = shape->obs_size;
  std::vector<std::pair<std::string, std::vector<int64_t>>> expect;
  const std::vector<int64_t> image_rows_t1 = {t + 1, h, w, 3}, image_rows_t = {t, h, w, 3};
  switch (format) {
    case DatasetFormat::kArmenv:
      expect = {{"observations", {t + 1, obs}},
                {"actions", {t, kNu}},
                {"rewards", {t}},
                {"terminated", {t}},
                {"truncated", {t}},
                {"diverged", {t}}};
      if (w > 0) expect.push_back({"images", image_rows_t1});
      break;
    case DatasetFormat::kRobomimic:
      for (const char* which : {"obs", "next_obs"}) {
        for (const auto& [name, size] : shape->fields) {
          expect.push_back({std::string(which) + "/" + name, {t, size}});
        }
        if (w > 0) expect.push_back({std::string(which) + "/agentview_image", image_rows_t});
      }
      expect.push_back({"states", {t, kAny}});
      expect.push_back({"actions", {t, kNu}});
      expect.push_back({"rewards", {t}});
      expect.push_back({"dones", {t}});
      break;
    case DatasetFormat::kMinari:
      if (w > 0) {
        expect = {{"observations/image", image_rows_t1}, {"observations/state", {t + 1, obs}}};
      } else {
        expect = {{"observations", {t + 1, obs}}};
      }
      for (auto& e :
           std::vector<std::pair<std::string, std::vector<int64_t>>>{{"actions", {t, kNu}},
                                                                     {"rewards", {t}},
                                                                     {"terminations", {t}},
                                                                     {"truncations", {t}},
                                                                     {"infos/success", {t + 1}},
                                                                     {"infos/diverged", {t + 1}}}) {
        expect.push_back(e);
      }
      break;
  }
  for (const auto& [name, want] : expect) {
    std::vector<hsize_t> dims;
    if (!DatasetDims(g.get(), name, &dims)) return group + "/" + name + " is missing";
    std::vector<int64_t> got(dims.begin(), dims.end());
    bool ok = got.size() == want.size();
    for (size_t k = 0; ok && k < want.size(); ++k) {
      if (want[k] == kNu && shape->nu < 0 && got[k] > 0) shape->nu = got[k];
      const int64_t need = want[k] == kNu ? shape->nu : want[k];
      ok = need == kAny || got[k] == need;
    }
    if (!ok) {
      std::vector<int64_t> shown = want;
      for (int64_t& d : shown) d = d == kNu ? shape->nu : d;
      return group + "/" + name + " is " + DimsText(got) + ", expected " + DimsText(shown) +
             " for its " + std::to_string(t) + " steps";
    }
  }
  *steps = t;
  return "";
}

// ---- the output files of a dataset

// the files a dataset is written through: its HDF5 file (and Minari's metadata.json) as
// temporaries beside their targets, renamed into place together by Commit; the folders made
// for it are removed again when it is abandoned (destroyed uncommitted)
class DatasetOutput {
 public:
  // (format, out) => the temporaries made; throws std::invalid_argument naming `out` when it
  // cannot hold this format's dataset (a device, a FIFO, a directory for a file, a file for
  // Minari's directory), std::runtime_error when a folder or temporary cannot be made
  DatasetOutput(DatasetFormat format, const std::string& out) {
    if (format == DatasetFormat::kMinari) {
      std::error_code ec;
      const fs::file_status st = fs::status(out, ec);
      if (fs::exists(st) && !fs::is_directory(st)) {
        throw std::invalid_argument(out + " is not a directory (a minari dataset is one)");
      }
      // the folders made here, outermost first
      for (fs::path p : {fs::path(out), fs::path(out) / "data"}) {
        if (fs::exists(p, ec)) continue;
        if (!fs::create_directory(p, ec) || ec) {
          Abandon();
          throw std::runtime_error("cannot create " + p.string() +
                                   (ec ? ": " + ec.message() : std::string()));
        }
        made_.push_back(p);
      }
    }
    try {
      hdf5_ = std::make_unique<AtomicOutputFile>(DatasetHdf5Path(format, out));
      if (format == DatasetFormat::kMinari) {
        json_ =
            std::make_unique<AtomicOutputFile>((fs::path(out) / "data" / "metadata.json").string());
      }
    } catch (...) {
      Abandon();
      throw;
    }
  }
  ~DatasetOutput() { Abandon(); }
  DatasetOutput(const DatasetOutput&) = delete;
  DatasetOutput& operator=(const DatasetOutput&) = delete;

  const std::string& hdf5_temp() const { return hdf5_->temp(); }
  const std::string& hdf5_target() const { return hdf5_->target(); }
  // "" without one
  std::string json_temp() const { return json_ ? json_->temp() : ""; }
  // => every temporary renamed over its target (the HDF5 file last: a reader that finds it
  // finds its metadata)
  void Commit() {
    if (json_) json_->Commit();
    hdf5_->Commit();
    made_.clear();
  }

 private:
  void Abandon() {
    json_.reset();
    hdf5_.reset();
    std::error_code ec;
    for (auto p = made_.rbegin(); p != made_.rend(); ++p) fs::remove(*p, ec);
    made_.clear();
  }
  std::unique_ptr<AtomicOutputFile> hdf5_, json_;
  std::vector<fs::path> made_;
};

// HDF5 1.10 frees a file whose close fails (its last writes: a full disk) yet keeps its id, and
// its at-exit cleanup then crashes on that id (exit 139). Files are closed explicitly here, so
// the at-exit cleanup has nothing to do: it is turned off before HDF5 starts.
const bool kNoHdf5Atexit = [] {
  (void)H5dont_atexit();
  return true;
}();

// a dataset's HDF5 file while it is written into its temporary: Close() reports a failed last
// write as one line; destroyed open (an error on the way), it is abandoned with nothing left
// open in HDF5: the temporary, doomed anyway, is emptied first, which gives back the space the
// close's own writes need (without that, a close on a disk we filled fails too)
class Hdf5Output {
 public:
  // (temporary path, the path errors name) => the file created
  Hdf5Output(const std::string& temp, const std::string& shown)
      : temp_(temp),
        shown_(shown),
        file_(H5Fcreate(temp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
              "create " + shown) {}
  ~Hdf5Output() {
    if (file_.get() < 0) return;
    (void)truncate(temp_.c_str(), 0);
    (void)H5Fflush(file_.get(), H5F_SCOPE_GLOBAL);
    (void)file_.Close();
  }
  Hdf5Output(const Hdf5Output&) = delete;
  Hdf5Output& operator=(const Hdf5Output&) = delete;
  hid_t get() const { return file_.get(); }
  // => flushed and closed; every object in it must be closed already
  void Close() {
    Check(H5Fflush(file_.get(), H5F_SCOPE_GLOBAL), "write " + shown_);
    if (file_.Close() < 0) throw Hdf5Error("close " + shown_);
  }

 private:
  std::string temp_, shown_;
  H5Handle file_;
};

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
    nlohmann::json env_args = {{"env_name", std::string("armenv-") + w.arm->config().task.name},
                               {"type", kRobomimicGymType},
                               {"env_kwargs", kwargs}};
    StringAttribute(data.get(), "env_args", env_args.dump());
    ScalarAttribute<int64_t>(data.get(), "total", H5T_NATIVE_INT64, 0);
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
  const int obs_size = arm.observation_spec().size, nu = arm.action_spec(w.info.action_mode).size;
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
      const GripperJoints gripper = FindGripperJoints(arm);
      const int state_cols = 1 + arm.nq() + arm.mj()->nv;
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
  // last: the digest of everything above, read back as a reader will
  StringAttribute(g.get(), kDigestAttr, GroupDigest(g.get(), false));
  w.written.push_back(e.index);
  w.total_steps += static_cast<int64_t>(t);
}

namespace {

// (file, format, episodes, total steps, dataset directory, the temporary metadata.json,
// metadata) => the totals of a format written: robomimic's data/total and masks, Minari's root
// attributes and metadata.json; then the root digest
void WriteTotals(hid_t file, DatasetFormat format, std::vector<int> episodes, int64_t total_steps,
                 const std::string& out, const std::string& json_path, nlohmann::json metadata) {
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
    WriteTextFile(json_path, metadata.dump(2) + "\n",
                  (fs::path(out) / "data" / "metadata.json").string());
  }
  // last: the root digest, which says the file is complete
  StringAttribute(file, kDigestAttr, GroupDigest(file, true));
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
  WriteTotals(w.file->get(), w.info.format, w.written, w.total_steps, w.info.out,
              w.output->json_temp(), metadata);
  w.bool_type.reset();
  w.file->Close();
  w.output->Commit();
}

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
  if (format == DatasetFormat::kMinari) {
    metadata = nlohmann::json::parse(
        ReadTextFile((fs::path(in[0].path) / "data" / "metadata.json").string()), nullptr, false);
    if (metadata.is_discarded()) {
      throw std::invalid_argument("merge: " + in[0].path + "/data/metadata.json is not JSON");
    }
  }
  // written beside the target and renamed over it at the end: a merge that fails midway leaves
  // the old OUT (or none), never a partial one
  DatasetOutput output(format, out);
  Hdf5Output file(output.hdf5_temp(), path);
  const hid_t first = in[0].file->get();
  CopyAttributes(first, file.get());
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
