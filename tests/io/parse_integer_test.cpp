// io::parse_whole_number, the integer parser of --runs, --shard, BREAKUP_INJECT_FAULTS and the journal: the
// digits must be the whole text; a sign, spaces, other characters and values beyond the type are refused.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "io/parse_integer.hpp"

namespace breakup::io {
namespace {

TEST(ParseWholeNumber, AcceptsDecimalDigitsUpToTheTypesMaximum) {
  EXPECT_EQ(parse_whole_number<std::uint64_t>("0"), std::uint64_t{0});
  EXPECT_EQ(parse_whole_number<std::uint64_t>("12"), std::uint64_t{12});
  EXPECT_EQ(parse_whole_number<std::uint64_t>("007"), std::uint64_t{7});
  EXPECT_EQ(parse_whole_number<std::uint64_t>("18446744073709551615"),
            std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(parse_whole_number<int>("2147483647"), std::numeric_limits<int>::max());
  EXPECT_EQ(parse_whole_number<std::int32_t>("14"), 14);
}

TEST(ParseWholeNumber, RefusesSignsSpacesJunkAndOverflow) {
  for (const std::string text : {"", "-1", "+1", "-0", " 1", "1 ", "1,2", "12a", "0x10", "1e3", "1.0", "a",
                                 "\t3", "18446744073709551616", "99999999999999999999999"}) {
    EXPECT_EQ(parse_whole_number<std::uint64_t>(text), std::nullopt) << '"' << text << '"';
  }
  EXPECT_EQ(parse_whole_number<int>("2147483648"), std::nullopt);
  EXPECT_EQ(parse_whole_number<int>("-5"), std::nullopt);
  EXPECT_EQ(parse_whole_number<std::uint8_t>("256"), std::nullopt);
  EXPECT_EQ(parse_whole_number<std::uint8_t>("255"), std::uint8_t{255});
}

}  // namespace
}  // namespace breakup::io
