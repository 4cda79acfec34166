// Designs and run identity: Latin hypercube strata, Sobol points, stream stability, order independence
// (reference/campaign.md §B1, §(c) T5; issue 5 §1 and §6).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <unordered_map>
#include <vector>

#include <gtest/gtest.h>

#include "samplers/samplers.hpp"

namespace breakup::samplers {
namespace {

constexpr std::uint64_t kSeed = 20121003;

/// The study's uncertain inputs (issue 5 §1, campaign.md scope): three trigger altitudes N(73.0/71.2/69.4 km,
/// 2 km), Haar attitude, rotation rate N((0, 10, 0) deg/s, 3^2 I), density factor U(0.8, 1.2).
std::vector<Parameter> study_parameters() {
  return {
      {"propulsion_bay_separation", Normal{.mean = 73.0, .sigma = 2.0}},
      {"equipped_bay_separation", Normal{.mean = 71.2, .sigma = 2.0}},
      {"rebr_release", Normal{.mean = 69.4, .sigma = 2.0}},
      {"initial_attitude", HaarQuaternion{}},
      {"initial_rotation_rate",
       MultivariateNormal{Eigen::Vector3d(0.0, 10.0, 0.0), 9.0 * Eigen::Matrix3d::Identity()}},
      {"density_factor", Uniform{.low = 0.8, .high = 1.2}},
  };
}

/// Bitwise equality of two runs' samples (memcmp on the doubles, as campaign.md T5 asks).
bool bitwise_equal(const Sample& a, const Sample& b) {
  auto same = [](const std::vector<double>& x, const std::vector<double>& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
  };
  return same(a.standard, b.standard) && same(a.physical, b.physical);
}
bool bitwise_equal(const std::vector<Sample>& a, const std::vector<Sample>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!bitwise_equal(a[i], b[i])) return false;
  return true;
}

/// The uniforms behind a sample's standard-space values: u itself, or Phi(z) for normal variates.
std::vector<double> uniforms_of(const Distribution& distribution, const Sample& sample) {
  std::vector<double> u = sample.standard;
  if (std::holds_alternative<Normal>(distribution) ||
      std::holds_alternative<MultivariateNormal>(distribution))
    for (double& v : u) v = 0.5 * std::erfc(-v / std::numbers::sqrt2);
  return u;
}

// Oracle: counting. The stratum map must hit every value of [0, N) exactly once, for awkward N (1, powers of
// two and their neighbours, the study's 823) and several (seed, slot, dimension) keys.
TEST(LatinHypercubeStratum, IsAPermutationOfTheRuns) {
  for (const std::uint64_t n : {1u, 2u, 3u, 4u, 5u, 7u, 8u, 9u, 100u, 823u, 1024u, 1025u, 4097u}) {
    for (const std::uint32_t dimension : {0u, 1u, 7u}) {
      for (const std::uint64_t seed : {std::uint64_t{1}, kSeed}) {
        std::vector<int> hits(n, 0);
        for (std::uint64_t run = 0; run < n; ++run) {
          const std::uint64_t stratum = latin_hypercube_stratum(seed, parameter_slot("x"), dimension, run, n);
          ASSERT_LT(stratum, n);
          ++hits[stratum];
        }
        EXPECT_TRUE(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1; })) << n;
      }
    }
  }
}

// Different dimensions, slots and seeds give unrelated permutations: two random permutations of 823 share
// ~1 fixed point on average (Poisson(1)), so agreeing on more than 10 positions would mean they are not
// independent.
TEST(LatinHypercubeStratum, PermutationsDependOnSeedSlotAndDimension) {
  constexpr std::uint64_t kRuns = 823;
  auto agreements = [&](std::uint64_t seed_a, std::uint32_t slot_a, std::uint32_t dim_a, std::uint64_t seed_b,
                        std::uint32_t slot_b, std::uint32_t dim_b) {
    int same = 0;
    for (std::uint64_t run = 0; run < kRuns; ++run)
      same += latin_hypercube_stratum(seed_a, slot_a, dim_a, run, kRuns) ==
              latin_hypercube_stratum(seed_b, slot_b, dim_b, run, kRuns);
    return same;
  };
  const std::uint32_t slot = parameter_slot("x");
  EXPECT_LE(agreements(kSeed, slot, 0, kSeed, slot, 1), 10);
  EXPECT_LE(agreements(kSeed, slot, 0, kSeed, slot + 1, 0), 10);
  EXPECT_LE(agreements(kSeed, slot, 0, kSeed + 1, slot, 0), 10);
  int fixed_points = 0;  // and not the identity
  for (std::uint64_t run = 0; run < kRuns; ++run)
    fixed_points += latin_hypercube_stratum(kSeed, slot, 0, run, kRuns) == run;
  EXPECT_LE(fixed_points, 10);
}

// Issue 5 §6 "LHS stratification": with the study's N = 823 every dimension of every parameter puts exactly
// one run in each stratum [i/N, (i+1)/N) of its uniform, and that stratum is latin_hypercube_stratum's.
TEST(LatinHypercubeDesign, EachStratumIsHitOncePerDimension) {
  constexpr std::uint64_t kRuns = 823;
  const std::vector<Parameter> parameters = study_parameters();
  ASSERT_EQ(validate(parameters, kRuns, Design::latin_hypercube), "");
  std::vector<std::vector<std::vector<int>>> hits(parameters.size());
  for (std::size_t p = 0; p < parameters.size(); ++p)
    hits[p].assign(static_cast<std::size_t>(dimension(parameters[p].distribution)),
                   std::vector<int>(kRuns, 0));
  for (std::uint64_t run = 0; run < kRuns; ++run) {
    const std::vector<Sample> samples = sample_run(kSeed, run, kRuns, parameters, Design::latin_hypercube);
    for (std::size_t p = 0; p < parameters.size(); ++p) {
      const std::vector<double> u = uniforms_of(parameters[p].distribution, samples[p]);
      for (std::size_t d = 0; d < u.size(); ++d) {
        const auto stratum = static_cast<std::uint64_t>(std::floor(u[d] * kRuns));
        ASSERT_LT(stratum, kRuns);
        EXPECT_EQ(stratum, latin_hypercube_stratum(kSeed, parameter_slot(parameters[p].name),
                                                   static_cast<std::uint32_t>(d), run, kRuns));
        ++hits[p][d][stratum];
      }
    }
  }
  for (std::size_t p = 0; p < parameters.size(); ++p)
    for (const std::vector<int>& per_dimension : hits[p])
      EXPECT_TRUE(std::all_of(per_dimension.begin(), per_dimension.end(), [](int h) { return h == 1; }))
          << parameters[p].name;
}

// The jittered value (pi 2^m + j + 1/2) / (N 2^m) has an exact numerator and denominator below 2^52, so it is
// strictly inside its stratum's open interval after rounding. Checked over 20 seeds x 823 runs: every value
// in (0,1), and the runs of the top and bottom strata inside (1 - 1/N, 1) and (0, 1/N).
TEST(LatinHypercubeDesign, UniformsStayInsideTheOpenInterval) {
  constexpr std::uint64_t kRuns = 823;
  const std::vector<Parameter> parameters{{"u", Uniform{.low = 0.0, .high = 1.0}}};
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    for (std::uint64_t run = 0; run < kRuns; ++run) {
      const double u = sample_run(seed, run, kRuns, parameters, Design::latin_hypercube)[0].standard[0];
      ASSERT_GT(u, 0.0);
      ASSERT_LT(u, 1.0);
      const std::uint64_t stratum = latin_hypercube_stratum(seed, parameter_slot("u"), 0, run, kRuns);
      if (stratum == kRuns - 1) {
        EXPECT_GT(u, 1.0 - 1.0 / kRuns);
      }
      if (stratum == 0) {
        EXPECT_LT(u, 1.0 / kRuns);
      }
    }
  }
}

// The unshifted Sobol points against scipy.stats.qmc.Sobol(d=10, scramble=False), which uses the same Joe-Kuo
// direction numbers (new-joe-kuo-6.21201): points 0..15 in sixteenths (dimension 1 = van der Corput 0, 1/2,
// 3/4, 1/4, ...; dimension 2 = 0, 1/2, 1/4, 3/4, ...), and points 1000 and 123456 to 30 bits.
TEST(SobolPoint, MatchesTheJoeKuoSequence) {
  const int sixteenths[16][10] = {
      {0, 0, 0, 0, 0, 0, 0, 0, 0, 0},       {8, 8, 8, 8, 8, 8, 8, 8, 8, 8},
      {12, 4, 4, 4, 12, 12, 4, 12, 12, 12}, {4, 12, 12, 12, 4, 4, 12, 4, 4, 4},
      {6, 6, 10, 14, 6, 2, 6, 14, 14, 10},  {14, 14, 2, 6, 14, 10, 14, 6, 6, 2},
      {10, 2, 14, 10, 10, 14, 2, 2, 2, 6},  {2, 10, 6, 2, 2, 6, 10, 10, 10, 14},
      {3, 5, 15, 7, 9, 5, 7, 15, 15, 5},    {11, 13, 7, 15, 1, 13, 15, 7, 7, 13},
      {15, 1, 11, 3, 5, 9, 3, 3, 3, 9},     {7, 9, 3, 11, 13, 1, 11, 11, 11, 1},
      {5, 3, 5, 9, 15, 7, 1, 1, 1, 15},     {13, 11, 13, 1, 7, 15, 9, 9, 9, 7},
      {9, 7, 1, 13, 3, 11, 5, 13, 13, 3},   {1, 15, 9, 5, 11, 3, 13, 5, 5, 11},
  };
  std::vector<std::uint64_t> point(10);
  for (std::uint64_t index = 0; index < 16; ++index) {
    sobol_point(index, point);
    for (std::size_t d = 0; d < 10; ++d) {
      EXPECT_EQ(point[d] >> 60, static_cast<std::uint64_t>(sixteenths[index][d])) << index << " " << d;
      EXPECT_EQ(point[d] << 4, 0u) << "points 0..15 have 4-bit coordinates";
    }
  }
  const std::uint64_t thirty_bits[2][10] = {{235929600, 103809024, 556793856, 726663168, 300941312, 974127104,
                                             49283072, 965738496, 537919488, 74448896},
                                            {28450816, 196222976, 329916416, 483516416, 181657600, 218243072,
                                             768614400, 498278400, 758554624, 267427840}};
  const std::uint64_t far_indices[2] = {1000, 123456};
  for (int i = 0; i < 2; ++i) {
    sobol_point(far_indices[i], point);
    for (std::size_t d = 0; d < 10; ++d)
      EXPECT_EQ(point[d] >> 34, thirty_bits[i][d]) << far_indices[i] << " " << d;
  }
}

// The first 2^m points of a Sobol sequence put one point in each of the 2^m equal intervals of every
// coordinate (a (0, m, 1)-net in each dimension), and an XOR digital shift permutes those intervals: the
// shifted design of N = 1024 runs is therefore stratified like a Latin hypercube, for the study's 10
// dimensions.
TEST(SobolDesign, FirstPowerOfTwoPointsAreStratifiedAfterTheShift) {
  constexpr std::uint64_t kRuns = 1024;
  const std::vector<Parameter> parameters = study_parameters();
  std::vector<std::vector<int>> hits(10, std::vector<int>(kRuns, 0));
  for (std::uint64_t run = 0; run < kRuns; ++run) {
    const std::vector<Sample> samples = sample_run(kSeed, run, kRuns, parameters, Design::sobol);
    std::size_t global = 0;
    for (std::size_t p = 0; p < parameters.size(); ++p) {
      for (const double u : uniforms_of(parameters[p].distribution, samples[p])) {
        ASSERT_GT(u, 0.0);
        ASSERT_LT(u, 1.0);
        ++hits[global++][static_cast<std::size_t>(std::floor(u * kRuns))];
      }
    }
  }
  for (const std::vector<int>& per_dimension : hits)
    EXPECT_TRUE(std::all_of(per_dimension.begin(), per_dimension.end(), [](int h) { return h == 1; }));
}

// The shift is seed-derived: the design moves with the seed (and is not the unshifted sequence, whose run 0
// would be the origin).
TEST(SobolDesign, ShiftDependsOnTheSeed) {
  const std::vector<Parameter> parameters{{"u", Uniform{.low = 0.0, .high = 1.0}}};
  const double a = sample_run(1, 0, 16, parameters, Design::sobol)[0].standard[0];
  const double b = sample_run(2, 0, 16, parameters, Design::sobol)[0].standard[0];
  EXPECT_NE(a, b);
  EXPECT_GT(a, 0x1p-40);
}

// "Adding a parameter never changes another parameter's draws" (issue 5 §1): parameters are keyed by name, so
// inserting new ones before, between and after the study's leaves the study's samples bit-identical under
// Monte Carlo and Latin hypercube designs.
TEST(StreamStability, AddingParametersAnywhereLeavesOthersBitIdentical) {
  const std::vector<Parameter> base = study_parameters();
  std::vector<Parameter> extended = base;
  extended.insert(extended.begin(), Parameter{"cd_factor", Uniform{.low = 0.9, .high = 1.1}});
  extended.insert(extended.begin() + 3, Parameter{"extra_attitude", HaarQuaternion{}});
  extended.push_back(Parameter{"material", Choice{{1.0, 2.0}, {1.0, 1.0}}});
  const std::size_t positions[] = {1, 2, 4, 5, 6, 7};  // where base[i] ended up
  constexpr std::uint64_t kRuns = 64;
  for (const Design design : {Design::monte_carlo, Design::latin_hypercube}) {
    for (std::uint64_t run = 0; run < kRuns; ++run) {
      const std::vector<Sample> a = sample_run(kSeed, run, kRuns, base, design);
      const std::vector<Sample> b = sample_run(kSeed, run, kRuns, extended, design);
      for (std::size_t i = 0; i < base.size(); ++i)
        EXPECT_TRUE(bitwise_equal(a[i], b[positions[i]])) << base[i].name;
    }
  }
}

// Under Sobol the dimensions are allocated in parameter order (samplers.hpp): appending keeps the others
// identical.
TEST(StreamStability, AppendingAParameterLeavesSobolSamplesBitIdentical) {
  const std::vector<Parameter> base = study_parameters();
  std::vector<Parameter> extended = base;
  extended.push_back(Parameter{"cd_factor", Uniform{.low = 0.9, .high = 1.1}});
  for (std::uint64_t run = 0; run < 64; ++run) {
    const std::vector<Sample> a = sample_run(kSeed, run, 64, base, Design::sobol);
    std::vector<Sample> b = sample_run(kSeed, run, 64, extended, Design::sobol);
    b.pop_back();
    EXPECT_TRUE(bitwise_equal(a, b)) << run;
  }
}

// campaign.md T5: for seeds {1, 2^63 + 7} and runs {0, 1, 2^32 + 5} the inputs are reproducible bit for bit
// and do not depend on N (10 -> 10^4) under Monte Carlo and Sobol; run 2^32 + 5 is not run 5 (the run id's
// high word counts).
TEST(RunIdentity, RunsArePureFunctionsOfSeedAndRunId) {
  const std::vector<Parameter> parameters = study_parameters();
  for (const Design design : {Design::monte_carlo, Design::sobol}) {
    for (const std::uint64_t seed : {std::uint64_t{1}, (std::uint64_t{1} << 63) + 7}) {
      for (const std::uint64_t run : {std::uint64_t{0}, std::uint64_t{1}, (std::uint64_t{1} << 32) + 5}) {
        const std::uint64_t small_n = std::max<std::uint64_t>(10, run + 1);
        const std::vector<Sample> first = sample_run(seed, run, small_n, parameters, design);
        EXPECT_TRUE(bitwise_equal(first, sample_run(seed, run, small_n, parameters, design)));
        EXPECT_TRUE(bitwise_equal(first, sample_run(seed, run, small_n + 10'000, parameters, design)));
      }
    }
  }
  const std::uint64_t high_run = (std::uint64_t{1} << 32) + 5;
  EXPECT_FALSE(bitwise_equal(sample_run(1, high_run, high_run + 1, parameters, Design::monte_carlo),
                             sample_run(1, 5, high_run + 1, parameters, Design::monte_carlo)));
  EXPECT_FALSE(bitwise_equal(sample_run(1, 5, 10, parameters, Design::monte_carlo),
                             sample_run(2, 5, 10, parameters, Design::monte_carlo)));
}

// Issue 5 §1: the study's set is expressible and runs 0..N-1 evaluated in a shuffled order (a stride-37
// permutation of 64, then repeated) equal the in-order evaluation bit for bit, for every design.
TEST(RunIdentity, EvaluationOrderDoesNotMatter) {
  constexpr std::uint64_t kRuns = 64;
  const std::vector<Parameter> parameters = study_parameters();
  for (const Design design : {Design::monte_carlo, Design::latin_hypercube, Design::sobol}) {
    ASSERT_EQ(validate(parameters, kRuns, design), "");
    std::vector<std::vector<Sample>> in_order;
    for (std::uint64_t run = 0; run < kRuns; ++run)
      in_order.push_back(sample_run(kSeed, run, kRuns, parameters, design));
    for (std::uint64_t i = 0; i < 2 * kRuns; ++i) {
      const std::uint64_t run = (37 * i + 11) % kRuns;
      EXPECT_TRUE(bitwise_equal(in_order[run], sample_run(kSeed, run, kRuns, parameters, design))) << run;
    }
    // The physical widths are the study's: altitude 1, quaternion 4, rate 3, density 1.
    const std::size_t widths[] = {1, 1, 1, 4, 3, 1};
    for (std::size_t p = 0; p < parameters.size(); ++p) {
      EXPECT_EQ(in_order[0][p].physical.size(), widths[p]);
      EXPECT_EQ(static_cast<int>(in_order[0][p].standard.size()), dimension(parameters[p].distribution));
    }
  }
}

TEST(ValidateParameters, ReportsBadSetsAndRunCounts) {
  const std::vector<Parameter> study = study_parameters();
  EXPECT_EQ(validate(study, 823, Design::monte_carlo), "");
  EXPECT_EQ(validate({}, 1, Design::sobol), "");
  EXPECT_NE(validate(study, 0, Design::monte_carlo).find("runs"), std::string::npos);
  EXPECT_NE(validate(study, (std::uint64_t{1} << 32) + 1, Design::latin_hypercube).find("2^32"),
            std::string::npos);
  EXPECT_EQ(validate(study, (std::uint64_t{1} << 32) + 1, Design::monte_carlo), "");
  std::vector<Parameter> duplicated = study;
  duplicated.push_back(study[1]);
  EXPECT_NE(validate(duplicated, 10, Design::monte_carlo).find("declared twice"), std::string::npos);
  std::vector<Parameter> bad_sigma = study;
  bad_sigma[2].distribution = Normal{.mean = 69.4, .sigma = 0.0};
  EXPECT_NE(validate(bad_sigma, 10, Design::monte_carlo).find("'rebr_release': normal: sigma"),
            std::string::npos);
  std::vector<Parameter> unnamed = study;
  unnamed[0].name.clear();
  EXPECT_NE(validate(unnamed, 10, Design::monte_carlo).find("empty name"), std::string::npos);
  std::vector<Parameter> too_wide;
  for (int i = 0; i < 1223; ++i)
    too_wide.push_back({"q" + std::to_string(i), HaarQuaternion{}});  // 3669 dimensions
  EXPECT_NE(validate(too_wide, 10, Design::sobol).find("at most 3667"), std::string::npos);
  EXPECT_EQ(validate(too_wide, 10, Design::monte_carlo), "");
}

// Two names with the same slot would share a stream: validate() must say so. A colliding pair is found by
// brute force (birthday bound: ~ 10^5 names for a 32-bit range) and then handed to validate().
TEST(ValidateParameters, ReportsSlotCollisions) {
  std::unordered_map<std::uint32_t, std::string> seen;
  std::string first;
  std::string second;
  for (int i = 0; first.empty(); ++i) {
    const std::string name = "p" + std::to_string(i);
    const auto [it, inserted] = seen.emplace(parameter_slot(name), name);
    if (!inserted) {
      first = it->second;
      second = name;
    }
  }
  const std::vector<Parameter> colliding{{first, Uniform{}}, {second, Uniform{}}};
  EXPECT_NE(validate(colliding, 10, Design::monte_carlo).find("same random slot"), std::string::npos);
}

}  // namespace
}  // namespace breakup::samplers
