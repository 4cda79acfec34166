// The campaign file parser (io/campaign_file.hpp): the example campaigns, strict keys, distribution and
// target checks with file:line, and the SHA-256 the campaign directories are keyed by.
#include "io/campaign_file.hpp"

#include <gtest/gtest.h>

#include <string>

#include "io/errors.hpp"
#include "tests/support/support.hpp"

namespace breakup::io {
namespace {

namespace fs = std::filesystem;

// FIPS 180-2 Appendix B.1-B.3 (SHA-256 examples) and the empty message (NIST CSRC example values).
TEST(Sha256, MatchesTheStandardsExamples) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// The study's parameter kinds (DESIGN.md §6) in configs/examples/campaign_sphere.toml, checked against
// sphere.toml.
TEST(CampaignFile, ParsesTheSphereExample) {
  const CampaignSpec spec = load_campaign(test::source_dir() / "configs/examples/campaign_sphere.toml");
  EXPECT_EQ(spec.name, "campaign_sphere");
  EXPECT_EQ(spec.run_count, 64u);
  EXPECT_EQ(spec.seed, 20121003u);
  EXPECT_EQ(spec.design, samplers::Design::monte_carlo);
  EXPECT_EQ(spec.case_path, (test::source_dir() / "configs/examples/sphere.toml").lexically_normal());
  ASSERT_EQ(spec.parameters.size(), 4u);
  const auto& altitude = std::get<samplers::Normal>(spec.parameters[0].distribution);
  EXPECT_EQ(altitude.mean, 65.0);
  EXPECT_EQ(altitude.sigma, 2.0);
  EXPECT_EQ(spec.parameters[0].unit, "km");
  EXPECT_TRUE(std::holds_alternative<samplers::HaarQuaternion>(spec.parameters[1].distribution));
  const auto& rate = std::get<samplers::MultivariateNormal>(spec.parameters[2].distribution);
  EXPECT_EQ(rate.mean(1), 10.0);
  EXPECT_EQ(rate.covariance(2, 2), 9.0);
  EXPECT_EQ(spec.parameters[2].unit, "deg/s");
  const auto& density = std::get<samplers::Uniform>(spec.parameters[3].distribution);
  EXPECT_EQ(density.low, 0.8);
  EXPECT_EQ(density.high, 1.2);
  ASSERT_TRUE(spec.statistics.altitude_grid_km.has_value());
  EXPECT_EQ(spec.statistics.altitude_grid_km->step, -0.25);
  EXPECT_EQ(spec.statistics.time_bins_s.size(), 6u);
}

class CampaignFileErrors : public ::testing::Test {
 protected:
  /// A campaign file in a fresh folder whose case is the short point-mass example.
  fs::path write_campaign(const std::string& body) {
    const fs::path folder = test::fresh_temp_dir("campaign_file");
    const std::string case_path = (test::source_dir() / "configs/examples/point_mass_short.toml").string();
    return test::write_file(folder / "c.toml", "case = \"" + case_path + "\"\n" + body);
  }
  static std::string error_of(const fs::path& file) {
    try {
      load_campaign(file);
    } catch (const InputError& error) {
      return error.what();
    }
    return "no error";
  }
};

constexpr const char* kHeader = "runs = 4\nseed = 1\ndesign = \"monte_carlo\"\n";

TEST_F(CampaignFileErrors, UnknownKeyNamesItsLine) {
  const fs::path file =
      write_campaign(std::string(kHeader) +
                     "[[parameter]]\nname = \"f\"\ntarget = \"environment.density_factor\"\n"
                     "distribution = { uniform = { low = 0.8, high = 1.2 } }\nsigma = 3\n");
  EXPECT_EQ(error_of(file), file.string() +
                                ":9:9: parameter[0].sigma: unknown key; accepted here: name, target, "
                                "distribution");
}

TEST_F(CampaignFileErrors, NonPositiveSigma) {
  const fs::path file = write_campaign(std::string(kHeader) +
                                       "[[parameter]]\nname = \"h\"\ntarget = \"initial.altitude_km\"\n"
                                       "distribution = { normal = { mean = 120.0, sigma = 0.0 } }\n");
  const std::string error = error_of(file);
  EXPECT_NE(error.find(file.string() + ":8:16: parameter[0].distribution:"), std::string::npos) << error;
  EXPECT_NE(error.find("sigma"), std::string::npos) << error;
}

TEST_F(CampaignFileErrors, CovarianceNotPositiveDefinite) {
  // Eigenvalues of [[1, 2], [2, 1]] are 3 and -1.
  const fs::path file =
      write_campaign(std::string(kHeader) +
                     "[[parameter]]\nname = \"w\"\ntarget = \"initial.angular_velocity_deg_s\"\n"
                     "distribution = { multivariate_normal = { mean = [0.0, 10.0, 0.0], "
                     "covariance = [[1, 2, 0], [2, 1, 0], [0, 0, 1]] } }\n");
  const std::string error = error_of(file);
  EXPECT_NE(error.find(file.string() + ":8:16: parameter[0].distribution:"), std::string::npos) << error;
  EXPECT_NE(error.find("positive definite"), std::string::npos) << error;
}

TEST_F(CampaignFileErrors, NonPositiveRunCount) {
  const fs::path file = write_campaign(
      "runs = 0\nseed = 1\ndesign = \"monte_carlo\"\n[[parameter]]\nname = \"f\"\n"
      "target = \"environment.density_factor\"\ndistribution = { uniform = { low = 0.8, high = 1.2 } }\n");
  EXPECT_EQ(error_of(file), file.string() + ":2:8: runs: expected an integer >= 1 (the number of runs N)");
}

// Issue 23: runs = 1000000000 made `plan` grow to 14.5 GB before it gave up. Refused where it is written,
// with the limit (io::kMaxRunCount = 1,000,000) and why; one run more than the limit is refused, the limit is
// not.
TEST_F(CampaignFileErrors, RunCountAboveTheLimitIsRefusedWithTheReason) {
  const std::string rest =
      "seed = 1\ndesign = \"monte_carlo\"\n[[parameter]]\nname = \"f\"\n"
      "target = \"environment.density_factor\"\ndistribution = { uniform = { low = 0.8, high = 1.2 } }\n";
  for (const char* runs : {"1000000000", "1000000000000", "1000001"}) {
    const fs::path file = write_campaign("runs = " + std::string(runs) + "\n" + rest);
    EXPECT_EQ(
        error_of(file),
        file.string() + ":2:8: runs: " + runs +
            " runs: above the limit of 1000000 runs a campaign may have (planning holds every run's "
            "inputs in memory, about 300 B a run, and campaign.h5 keeps a row per run); split the study "
            "into campaigns of different seeds");
  }
  EXPECT_EQ(load_campaign(write_campaign("runs = 1000000\n" + rest)).run_count, 1000000u);
  // 1e12 is a float in TOML: not a count.
  const std::string float_runs = error_of(write_campaign("runs = 1e12\n" + rest));
  EXPECT_NE(float_runs.find(":2:8: runs: expected an integer >= 1"), std::string::npos) << float_runs;
}

TEST_F(CampaignFileErrors, TargetTheCaseLacks) {
  const fs::path file =
      write_campaign(std::string(kHeader) +
                     "[[parameter]]\nname = \"t\"\ntarget = \"joint.j1.trigger.altitude_km\"\n"
                     "distribution = { normal = { mean = 73.0, sigma = 2.0 } }\n");
  const std::string error = error_of(file);
  EXPECT_EQ(error.rfind(file.string() + ":7:10: parameter[0].target: ", 0), 0u) << error;
}

TEST_F(CampaignFileErrors, TargetWidthMustMatchTheDistribution) {
  // A quaternion target takes 4 numbers; a uniform gives 1.
  const fs::path file =
      write_campaign(std::string(kHeader) +
                     "[[parameter]]\nname = \"q\"\ntarget = \"initial.attitude.quaternion_wxyz\"\n"
                     "distribution = { uniform = { low = 0.0, high = 1.0 } }\n");
  EXPECT_EQ(error_of(file).rfind(file.string() + ":7:10: parameter[0].target: ", 0), 0u) << error_of(file);
}

TEST(CampaignFile, SeedTakesAll64BitsAsADecimalString) {
  const std::string text =
      "case = \"x.toml\"\nruns = 2\nseed = \"18446744073709551615\"\ndesign = \"sobol\"\n[[parameter]]\n"
      "name = \"f\"\ntarget = \"environment.density_factor\"\ndistribution = { choice = { values = [0.9, "
      "1.1] } }\n";
  const CampaignSpec spec = parse_campaign("c.toml", text);
  EXPECT_EQ(spec.seed, 18446744073709551615u);  // 2^64 - 1
  EXPECT_EQ(spec.design, samplers::Design::sobol);
  EXPECT_EQ(std::get<samplers::Choice>(spec.parameters[0].distribution).weights,
            (std::vector<double>{1.0, 1.0}));
}

TEST(CampaignFile, UnitsFromKeySuffixes) {
  EXPECT_EQ(unit_of_key("joint.a.trigger.altitude_km"), "km");
  EXPECT_EQ(unit_of_key("initial.angular_velocity_deg_s"), "deg/s");
  EXPECT_EQ(unit_of_key("initial.velocity_m_s"), "m/s");
  EXPECT_EQ(unit_of_key("environment.density_factor"), "1");
  EXPECT_EQ(unit_of_key("initial.attitude.quaternion_wxyz"), "1");
}

}  // namespace
}  // namespace breakup::io
