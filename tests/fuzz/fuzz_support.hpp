#pragma once
// Shared by the libFuzzer targets: a private scratch folder per process and writing an input into it (the
// readers take paths, as the command line gives them).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace breakup::fuzz {

/// /tmp/breakup_fuzz_<tag>_<pid>/, created on first use (left for inspection; small).
inline const std::filesystem::path& scratch(const std::string& tag) {
  static const std::filesystem::path folder = [&] {
    const std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("breakup_fuzz_" + tag + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
    return path;
  }();
  return folder;
}

/// Writes the input bytes to `path` (truncating) and returns it.
inline std::filesystem::path write_input(const std::filesystem::path& path, const std::uint8_t* data,
                                         std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace breakup::fuzz
