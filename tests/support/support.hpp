#pragma once
// Shared helpers for the test suites.
#include <filesystem>
#include <string>

namespace breakup::test {

/// Root of the source tree: $BREAKUP_SOURCE_DIR if set, else the tree the tests were configured from.
std::filesystem::path source_dir();

/// Path of the built `breakup` executable (set by CTest through BREAKUP_BINARY).
std::filesystem::path breakup_binary();

/// A fresh, empty directory under the system temporary folder, unique per call; removed when the test process
/// exits with every test passed (set BREAKUP_KEEP_TEST_DIRS to keep it).
std::filesystem::path fresh_temp_dir(const std::string& tag);

/// Writes `text` to `path` (creating parent directories) and returns the path.
std::filesystem::path write_file(const std::filesystem::path& path, const std::string& text);

/// Runs a shell command, returns its exit code; stdout+stderr are captured into `output`.
int run_command(const std::string& command, std::string& output);

/// A short two-body case file text: two 1 m aluminium cubes bolted together, the bolts failing at 100.5 km,
/// flown from 101 to 99.5 km (about 8 s).
std::string two_cubes_short_case();

}  // namespace breakup::test
