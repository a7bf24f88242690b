#include "kinefit/common/text.h"

#include <gtest/gtest.h>

#include <cmath>

namespace kinefit {
namespace {

TEST(ParseDouble, AcceptsNumbersAndRejectsGarbage) {
  EXPECT_DOUBLE_EQ(*ParseDouble("1.5"), 1.5);
  EXPECT_DOUBLE_EQ(*ParseDouble(" -2e-3 "), -2e-3);
  EXPECT_DOUBLE_EQ(*ParseDouble("+4"), 4.0);
  EXPECT_TRUE(std::isnan(*ParseDouble("nan")));
  EXPECT_FALSE(ParseDouble("1.5x").has_value());
  EXPECT_FALSE(ParseDouble("").has_value());
  EXPECT_FALSE(ParseDouble("abc").has_value());
}

TEST(Split, AnyDropsEmptyEachKeepsThem) {
  EXPECT_EQ(SplitAny("a \t b  c", " \t").size(), 3u);
  const auto fields = SplitEach("a\t\tb", '\t');
  ASSERT_EQ(fields.size(), 3u);
  EXPECT_EQ(fields[1], "");
}

TEST(CloseMatches, FindsTypos) {
  const std::vector<std::string> names{"LThigh1", "LThigh2", "RFoot1", "Pelvis1"};
  const auto m = CloseMatches("LThig1", names);
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(m[0], "LThigh1");
  EXPECT_TRUE(CloseMatches("Completely", names).empty());
}

}  // namespace
}  // namespace kinefit
