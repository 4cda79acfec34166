// Philox streams: known answers, counter layout, uniform mapping, determinism, independence
// (reference/campaign.md §B1 and §(c) T0).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Random123/philox.h>
#include <gtest/gtest.h>

#include "samplers/samplers.hpp"

namespace breakup::samplers {
namespace {

// Random123 known-answer vectors for Philox4x32-10 (campaign.md §B1.1, from random123 tests/kat_vectors).
TEST(PhiloxKnownAnswers, Random123Vectors) {
  const r123::Philox4x32 philox;
  const r123::Philox4x32::ctr_type zeros = philox({{0, 0, 0, 0}}, {{0, 0}});
  EXPECT_EQ(zeros[0], 0x6627e8d5u);
  EXPECT_EQ(zeros[1], 0xe169c58du);
  EXPECT_EQ(zeros[2], 0xbc57ac4cu);
  EXPECT_EQ(zeros[3], 0x9b00dbd8u);
  const r123::Philox4x32::ctr_type ones =
      philox({{0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu}}, {{0xffffffffu, 0xffffffffu}});
  EXPECT_EQ(ones[0], 0x408f276du);
  EXPECT_EQ(ones[1], 0x41c83b0eu);
  EXPECT_EQ(ones[2], 0xa20bc7c6u);
  EXPECT_EQ(ones[3], 0x6d5451fdu);
}

// The same vectors through Stream pin the layout of campaign.md §B1.2: key = {seed lo, seed hi},
// counter = {draw >> 1, slot, run lo, run hi}, draw parity selecting words (0,1) or (2,3), high word first.
TEST(Stream, CounterLayoutReproducesKnownAnswers) {
  const Stream zero(0, 0, 0);
  EXPECT_EQ(zero.bits(0), 0x6627e8d5e169c58dull);
  EXPECT_EQ(zero.bits(1), 0xbc57ac4c9b00dbd8ull);
  const Stream ones(~std::uint64_t{0}, ~std::uint64_t{0}, 0xffffffffu);
  EXPECT_EQ(ones.bits(2 * std::uint64_t{0xffffffffu}), 0x408f276d41c83b0eull);
  EXPECT_EQ(ones.bits(2 * std::uint64_t{0xffffffffu} + 1), 0xa20bc7c66d5451fdull);
}

// Each argument lands in its own counter/key word: changing one 32-bit half changes the output, with the
// other words fixed. Oracle: direct Philox calls with the documented layout.
TEST(Stream, EachInputHalfFeedsItsOwnWord) {
  const std::uint64_t seed = 0x0123456789abcdefull;
  const std::uint64_t run = 0x00000005'00000007ull;  // 2^32 * 5 + 7, above 2^32 as in campaign.md T5
  const std::uint32_t slot = 0x00012345u;
  const r123::Philox4x32 philox;
  const r123::Philox4x32::ctr_type expected =
      philox({{3, slot, 0x00000007u, 0x00000005u}}, {{0x89abcdefu, 0x01234567u}});
  const Stream stream(seed, run, slot);
  EXPECT_EQ(stream.bits(6), (std::uint64_t{expected[0]} << 32) | expected[1]);
  EXPECT_EQ(stream.bits(7), (std::uint64_t{expected[2]} << 32) | expected[3]);
}

TEST(Stream, IsAPureFunctionOfItsInputs) {
  const Stream a(20121003, 12, kFirstParameterSlot + 3);
  const Stream b(20121003, 12, kFirstParameterSlot + 3);
  for (std::uint64_t draw = 0; draw < 100; ++draw) EXPECT_EQ(a.bits(draw), b.bits(draw));
  // Evaluation order does not matter: draw 57 alone equals draw 57 after the others.
  EXPECT_EQ(Stream(20121003, 12, kFirstParameterSlot + 3).bits(57), a.bits(57));
}

// Neighbouring seeds, runs and slots give unrelated draws: no equal 64-bit word among 4 x 1000 draws (a
// collision has probability ~ 1e-13 for independent words).
TEST(Stream, NeighbouringSeedsRunsAndSlotsDiffer) {
  std::vector<std::uint64_t> words;
  for (const Stream& stream : {Stream(1, 0, 0), Stream(2, 0, 0), Stream(1, 1, 0), Stream(1, 0, 1)})
    for (std::uint64_t draw = 0; draw < 1000; ++draw) words.push_back(stream.bits(draw));
  std::sort(words.begin(), words.end());
  EXPECT_EQ(std::adjacent_find(words.begin(), words.end()), words.end());
}

// The uniform is (k + 1/2) 2^-52 with k the top 52 bits (samplers.hpp), so it lies in [2^-53, 1 - 2^-53].
TEST(Stream, UniformIsTheDocumentedMapping) {
  const Stream stream(7, 3, 11);
  for (std::uint64_t draw = 0; draw < 1000; ++draw) {
    const double u = stream.uniform01(draw);
    EXPECT_EQ(u, (static_cast<double>(stream.bits(draw) >> 12) + 0.5) * 0x1p-52);
    EXPECT_GE(u, 0x1p-53);
    EXPECT_LE(u, 1.0 - 0x1p-53);
  }
}

// campaign.md T0: 10^6 draws, mean 0.5 +- 4 * 0.2887 / 1000 = 0.00115, KS against U(0,1) < 0.00195
// (alpha = 0.001, D_crit = 1.9495 / sqrt(n)).
TEST(Stream, UniformMomentsAndKolmogorovSmirnov) {
  constexpr std::uint64_t kCount = 1'000'000;
  const Stream stream(20121003, 0, kFirstParameterSlot);
  std::vector<double> u(kCount);
  double sum = 0.0;
  for (std::uint64_t i = 0; i < kCount; ++i) {
    u[i] = stream.uniform01(i);
    ASSERT_GT(u[i], 0.0);
    ASSERT_LT(u[i], 1.0);
    sum += u[i];
  }
  EXPECT_NEAR(sum / kCount, 0.5, 0.00115);
  std::sort(u.begin(), u.end());
  double distance = 0.0;
  for (std::uint64_t i = 0; i < kCount; ++i) {
    distance = std::max(
        {distance, static_cast<double>(i + 1) / kCount - u[i], u[i] - static_cast<double>(i) / kCount});
  }
  EXPECT_LT(distance, 0.00195);
}

// campaign.md T0: draws of slot 1 are unchanged when slot 2 draws 10 more numbers (no shared state at all).
TEST(Stream, SlotsDoNotShareState) {
  const Stream slot1(5, 9, 1);
  std::vector<std::uint64_t> before;
  for (std::uint64_t draw = 0; draw < 20; ++draw) before.push_back(slot1.bits(draw));
  const Stream slot2(5, 9, 2);
  for (std::uint64_t draw = 0; draw < 10; ++draw) EXPECT_NE(slot2.bits(draw), before[draw]);
  for (std::uint64_t draw = 0; draw < 20; ++draw) EXPECT_EQ(slot1.bits(draw), before[draw]);
}

// Slots are 64-bit FNV-1a of the name folded into [kFirstParameterSlot, kFirstPostProcessingSlot). FNV-1a
// test vectors (Noll's reference): "a" -> 0xaf63dc4c8601ec8c, "foobar" -> 0x85944171f73967e8.
TEST(ParameterSlot, IsFoldedFnv1aOfTheName) {
  const std::uint64_t range = std::uint64_t{kFirstPostProcessingSlot} - kFirstParameterSlot;
  EXPECT_EQ(parameter_slot("a"), kFirstParameterSlot + 0xaf63dc4c8601ec8cull % range);
  EXPECT_EQ(parameter_slot("foobar"), kFirstParameterSlot + 0x85944171f73967e8ull % range);
  EXPECT_EQ(parameter_slot(""), kFirstParameterSlot + 0xcbf29ce484222325ull % range);
  EXPECT_NE(parameter_slot("propulsion_bay_separation"), parameter_slot("equipped_bay_separation"));
}

}  // namespace
}  // namespace breakup::samplers
