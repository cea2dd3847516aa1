#include "base/io/text_io.h"

#include <gtest/gtest.h>

#include <clocale>
#include <cmath>
#include <limits>
#include <random>

namespace armenv {
namespace {

TEST(TextIo, FormatRoundTripsRandomDoubles) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mag(-30, 30);
  for (int i = 0; i < 10000; ++i) {
    double x = std::ldexp(std::uniform_real_distribution<double>(-1, 1)(rng), int(mag(rng)));
    double back = 0;
    ASSERT_TRUE(ParseDouble(FormatDouble(x), &back)) << FormatDouble(x);
    EXPECT_EQ(back, x);
  }
}

TEST(TextIo, FormatIsShortestAndSpellsSpecialValues) {
  EXPECT_EQ(FormatDouble(0.1), "0.1");
  EXPECT_EQ(FormatDouble(-2.0), "-2");
  EXPECT_EQ(FormatDouble(-0.0), "0");
  EXPECT_EQ(FormatDouble(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(FormatDouble(std::nan("")), "nan");
}

TEST(TextIo, IndependentOfCommaDecimalLocale) {
  // de_DE may not be installed; the point is that nothing changes when a locale is set
  const char* old = std::setlocale(LC_NUMERIC, nullptr);
  std::string saved = old ? old : "C";
  std::setlocale(LC_NUMERIC, "de_DE.UTF-8");
  EXPECT_EQ(FormatDouble(1.5), "1.5");
  double v = 0;
  EXPECT_TRUE(ParseDouble("2.25", &v));
  EXPECT_EQ(v, 2.25);
  std::setlocale(LC_NUMERIC, saved.c_str());
}

TEST(TextIo, ParseRejectsJunk) {
  double v = 0;
  EXPECT_FALSE(ParseDouble("", &v));
  EXPECT_FALSE(ParseDouble("1.0x", &v));
  EXPECT_FALSE(ParseDouble("1,5", &v));
  EXPECT_FALSE(ParseDouble("abc", &v));
  EXPECT_TRUE(ParseDouble(" +3 ", &v));
  EXPECT_EQ(v, 3.0);
}

TEST(TextIo, FixedPrintsEveryMagnitudeCorrectly) {
  EXPECT_EQ(FormatFixed(12.6789, 3), "12.679");
  EXPECT_EQ(FormatFixed(-0.0001, 3), "0.000");
  EXPECT_EQ(FormatFixed(-2.5, 1), "-2.5");
  // at 1e62 fixed-point text no longer fits a 64-byte buffer (to_chars reports the overflow):
  // huge values are written in the shortest round-trip form instead, and read back exactly
  for (double huge : {1e62, -3.5e100, 1.7976931348623157e308, 1e15 * 1.5}) {
    const std::string text = FormatFixed(huge, 6);
    double back = 0;
    ASSERT_TRUE(ParseDouble(text, &back)) << text;
    EXPECT_EQ(back, huge) << text;
    EXPECT_LT(text.size(), 30u) << text;
  }
  // up to the switch, fixed-point text with every decimal
  EXPECT_EQ(FormatFixed(1e15, 2), "1000000000000000.00");
  EXPECT_EQ(FormatFixed(std::numeric_limits<double>::infinity(), 3), "inf");
}

TEST(TextIo, ParseListNamesBadToken) {
  std::vector<double> values;
  std::string error;
  ASSERT_TRUE(ParseDoubleList("1, 2,3 4", &values, &error));
  EXPECT_EQ(values, (std::vector<double>{1, 2, 3, 4}));
  EXPECT_FALSE(ParseDoubleList("1,two,3", &values, &error));
  EXPECT_NE(error.find("two"), std::string::npos);
}

}  // namespace
}  // namespace armenv
