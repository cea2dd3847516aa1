#include "env/net/wire.h"

#include <armenv_msgs/announce_t.hpp>
#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/image_reply_t.hpp>
#include <armenv_msgs/image_request_t.hpp>
#include <armenv_msgs/joint_state_t.hpp>
#include <armenv_msgs/observe_request_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/spec_reply_t.hpp>
#include <armenv_msgs/spec_request_t.hpp>
#include <armenv_msgs/status_reply_t.hpp>
#include <armenv_msgs/status_request_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace armenv::net {
namespace {

// a field as written in the schema tables below: dimensions by field name
struct FieldText {
  const char* name;
  FieldKind kind;
  const char* dim0 = nullptr;
  const char* dim1 = nullptr;
};

constexpr FieldKind kI8 = FieldKind::kInt8;
constexpr FieldKind kI32 = FieldKind::kInt32;
constexpr FieldKind kI64 = FieldKind::kInt64;
constexpr FieldKind kF64 = FieldKind::kDouble;
constexpr FieldKind kStr = FieldKind::kString;

// (type name, fingerprint, fields with named dimensions) => schema with resolved indices.
// Throws std::logic_error when a dimension names no earlier int32 field (a table typo).
MessageSchema BuildSchema(const char* type_name, int64_t fingerprint,
                          const std::vector<FieldText>& fields) {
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

const MessageSchema& SpecRequestSchema() {
  static const MessageSchema s =
      BuildSchema("spec_request_t", armenv_msgs::spec_request_t::getHash(),
                  {{"utime", kI64},
                   {"client_id", kI64},
                   {"request_id", kI64},
                   {"protocol_version", kI32},
                   {"incarnation_id", kI64}});
  return s;
}

const MessageSchema& SpecReplySchema() {
  static const MessageSchema s = BuildSchema("spec_reply_t", armenv_msgs::spec_reply_t::getHash(),
                                             {{"utime", kI64},
                                              {"client_id", kI64},
                                              {"request_id", kI64},
                                              {"status", kI8},
                                              {"message", kStr},
                                              {"protocol_version", kI32},
                                              {"server_name", kStr},
                                              {"spec_hash", kI64},
                                              {"model_name", kStr},
                                              {"task", kStr},
                                              {"num_envs", kI32},
                                              {"max_envs_per_request", kI32},
                                              {"physics_timestep", kF64},
                                              {"control_timestep", kF64},
                                              {"max_episode_steps", kI32},
                                              {"num_joints", kI32},
                                              {"joint_names", kStr, "num_joints"},
                                              {"position_limited", kI8, "num_joints"},
                                              {"position_lower", kF64, "num_joints"},
                                              {"position_upper", kF64, "num_joints"},
                                              {"velocity_limit", kF64, "num_joints"},
                                              {"effort_limit", kF64, "num_joints"},
                                              {"num_modes", kI32},
                                              {"mode_ids", kI8, "num_modes"},
                                              {"mode_names", kStr, "num_modes"},
                                              {"mode_action_dims", kI32, "num_modes"},
                                              {"mode_units", kStr, "num_modes"},
                                              {"num_action_bounds", kI32},
                                              {"action_low", kF64, "num_action_bounds"},
                                              {"action_high", kF64, "num_action_bounds"},
                                              {"ee_step", kF64},
                                              {"ee_rot_step", kF64},
                                              // fixed [3] arrays: three doubles each
                                              {"workspace_low[0]", kF64},
                                              {"workspace_low[1]", kF64},
                                              {"workspace_low[2]", kF64},
                                              {"workspace_high[0]", kF64},
                                              {"workspace_high[1]", kF64},
                                              {"workspace_high[2]", kF64},
                                              {"obs_dim", kI32},
                                              {"num_obs_fields", kI32},
                                              {"obs_field_names", kStr, "num_obs_fields"},
                                              {"obs_field_offsets", kI32, "num_obs_fields"},
                                              {"obs_field_sizes", kI32, "num_obs_fields"},
                                              {"obs_low", kF64, "obs_dim"},
                                              {"obs_high", kF64, "obs_dim"},
                                              {"num_reset_options", kI32},
                                              {"reset_option_names", kStr, "num_reset_options"},
                                              {"image_width", kI32},
                                              {"image_height", kI32},
                                              {"camera", kStr},
                                              {"incarnation_id", kI64},
                                              {"reset_option_low", kF64, "num_reset_options"},
                                              {"reset_option_high", kF64, "num_reset_options"},
                                              {"goal_achieved_field", kStr},
                                              {"goal_desired_field", kStr},
                                              {"goal_reward", kStr},
                                              {"goal_threshold", kF64},
                                              {"goal_terminates", kI8}});
  return s;
}

const MessageSchema& ResetRequestSchema() {
  static const MessageSchema s =
      BuildSchema("reset_request_t", armenv_msgs::reset_request_t::getHash(),
                  {{"utime", kI64},
                   {"client_id", kI64},
                   {"request_id", kI64},
                   {"num_envs", kI32},
                   {"env_ids", kI32, "num_envs"},
                   {"num_seeds", kI32},
                   {"seeds", kI64, "num_seeds"},
                   {"num_options", kI32},
                   {"option_names", kStr, "num_options"},
                   {"option_values", kF64, "num_options"},
                   {"incarnation_id", kI64}});
  return s;
}

const MessageSchema& StepRequestSchema() {
  static const MessageSchema s =
      BuildSchema("step_request_t", armenv_msgs::step_request_t::getHash(),
                  {{"utime", kI64},
                   {"client_id", kI64},
                   {"request_id", kI64},
                   {"mode", kI8},
                   {"num_envs", kI32},
                   {"action_dim", kI32},
                   {"env_ids", kI32, "num_envs"},
                   {"actions", kF64, "num_envs", "action_dim"},
                   {"incarnation_id", kI64}});
  return s;
}

const MessageSchema& ObserveRequestSchema() {
  static const MessageSchema s =
      BuildSchema("observe_request_t", armenv_msgs::observe_request_t::getHash(),
                  {{"utime", kI64},
                   {"client_id", kI64},
                   {"request_id", kI64},
                   {"num_envs", kI32},
                   {"env_ids", kI32, "num_envs"},
                   {"incarnation_id", kI64}});
  return s;
}

const MessageSchema& BatchReplySchema() {
  static const MessageSchema s = BuildSchema("batch_reply_t", armenv_msgs::batch_reply_t::getHash(),
                                             {{"utime", kI64},
                                              {"client_id", kI64},
                                              {"request_id", kI64},
                                              {"kind", kI8},
                                              {"status", kI8},
                                              {"message", kStr},
                                              {"num_envs", kI32},
                                              {"obs_dim", kI32},
                                              {"env_ids", kI32, "num_envs"},
                                              {"observation", kF64, "num_envs", "obs_dim"},
                                              {"reward", kF64, "num_envs"},
                                              {"terminated", kI8, "num_envs"},
                                              {"truncated", kI8, "num_envs"},
                                              {"diverged", kI8, "num_envs"},
                                              {"step_type", kI8, "num_envs"},
                                              {"discount", kF64, "num_envs"},
                                              {"episode_step", kI32, "num_envs"},
                                              {"incarnation_id", kI64},
                                              {"spec_hash", kI64},
                                              {"action_clipped", kI8, "num_envs"},
                                              {"success", kI8, "num_envs"}});
  return s;
}

const MessageSchema& ImageRequestSchema() {
  static const MessageSchema s =
      BuildSchema("image_request_t", armenv_msgs::image_request_t::getHash(),
                  {{"utime", kI64},
                   {"client_id", kI64},
                   {"request_id", kI64},
                   {"env_id", kI32},
                   {"incarnation_id", kI64}});
  return s;
}

const MessageSchema& ImageReplySchema() {
  static const MessageSchema s = BuildSchema("image_reply_t", armenv_msgs::image_reply_t::getHash(),
                                             {{"utime", kI64},
                                              {"client_id", kI64},
                                              {"request_id", kI64},
                                              {"status", kI8},
                                              {"message", kStr},
                                              {"env_id", kI32},
                                              {"episode_step", kI32},
                                              {"sim_time", kF64},
                                              {"width", kI32},
                                              {"height", kI32},
                                              {"channels", kI32},
                                              {"num_bytes", kI32},
                                              {"pixels", kI8, "num_bytes"},
                                              {"incarnation_id", kI64},
                                              {"spec_hash", kI64}});
  return s;
}

const MessageSchema& StatusRequestSchema() {
  static const MessageSchema s = BuildSchema(
      "status_request_t", armenv_msgs::status_request_t::getHash(),
      {{"utime", kI64}, {"client_id", kI64}, {"request_id", kI64}, {"incarnation_id", kI64}});
  return s;
}

const MessageSchema& StatusReplySchema() {
  static const MessageSchema s =
      BuildSchema("status_reply_t", armenv_msgs::status_reply_t::getHash(),
                  {{"utime", kI64},       {"client_id", kI64},       {"request_id", kI64},
                   {"status", kI8},       {"message", kStr},         {"server_name", kStr},
                   {"uptime_s", kF64},    {"num_envs", kI32},        {"num_clients", kI32},
                   {"requests", kI64},    {"replies", kI64},         {"errors", kI64},
                   {"dropped", kI64},     {"duplicates", kI64},      {"stale", kI64},
                   {"env_steps", kI64},   {"env_resets", kI64},      {"incarnation_id", kI64},
                   {"spec_hash", kI64},   {"unauthenticated", kI64}, {"sessions_refused", kI64},
                   {"socket_drops", kI64}});
  return s;
}

const MessageSchema& JointStateSchema() {
  static const MessageSchema s = BuildSchema("joint_state_t", armenv_msgs::joint_state_t::getHash(),
                                             {{"utime", kI64},
                                              {"server_name", kStr},
                                              {"num_envs", kI32},
                                              {"num_joints", kI32},
                                              {"joint_names", kStr, "num_joints"},
                                              {"env_ids", kI32, "num_envs"},
                                              {"sim_time", kF64, "num_envs"},
                                              {"position", kF64, "num_envs", "num_joints"},
                                              {"velocity", kF64, "num_envs", "num_joints"},
                                              {"effort", kF64, "num_envs", "num_joints"}});
  return s;
}

const MessageSchema& AnnounceSchema() {
  static const MessageSchema s = BuildSchema("announce_t", armenv_msgs::announce_t::getHash(),
                                             {{"utime", kI64},
                                              {"server_name", kStr},
                                              {"channel_prefix", kStr},
                                              {"protocol_version", kI32},
                                              {"spec_hash", kI64},
                                              {"num_envs", kI32},
                                              {"num_clients", kI32},
                                              {"load", kF64},
                                              {"requests", kI64},
                                              {"uptime_s", kF64},
                                              {"incarnation_id", kI64}});
  return s;
}

std::vector<const MessageSchema*> AllSchemas() {
  return {&SpecRequestSchema(),   &SpecReplySchema(),      &ResetRequestSchema(),
          &StepRequestSchema(),   &ObserveRequestSchema(), &BatchReplySchema(),
          &StatusRequestSchema(), &StatusReplySchema(),    &JointStateSchema(),
          &AnnounceSchema(),      &ImageRequestSchema(),   &ImageReplySchema()};
}

}  // namespace armenv::net
