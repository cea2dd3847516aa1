#include "env/net/wire.h"

#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace armenv::net {
namespace {

int ElementBytes(FieldKind kind) {
  switch (kind) {
    case FieldKind::kInt8:
      return 1;
    case FieldKind::kInt16:
      return 2;
    case FieldKind::kInt32:
    case FieldKind::kFloat:
      return 4;
    case FieldKind::kInt64:
    case FieldKind::kDouble:
      return 8;
    case FieldKind::kString:
      return 0;
  }
  return 0;
}

int32_t ReadInt32BigEndian(const uint8_t* data, int64_t offset) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = (v << 8) | data[offset + i];
  return static_cast<int32_t>(v);
}

}  // namespace

MessageSchema BuildSchema(const char* type_name, int64_t fingerprint, int64_t lcm_gen_hash,
                          const std::vector<FieldText>& fields) {
  if (fingerprint != lcm_gen_hash) {
    throw std::logic_error(std::string(type_name) +
                           ": lcm_schema_gen's fingerprint disagrees with lcm-gen's getHash()");
  }
  MessageSchema schema{type_name, fingerprint, {}};
  auto resolve = [&](const char* dim) {
    if (dim == nullptr) return -1;
    for (size_t i = 0; i < schema.fields.size(); ++i) {
      if (std::string(schema.fields[i].name) == dim && schema.fields[i].kind == kI32 &&
          schema.fields[i].dim0 < 0) {
        return static_cast<int>(i);
      }
    }
    throw std::logic_error(std::string(type_name) + ": dimension '" + dim +
                           "' is not an earlier int32 field");
  };
  for (const FieldText& f : fields) {
    schema.fields.push_back({f.name, f.kind, resolve(f.dim0), resolve(f.dim1)});
  }
  return schema;
}

int64_t ReadInt64BigEndian(const uint8_t* data, int64_t offset) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | data[offset + i];
  return static_cast<int64_t>(v);
}

const char* WireErrorName(WireError error) {
  switch (error) {
    case WireError::kNone:
      return "ok";
    case WireError::kTooShort:
      return "shorter than a fingerprint";
    case WireError::kTooLarge:
      return "larger than the message limit";
    case WireError::kFingerprint:
      return "wrong fingerprint";
    case WireError::kTruncated:
      return "truncated";
    case WireError::kBadLength:
      return "bad array length";
    case WireError::kBadString:
      return "bad string length";
    case WireError::kTrailingBytes:
      return "trailing bytes";
  }
  return "unknown";
}

WireError ValidateMessage(const MessageSchema& schema, const uint8_t* data, int64_t size) {
  if (size < 8) return WireError::kTooShort;
  if (size > kMaxMessageBytes) return WireError::kTooLarge;
  if (ReadInt64BigEndian(data, 0) != schema.fingerprint) return WireError::kFingerprint;
  // walk the fields; every count and offset is 64-bit and checked before it is used
  std::vector<int64_t> scalar(schema.fields.size(), 0);
  int64_t pos = 8;
  for (size_t i = 0; i < schema.fields.size(); ++i) {
    const FieldDesc& f = schema.fields[i];
    // each dimension alone is bounded too: decode() allocates the outer vector of a 2-D array
    // even when the inner dimension is 0, so [2^31-1][0] would allocate gigabytes
    int64_t count = 1;
    for (int dim : {f.dim0, f.dim1}) {
      if (dim < 0) continue;
      if (scalar[dim] < 0 || scalar[dim] > kMaxMessageBytes) return WireError::kBadLength;
      count *= scalar[dim];
    }
    if (f.kind == FieldKind::kString) {
      for (int64_t k = 0; k < count; ++k) {
        if (size - pos < 4) return WireError::kTruncated;
        const int64_t len = ReadInt32BigEndian(data, pos);
        pos += 4;
        if (len < 1 || len > size - pos) return WireError::kBadString;
        if (data[pos + len - 1] != 0) return WireError::kBadString;
        pos += len;
      }
      continue;
    }
    const int64_t bytes = count * ElementBytes(f.kind);
    if (bytes > size - pos) return WireError::kTruncated;
    // remember scalar int32 values: later arrays are sized by them
    // (a negative one is only an error when an array uses it: the check above fires then)
    if (f.dim0 < 0 && f.kind == FieldKind::kInt32) scalar[i] = ReadInt32BigEndian(data, pos);
    pos += bytes;
  }
  if (pos != size) return WireError::kTrailingBytes;
  return WireError::kNone;
}

namespace {

// one field of a message as text, element by element, and its second dimension (0 for 1-D)
struct FieldValues {
  std::vector<std::string> values;
  int64_t inner = 0;
};

// (schema, validated bytes) => every field's elements as text
std::vector<FieldValues> FieldTexts(const MessageSchema& schema, const uint8_t* data,
                                    int64_t size) {
  if (ValidateMessage(schema, data, size) != WireError::kNone) {
    throw std::invalid_argument(std::string("DescribeDifferences: not a valid ") +
                                schema.type_name);
  }
  std::vector<FieldValues> out(schema.fields.size());
  std::vector<int64_t> scalar(schema.fields.size(), 0);
  int64_t pos = 8;
  for (size_t i = 0; i < schema.fields.size(); ++i) {
    const FieldDesc& f = schema.fields[i];
    int64_t count = 1;
    if (f.dim0 >= 0) count *= scalar[f.dim0];
    if (f.dim1 >= 0) {
      count *= scalar[f.dim1];
      out[i].inner = scalar[f.dim1];
    }
    for (int64_t k = 0; k < count; ++k) {
      char text[40];
      switch (f.kind) {
        case FieldKind::kString: {
          const int64_t len = ReadInt32BigEndian(data, pos);
          out[i].values.push_back(
              "'" + std::string(reinterpret_cast<const char*>(data + pos + 4), len - 1) + "'");
          pos += 4 + len;
          continue;
        }
        case FieldKind::kInt8:
          std::snprintf(text, sizeof(text), "%d", static_cast<int8_t>(data[pos]));
          break;
        case FieldKind::kInt16:
          std::snprintf(text, sizeof(text), "%d",
                        static_cast<int16_t>((data[pos] << 8) | data[pos + 1]));
          break;
        case FieldKind::kInt32:
          std::snprintf(text, sizeof(text), "%d", ReadInt32BigEndian(data, pos));
          break;
        case FieldKind::kInt64:
          std::snprintf(text, sizeof(text), "%lld",
                        static_cast<long long>(ReadInt64BigEndian(data, pos)));
          break;
        case FieldKind::kFloat: {
          const uint32_t bits = static_cast<uint32_t>(ReadInt32BigEndian(data, pos));
          float v = 0;
          std::memcpy(&v, &bits, sizeof(v));
          std::snprintf(text, sizeof(text), "%.9g", v);
          break;
        }
        case FieldKind::kDouble: {
          const uint64_t bits = static_cast<uint64_t>(ReadInt64BigEndian(data, pos));
          double v = 0;
          std::memcpy(&v, &bits, sizeof(v));
          std::snprintf(text, sizeof(text), "%.17g", v);
          break;
        }
      }
      out[i].values.push_back(text);
      pos += ElementBytes(f.kind);
    }
    if (f.dim0 < 0 && f.kind == FieldKind::kInt32) scalar[i] = ReadInt32BigEndian(data, pos - 4);
  }
  return out;
}

}  // namespace

std::string DescribeDifferences(const MessageSchema& schema, const std::vector<uint8_t>& a,
                                const std::vector<uint8_t>& b, int max_fields) {
  const std::vector<FieldValues> fa = FieldTexts(schema, a.data(), static_cast<int64_t>(a.size()));
  const std::vector<FieldValues> fb = FieldTexts(schema, b.data(), static_cast<int64_t>(b.size()));
  std::string out;
  int named = 0;
  for (size_t i = 0; i < schema.fields.size() && named < max_fields; ++i) {
    const FieldDesc& f = schema.fields[i];
    const std::vector<std::string>& va = fa[i].values;
    const std::vector<std::string>& vb = fb[i].values;
    if (va == vb) continue;
    std::string what = f.name;
    if (va.size() != vb.size()) {
      what += ": " + std::to_string(va.size()) + " values vs " + std::to_string(vb.size());
    } else {
      size_t k = 0;
      while (va[k] == vb[k]) ++k;
      if (f.dim0 >= 0 && fa[i].inner > 0) {
        const int64_t inner = fa[i].inner;
        what += "[" + std::to_string(k / inner) + "][" + std::to_string(k % inner) + "]";
      } else if (f.dim0 >= 0) {
        what += "[" + std::to_string(k) + "]";
      }
      what += ": " + va[k] + " vs " + vb[k];
    }
    out += (out.empty() ? "" : "; ") + what;
    ++named;
  }
  return out;
}

}  // namespace armenv::net
