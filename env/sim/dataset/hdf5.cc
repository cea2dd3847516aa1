#include "env/sim/dataset/hdf5.h"

#include <cstring>
#include <stdexcept>

namespace armenv::sim::internal {

namespace {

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

}  // namespace

std::runtime_error Hdf5Error(const std::string& what) {
  const std::string reason = Hdf5SystemReason();
  return std::runtime_error("HDF5: cannot " + what + (reason.empty() ? "" : ": " + reason));
}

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

void Dataset(hid_t group, const char* name, hid_t mem_type, hid_t file_type, const void* data,
             const std::vector<hsize_t>& dims, const hsize_t* chunk, int gzip_level) {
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

hid_t MakeBoolType() {
  hid_t t = H5Tenum_create(H5T_NATIVE_INT8);
  if (t < 0) throw std::runtime_error("HDF5: cannot make a bool type");
  int8_t v = 0;
  H5Tenum_insert(t, "FALSE", &v);
  v = 1;
  H5Tenum_insert(t, "TRUE", &v);
  return t;
}

hid_t ReadTypeOf(hid_t file_type) {
  if (H5Tget_class(file_type) == H5T_STRING) return H5Tcopy(file_type);
  return H5Tget_native_type(file_type, H5T_DIR_ASCEND);
}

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

}  // namespace armenv::sim::internal
