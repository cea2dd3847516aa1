// The raw-bytes validator's schemas are generated from the .lcm files alone: a test-only type
// (tests/testdata/wire_probe_t.lcm, every kind of member) gets its schema from the same
// generator as armenv_msgs, and lcm-gen's encodings of it pass while every truncation, extra
// byte and hostile length fails, with no table written by hand. lcm_schema_gen's fingerprint is
// checked against lcm-gen's getHash() on first use (BuildSchema throws otherwise).
#include <gtest/gtest.h>
#include <armenv_test_msgs/wire_probe_t.hpp>

#include <random>
#include <string>
#include <vector>

#include "env/net/wire.h"
// after wire.h: the generated ProbeSchemas(), WireProbeSchema()
#include <armenv_test_msgs/wire_schemas.h>

namespace armenv::net {
namespace {

constexpr int kMessages = 30;

armenv_test_msgs::wire_probe_t RandomProbe(std::mt19937_64* rng) {
  auto len = [&] { return static_cast<int>((*rng)() % 4); };
  auto d = [&] { return std::uniform_real_distribution<double>(-5, 5)(*rng); };
  auto text = [&] { return std::string((*rng)() % 5, 'a' + static_cast<char>((*rng)() % 26)); };
  armenv_test_msgs::wire_probe_t m;
  m.utime = static_cast<int64_t>((*rng)());
  m.flag = static_cast<int8_t>((*rng)());
  m.raw = static_cast<uint8_t>((*rng)());
  m.yes = static_cast<int8_t>((*rng)() & 1);
  m.small = static_cast<int16_t>((*rng)());
  m.single = static_cast<float>(d());
  m.rows = len();
  m.cols = len();
  m.grid.assign(m.rows, std::vector<double>(m.cols));
  for (auto& row : m.grid) {
    for (double& x : row) x = d();
  }
  for (int r = 0; r < m.rows; ++r) m.names.push_back(text());
  for (double& x : m.fixed) x = d();
  for (int c = 0; c < m.cols; ++c) m.shorts.push_back(static_cast<int16_t>((*rng)()));
  for (int r = 0; r < m.rows; ++r) m.floats.push_back(static_cast<float>(d()));
  for (int c = 0; c < m.cols; ++c) m.stamps.push_back(static_cast<int64_t>((*rng)()));
  m.tail = text();
  return m;
}

TEST(NetWireGenerated, TheSchemaIsTheLcmFilesMembersInOrder) {
  ASSERT_EQ(ProbeSchemas().size(), 1u);
  const MessageSchema& s = WireProbeSchema();
  EXPECT_EQ(std::string(s.type_name), "wire_probe_t");
  EXPECT_EQ(s.fingerprint, armenv_test_msgs::wire_probe_t::getHash());
  std::vector<std::string> names;
  for (const FieldDesc& f : s.fields) names.push_back(f.name);
  EXPECT_EQ(names,
            (std::vector<std::string>{"utime", "flag", "raw", "yes", "small", "single", "rows",
                                      "cols", "grid", "names", "fixed[0]", "fixed[1]", "fixed[2]",
                                      "shorts", "floats", "stamps", "tail"}));
  // the 2-D array is sized by rows and cols
  EXPECT_EQ(s.fields[8].dim0, 6);
  EXPECT_EQ(s.fields[8].dim1, 7);
}

TEST(NetWireGenerated, LcmGenEncodingsPassAndEveryDamageFails) {
  std::mt19937_64 rng(7);
  const MessageSchema& schema = WireProbeSchema();
  for (int k = 0; k < kMessages; ++k) {
    const armenv_test_msgs::wire_probe_t m = RandomProbe(&rng);
    std::vector<uint8_t> bytes(m.getEncodedSize());
    ASSERT_EQ(m.encode(bytes.data(), 0, static_cast<int>(bytes.size())),
              static_cast<int>(bytes.size()));
    ASSERT_EQ(ValidateMessage(schema, bytes.data(), bytes.size()), WireError::kNone);
    armenv_test_msgs::wire_probe_t back;
    ASSERT_EQ(SafeDecode(schema, bytes.data(), bytes.size(), &back), WireError::kNone);
    EXPECT_EQ(back.grid, m.grid);
    EXPECT_EQ(back.tail, m.tail);
    for (size_t n = 0; n < bytes.size(); ++n) {
      EXPECT_NE(ValidateMessage(schema, bytes.data(), n), WireError::kNone) << "prefix " << n;
    }
    std::vector<uint8_t> longer = bytes;
    longer.push_back(0);
    EXPECT_EQ(ValidateMessage(schema, longer.data(), longer.size()), WireError::kTrailingBytes);
    // a hostile row count (the int32 after utime, flag, raw, yes, small, single)
    std::vector<uint8_t> hostile = bytes;
    const size_t rows_at = 8 + 8 + 1 + 1 + 1 + 2 + 4;
    hostile[rows_at] = 0x7f;
    EXPECT_NE(ValidateMessage(schema, hostile.data(), hostile.size()), WireError::kNone);
    // every armenv_msgs schema refuses it on the fingerprint
    for (const MessageSchema* other : AllSchemas()) {
      EXPECT_EQ(ValidateMessage(*other, bytes.data(), bytes.size()), WireError::kFingerprint);
    }
  }
}

}  // namespace
}  // namespace armenv::net
