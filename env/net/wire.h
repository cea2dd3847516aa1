// Raw-bytes validation of armenv's LCM messages, before any generated decode() runs.
//
// LCM 1.3.1's generated decode() trusts the lengths it reads: an array length of 2^28 overflows
// its 32-bit bounds check and segfaults, a negative one throws std::length_error, a string
// length of 0 reads before the buffer. Every message armenv receives is first walked here with
// 64-bit arithmetic against its schema; only bytes that pass are handed to decode(). The schemas
// are generated at build time from lcm_types/*.lcm by lcm_types/lcm_schema_gen.py (included at
// the end of this header), their fingerprints checked against lcm-gen's getHash(); a test checks
// that they accept random messages encoded by lcm-gen's own code and refuse every truncation.
#pragma once

#include <armenv_msgs/spec_reply_t.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/vocab/fnv1a.h"

namespace armenv::net {

// LCM's UDP multicast fragments messages above 64 KB and fragments get lost; everything armenv
// sends or accepts stays under this (the channel name and LCM's header fit in the rest).
inline constexpr int kMaxMessageBytes = 60000;

// the protocol version carried in spec_reply_t and announce_t
// (2: camera images, image_request_t / image_reply_t and the spec's image fields; 3: the server's
// incarnation id and spec hash in every reply, the addressed incarnation in every request,
// reset option ranges in the spec, optional HMAC trailers, the normalized action modes and
// action_clipped; 4: every mode with its own action length, unit and bounds, the Cartesian
// modes, ee_step, ee_rot_step and the workspace box; 5: a goal task's goal fields, reward kind,
// threshold and termination in the spec, every result's success; 6: the env's spec as one
// self-describing document, spec_reply_t.spec, env/net/spec_document.h, reset options with units;
// a protocol-5 client is answered in its own layout, spec_reply_v5_t); spec_reply_t.lcm's
// PROTOCOL_VERSION constant
inline constexpr int32_t kProtocolVersion = armenv_msgs::spec_reply_t::PROTOCOL_VERSION;

enum class FieldKind { kInt8, kInt16, kInt32, kInt64, kFloat, kDouble, kString };

// one field of a message: a scalar, or an array whose lengths are earlier int32 fields
struct FieldDesc {
  const char* name;
  FieldKind kind;
  int dim0 = -1;  // index of the field holding the first dimension, -1 for a scalar
  int dim1 = -1;  // index of the field holding the second dimension, -1 for 1-D
};

struct MessageSchema {
  const char* type_name;
  int64_t fingerprint;  // the 8 bytes every encoding starts with (lcm-gen's getHash())
  std::vector<FieldDesc> fields;
};

// a field as the generated schema tables write it: dimensions by field name
struct FieldText {
  const char* name;
  FieldKind kind;
  const char* dim0 = nullptr;
  const char* dim1 = nullptr;
};
inline constexpr FieldKind kI8 = FieldKind::kInt8;
inline constexpr FieldKind kI16 = FieldKind::kInt16;
inline constexpr FieldKind kI32 = FieldKind::kInt32;
inline constexpr FieldKind kI64 = FieldKind::kInt64;
inline constexpr FieldKind kF32 = FieldKind::kFloat;
inline constexpr FieldKind kF64 = FieldKind::kDouble;
inline constexpr FieldKind kStr = FieldKind::kString;

// (type name, fingerprint computed from the .lcm file, lcm-gen's getHash(), fields with named
// dimensions) => schema with resolved indices. Throws std::logic_error when the two
// fingerprints differ or a dimension names no earlier int32 field. Called by the generated
// <Type>Schema() functions (armenv_msgs/wire_schemas.h, included below).
MessageSchema BuildSchema(const char* type_name, int64_t fingerprint, int64_t lcm_gen_hash,
                          const std::vector<FieldText>& fields);

// why a message was refused
enum class WireError {
  kNone = 0,
  kTooShort,       // fewer bytes than a fingerprint
  kTooLarge,       // more than kMaxMessageBytes
  kFingerprint,    // first 8 bytes are not the type's fingerprint
  kTruncated,      // a field runs past the end
  kBadLength,      // an array length is negative or longer than any message
  kBadString,      // a string length < 1, past the end, or not NUL-terminated
  kTrailingBytes,  // bytes left after the last field
};
const char* WireErrorName(WireError error);

// (schema, bytes) => kNone when every length is sane and the fields consume exactly `size`
// bytes, so that the generated decode() is safe to run; otherwise the first problem found.
// Never reads outside [data, data + size).
[[nodiscard]] WireError ValidateMessage(const MessageSchema& schema, const uint8_t* data,
                                        int64_t size);

// (schema, two encodings of its type that pass ValidateMessage, most fields to name) => "" when
// they are equal, else their first differing fields in schema order, "name: A vs B" for a
// scalar, "name[i]: A vs B" (or "name[i][j]") for the first differing element of an array,
// "name: N values vs M" for arrays of other lengths, joined by "; ". Throws
// std::invalid_argument for bytes that fail ValidateMessage.
std::string DescribeDifferences(const MessageSchema& schema, const std::vector<uint8_t>& a,
                                const std::vector<uint8_t>& b, int max_fields = 3);

// (bytes) => the big-endian int64 at `offset`; the caller checks the size first
int64_t ReadInt64BigEndian(const uint8_t* data, int64_t offset);

// (bytes) => 64-bit FNV-1a digest: base/vocab's Fnv1a64
using armenv::Fnv1a64;

// generated-type helpers: (message) => its encoding. Throws std::length_error when the
// encoding would exceed kMaxMessageBytes (the caller splits the batch instead).
template <typename Msg>
std::vector<uint8_t> Encode(const Msg& msg) {
  const int size = msg.getEncodedSize();
  if (size > kMaxMessageBytes) {
    throw std::length_error(std::string(Msg::getTypeName()) + " of " + std::to_string(size) +
                            " bytes exceeds the " + std::to_string(kMaxMessageBytes) +
                            "-byte message limit");
  }
  std::vector<uint8_t> bytes(size);
  if (msg.encode(bytes.data(), 0, size) != size) {
    throw std::length_error(std::string("cannot encode ") + Msg::getTypeName());
  }
  return bytes;
}

// (schema, bytes) => decoded message, after ValidateMessage. Returns the wire error (kNone on
// success); the message is untouched unless it succeeds.
template <typename Msg>
[[nodiscard]] WireError SafeDecode(const MessageSchema& schema, const uint8_t* data, int64_t size,
                                   Msg* msg) {
  WireError error = ValidateMessage(schema, data, size);
  if (error != WireError::kNone) return error;
  if (msg->decode(data, 0, static_cast<int>(size)) != size) return WireError::kTruncated;
  return WireError::kNone;
}

}  // namespace armenv::net

// the generated schema of each armenv_msgs type: SpecRequestSchema(), SpecReplySchema(), ...
// (spec_reply_t => SpecReplySchema) and AllSchemas()
#include <armenv_msgs/wire_schemas.h>
