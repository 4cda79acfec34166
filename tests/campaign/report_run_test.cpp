// scripts/report.py on a real run (issue 4 §4): a two-body run's single-run figures, headless.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/support.hpp"

namespace fs = std::filesystem;
using namespace breakup;

namespace {

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

TEST(RunReport, EveryFigureOfATwoBodyRun) {
  const fs::path dir = test::fresh_temp_dir("report_run");
  const fs::path case_file = test::write_file(dir / "two_cubes.toml", test::two_cubes_short_case());
  std::string output;
  ASSERT_EQ(test::run_command(test::breakup_binary().string() + " run " + case_file.string() + " -o " +
                                  (dir / "run").string(),
                              output),
            0)
      << output;
  ASSERT_EQ(test::run_command("MPLBACKEND=Agg /usr/bin/python3 " +
                                  (test::source_dir() / "scripts/report.py").string() + " " +
                                  (dir / "run").string() + " --bodies front_cube,rear_cube",
                              output),
            0)
      << output;
  // scripts/report.py run_report: four figures (the rear cube's path in the front cube's frame among them).
  const std::string page = read_all(dir / "run" / "report" / "index.html");
  for (const char* name :
       {"altitude_time.png", "omega_altitude.png", "relative_path.png", "thermal_altitude.png"}) {
    const fs::path png = dir / "run" / "report" / name;
    ASSERT_TRUE(fs::exists(png)) << name;
    EXPECT_GT(fs::file_size(png), 1000u) << name;
    EXPECT_EQ(read_all(png).substr(1, 3), "PNG") << name;
    EXPECT_NE(page.find(std::string("src=\"") + name + "\""), std::string::npos) << name;
  }
  EXPECT_NE(page.find("bolts: two_cubes_short -&gt; front_cube, rear_cube"), std::string::npos);
}
