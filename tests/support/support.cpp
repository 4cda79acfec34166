#include "tests/support/support.hpp"

#include <sys/wait.h>

#include <unistd.h>
#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <vector>

#include <gtest/gtest.h>

namespace breakup::test {

std::filesystem::path source_dir() {
  if (const char* env = std::getenv("BREAKUP_SOURCE_DIR")) return env;
  return BREAKUP_SOURCE_DIR_DEFAULT;
}

std::filesystem::path breakup_binary() {
  if (const char* env = std::getenv("BREAKUP_BINARY")) return env;
  throw std::runtime_error("BREAKUP_BINARY is not set: run the tests through ctest");
}

namespace {
/// The directories fresh_temp_dir made, removed when the test process exits with every test passed (kept
/// for a look otherwise, or with BREAKUP_KEEP_TEST_DIRS set); only by the process that made them, not by a
/// forked child.
class TempDirs {
 public:
  void add(const std::filesystem::path& dir) {
    const std::lock_guard<std::mutex> lock(mutex_);
    dirs_.push_back(dir);
  }
  ~TempDirs() {
    if (::getpid() != owner_ || std::getenv("BREAKUP_KEEP_TEST_DIRS") != nullptr) return;
    if (const auto* unit_test = ::testing::UnitTest::GetInstance();
        unit_test != nullptr && unit_test->Failed())
      return;
    for (const std::filesystem::path& dir : dirs_) {
      std::error_code ignored;  // a directory a test already removed, or one still in use elsewhere
      std::filesystem::remove_all(dir, ignored);
    }
  }

 private:
  pid_t owner_ = ::getpid();
  std::mutex mutex_;
  std::vector<std::filesystem::path> dirs_;
};
TempDirs& temp_dirs() {
  static TempDirs dirs;  // built at the first call, after gtest's UnitTest, so destroyed before it
  return dirs;
}
}  // namespace

std::filesystem::path fresh_temp_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("breakup_test_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  temp_dirs().add(dir);
  return dir;
}

std::filesystem::path write_file(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path.string());
  return path;
}

int run_command(const std::string& command, std::string& output) {
  output.clear();
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("popen failed for: " + command);
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) output += buffer.data();
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string two_cubes_short_case() {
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

}  // namespace breakup::test
