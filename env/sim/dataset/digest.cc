// The digests of a dataset (env/sim/dataset.h): a 64-bit FNV-1a over a group's attributes and
// its links in name order, datasets by type, shape and values, read in blocks of rows.
#include <cstdio>
#include <stdexcept>

#include "base/vocab/fnv1a.h"
#include "env/sim/dataset/hdf5.h"

namespace armenv::sim::internal {

namespace {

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

}  // namespace

std::string GroupDigest(hid_t group, bool shallow) {
  Digest d;
  DigestGroup(group, &d, shallow);
  return d.Hex();
}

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

}  // namespace armenv::sim::internal
