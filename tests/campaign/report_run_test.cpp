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

// Two 1 m cubes bolted together, the bolts failing at 100.5 km; 101 -> 99.5 km.
std::string two_cube_case() {
  return "name = \"two_cubes_short\"\nmaterials_file = \"" +
         (test::source_dir() / "configs" / "materials.toml").string() +
         "\"\n"
         "[[component]]\nname = \"front_cube\"\nshape = { type = \"box\", size_m = [1.0, 1.0, 1.0] }\n"
         "material = \"aluminium\"\nposition_m = [0.5, 0.0, 0.0]\n"
         "[[component]]\nname = \"rear_cube\"\nshape = { type = \"box\", size_m = [1.0, 1.0, 1.0] }\n"
         "material = \"aluminium\"\nposition_m = [-0.5, 0.0, 0.0]\n"
         "[[joint]]\nname = \"bolts\"\ncomponents = [\"front_cube\", \"rear_cube\"]\n"
         "trigger = { altitude_km = 100.5 }\n"
         "[initial]\naltitude_km = 101.0\nlatitude_deg = -21.1\nlongitude_deg = -174.1\nvelocity_m_s = "
         "7564.3\n"
         "flight_path_angle_deg = -1.4678\nheading_deg = 140.86\n"
         "attitude = { roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 40.0 }\n"
         "angular_velocity_deg_s = [3.0, 20.0, -7.0]\n"
         "[engine]\nintegrator = \"dopri5\"\nrtol = 1e-8\n"
         "[termination]\naltitude_km = 99.5\ntime_s = 60.0\n"
         "[output]\ninterval_s = 1.0\n";
}

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

TEST(RunReport, EveryFigureOfATwoBodyRun) {
  const fs::path dir = test::fresh_temp_dir("report_run");
  const fs::path case_file = test::write_file(dir / "two_cubes.toml", two_cube_case());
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
