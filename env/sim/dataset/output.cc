// The files a dataset is written through (env/sim/dataset/hdf5.h): temporaries beside their
// targets, renamed into place together, and the HDF5 file among them, closed explicitly.
#include <unistd.h>

#include <stdexcept>
#include <system_error>

#include "env/sim/dataset/hdf5.h"

namespace armenv::sim::internal {

namespace fs = std::filesystem;

namespace {

// HDF5 1.10 frees a file whose close fails (its last writes: a full disk) yet keeps its id, and
// its at-exit cleanup then crashes on that id (exit 139). Files are closed explicitly here, so
// the at-exit cleanup has nothing to do: it is turned off before HDF5 starts.
const bool kNoHdf5Atexit = [] {
  (void)H5dont_atexit();
  return true;
}();

}  // namespace

DatasetOutput::DatasetOutput(DatasetFormat format, const std::string& out) {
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

DatasetOutput::~DatasetOutput() { Abandon(); }

void DatasetOutput::Commit() {
  if (json_) json_->Commit();
  hdf5_->Commit();
  made_.clear();
}

void DatasetOutput::Abandon() {
  json_.reset();
  hdf5_.reset();
  std::error_code ec;
  for (auto p = made_.rbegin(); p != made_.rend(); ++p) fs::remove(*p, ec);
  made_.clear();
}

Hdf5Output::Hdf5Output(const std::string& temp, const std::string& shown)
    : temp_(temp),
      shown_(shown),
      file_(H5Fcreate(temp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
            "create " + shown) {}

Hdf5Output::~Hdf5Output() {
  if (file_.get() < 0) return;
  (void)truncate(temp_.c_str(), 0);
  (void)H5Fflush(file_.get(), H5F_SCOPE_GLOBAL);
  (void)file_.Close();
}

void Hdf5Output::Close() {
  Check(H5Fflush(file_.get(), H5F_SCOPE_GLOBAL), "write " + shown_);
  if (file_.Close() < 0) throw Hdf5Error("close " + shown_);
}

}  // namespace armenv::sim::internal
