#include "mjcf/text_io.h"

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
