// collision.md §3 #5 over ten more draws of the fragments (seeds 1 to 10): each seed's twelve cases in one
// test, labelled slow (the asan preset leaves them out; the seed-7 test covers the same code there).
#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "tests/engine/collision_harness.hpp"

namespace breakup::test {
namespace {

class ClosedBoxEnergySweep : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(ClosedBoxEnergySweep, EnergyNeverIncreasesForFragmentsInAClosedBox) {
  for (const double e : {0.0, 0.5, 1.0}) {
    for (const double mu : {0.0, 0.5}) {
      for (const bool gravity : {false, true}) {
        SCOPED_TRACE("e " + std::to_string(e) + " mu " + std::to_string(mu) + (gravity ? " g on" : " g off"));
        ClosedBoxRun run;
        expect_energy_never_increases(e, mu, gravity, GetParam(), run);
        if (HasFatalFailure()) return;
        expect_closed_box_counters(run, e, mu, gravity);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds1To10, ClosedBoxEnergySweep, ::testing::Range<std::uint64_t>(1, 11));

}  // namespace
}  // namespace breakup::test
