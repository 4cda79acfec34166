// Statistics do not depend on how a campaign was run: `breakup campaign` with 1 and with 3 workers, then
// `breakup report`, gives identical /stats (h5diff) and identical CSV files (reference/campaign.md §c T6).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/support.hpp"

namespace breakup {
namespace {

namespace fs = std::filesystem;

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(ReportWorkers, BandsIdenticalForOneAndThreeWorkers) {
  const fs::path root = test::fresh_temp_dir("report_workers");
  const fs::path campaign = test::write_file(
      root / "campaign.toml", "case = \"" +
                                  (test::source_dir() / "configs/examples/point_mass_short.toml").string() +
                                  "\"\n" + R"(runs = 12
seed = 4242
design = "monte_carlo"

[[parameter]]
name = "entry_altitude"
target = "initial.altitude_km"
distribution = { normal = { mean = 129.0, sigma = 2.0 } }

[[parameter]]
name = "density_factor"
target = "environment.density_factor"
distribution = { uniform = { low = 0.8, high = 1.2 } }

[statistics]
time_grid_s = { start = 0.0, stop = 20.0, step = 0.5 }
altitude_grid_km = { start = 134.0, stop = 120.0, step = -0.5 }
time_bins_s = [0.0, 5.0, 10.0, 15.0, 20.0]
)");
  std::string output;
  for (const char* workers : {"1", "3"}) {
    const fs::path directory = root / workers;
    ASSERT_EQ(test::run_command(test::breakup_binary().string() + " campaign " + campaign.string() + " -o " +
                                    directory.string() + " --workers " + workers,
                                output),
              0)
        << output;
    ASSERT_EQ(
        test::run_command(test::breakup_binary().string() + " report " + directory.string() + " --no-figures",
                          output),
        0)
        << output;
  }
  ASSERT_EQ(test::run_command("h5diff " + (root / "1/campaign.h5").string() + " " +
                                  (root / "3/campaign.h5").string() + " /stats /stats",
                              output),
            0)
      << output;
  for (const auto& entry : fs::directory_iterator(root / "1/report/csv")) {
    const fs::path other = root / "3/report/csv" / entry.path().filename();
    EXPECT_EQ(read_all(entry.path()), read_all(other)) << entry.path().filename();
  }
  // the bands are not empty: every run is live at t = 10 s
  const std::string bands = read_all(root / "1/report/csv/bands_time_ball.csv");
  EXPECT_NE(bands.find("\n10,12,"), std::string::npos);
}

}  // namespace
}  // namespace breakup
