// The HDF5 helpers the dataset files share (the implementation of env/sim/dataset.h, not part
// of its API): one-line errors with the system's reason, a handle per HDF5 id, attributes and
// datasets written and read, datasets read in blocks of rows, the digests every episode and file
// carry (digest.cc), and the files a dataset is written through (output.cc).
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/io/output_file.h"
#include "env/sim/dataset.h"

namespace armenv::sim::internal {

// HDF5 files are read in place, never slurped: the input-file rule without its size limit
inline constexpr uint64_t kNoSizeLimit = ~uint64_t{0};
// datasets are read in blocks of rows of at most this many bytes (images can be gigabytes)
inline constexpr size_t kRowBlockBytes = size_t{16} << 20;

// ("cannot " + what) => the error line, with the system's reason when HDF5 has one ("No space
// left on device", "File too large")
std::runtime_error Hdf5Error(const std::string& what);

// one HDF5 handle, closed with the right function
class H5Handle {
 public:
  // (id, its close function, what was tried) => the handle; throws Hdf5Error(what) for id < 0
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

// (HDF5 result, what was tried) => throws Hdf5Error(what) when rc < 0
void Check(herr_t rc, const std::string& what);

// (object, name) => its attribute of that name deleted, when there is one
void DeleteAttribute(hid_t obj, const char* name);
// (object, name, value) => a scalar variable-length UTF-8 string attribute (replacing one)
void StringAttribute(hid_t obj, const char* name, const std::string& value);

// (object, name, HDF5 type, value) => a scalar attribute of that type (replacing one)
template <typename T>
void ScalarAttribute(hid_t obj, const char* name, hid_t type, T value) {
  DeleteAttribute(obj, name);
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "make a scalar space");
  H5Handle attr(H5Acreate2(obj, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                std::string("create attribute ") + name);
  Check(H5Awrite(attr.get(), type, &value), std::string("write attribute ") + name);
}

// (object, name) => its string attribute (fixed or variable length), "" when it has none or
// the attribute is no string
std::string ReadStringAttribute(hid_t obj, const char* name);
// (object, name, fallback) => its integer attribute, `fallback` when it has none
int64_t ReadIntAttribute(hid_t obj, const char* name, int64_t fallback);

// (group, name, memory type, file type, data, dims, chunk (null = contiguous), gzip level
// (-1 = none)) => dataset written
void Dataset(hid_t group, const char* name, hid_t mem_type, hid_t file_type, const void* data,
             const std::vector<hsize_t>& dims, const hsize_t* chunk = nullptr, int gzip_level = -1);

// HDF5's spelling of a boolean that h5py reads as numpy bool (an int8 enum FALSE = 0, TRUE = 1);
// the caller closes it
hid_t MakeBoolType();

// (file type) => the type its values are read in: strings as stored, the rest native; the
// caller closes it
hid_t ReadTypeOf(hid_t file_type);

// (location, path) => its dims, false when no dataset is there
bool DatasetDims(hid_t loc, const std::string& path, std::vector<hsize_t>* dims);

// (dataset, memory type, name, fn(bytes, size, memory space, file space)) => the dataset read
// in blocks of whole rows (its first dimension), at most kRowBlockBytes each, and each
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
  const hsize_t block = std::max<hsize_t>(1, kRowBlockBytes / row);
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

// ---- digests (digest.cc): every episode group carries one over its datasets and attributes,
// the root one over the file's attributes, small datasets and the episodes' digests; the root's
// is written last, so a shard that was never finished has none

inline constexpr char kDigestAttr[] = "digest";

// (group, shallow) => its digest (16 hex digits): whole for an episode; with `shallow` (the
// root) a group that carries a digest counts by that digest alone
std::string GroupDigest(hid_t group, bool shallow);
// (group, what it is, shallow) => "" when its digest attribute matches its contents, else the
// problem
std::string VerifyDigest(hid_t group, const std::string& what, bool shallow);

// ---- the output files of a dataset (output.cc)

// the files a dataset is written through: its HDF5 file (and Minari's metadata.json) as
// temporaries beside their targets, renamed into place together by Commit; the folders made
// for it are removed again when it is abandoned (destroyed uncommitted)
class DatasetOutput {
 public:
  // (format, out) => the temporaries made; throws std::invalid_argument naming `out` when it
  // cannot hold this format's dataset (a device, a FIFO, a directory for a file, a file for
  // Minari's directory), std::runtime_error when a folder or temporary cannot be made
  DatasetOutput(DatasetFormat format, const std::string& out);
  ~DatasetOutput();
  DatasetOutput(const DatasetOutput&) = delete;
  DatasetOutput& operator=(const DatasetOutput&) = delete;

  const std::string& hdf5_temp() const { return hdf5_->temp(); }
  const std::string& hdf5_target() const { return hdf5_->target(); }
  // "" without one
  std::string json_temp() const { return json_ ? json_->temp() : ""; }
  // => every temporary renamed over its target (the HDF5 file last: a reader that finds it
  // finds its metadata)
  void Commit();

 private:
  void Abandon();
  std::unique_ptr<AtomicOutputFile> hdf5_, json_;
  std::vector<std::filesystem::path> made_;
};

// a dataset's HDF5 file while it is written into its temporary: Close() reports a failed last
// write as one line; destroyed open (an error on the way), it is abandoned with nothing left
// open in HDF5: the temporary, doomed anyway, is emptied first, which gives back the space the
// close's own writes need (without that, a close on a disk we filled fails too)
class Hdf5Output {
 public:
  // (temporary path, the path errors name) => the file created
  Hdf5Output(const std::string& temp, const std::string& shown);
  ~Hdf5Output();
  Hdf5Output(const Hdf5Output&) = delete;
  Hdf5Output& operator=(const Hdf5Output&) = delete;
  hid_t get() const { return file_.get(); }
  // => flushed and closed; every object in it must be closed already
  void Close();

 private:
  std::string temp_, shown_;
  H5Handle file_;
};

}  // namespace armenv::sim::internal
