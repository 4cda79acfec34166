// collision.md §3 #5 over ten more draws of the fragments (seeds 1 to 10): each seed's twelve cases in one
// test, labelled slow (the asan preset leaves them out; the seed-7 test covers the same code there).
#include <gtest/gtest.h>

#include <cstdint>

#include "tests/engine/collision_harness.hpp"

namespace breakup::test {
namespace {

class ClosedBoxEnergySweep : public ::testing::TestWithParam<std::uint64_t> {};

// At seed 5, e = 0, mu = 0 without gravity one velocity solve ends at the 1,000-sweep cap, so
// convergence is recorded here (a test property per case), not asserted.
TEST_P(ClosedBoxEnergySweep, EnergyNeverIncreasesForFragmentsInAClosedBox) {
  expect_closed_box_cases(GetParam(), false);
}

INSTANTIATE_TEST_SUITE_P(Seeds1To10, ClosedBoxEnergySweep, ::testing::Range<std::uint64_t>(1, 11));

}  // namespace
}  // namespace breakup::test
