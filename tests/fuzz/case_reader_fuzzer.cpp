// libFuzzer target: io::load_case on arbitrary bytes as case.toml, beside a copy of configs/materials.toml.
// Bad input must end in io::InputError (or io::MeshError from a named mesh file); anything else escaping,
// and any sanitizer report, is a finding.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "io/case_file.hpp"
#include "io/errors.hpp"
#include "io/mesh_file.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::filesystem::copy_file(std::filesystem::path(BREAKUP_SOURCE_DIR) / "configs/materials.toml",
                             breakup::fuzz::scratch("case") / "materials.toml",
                             std::filesystem::copy_options::overwrite_existing);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file =
      breakup::fuzz::write_input(breakup::fuzz::scratch("case") / "case.toml", data, size);
  try {
    breakup::io::load_case(file);
  } catch (const breakup::io::InputError&) {
  } catch (const breakup::io::MeshError&) {
  }
  return 0;
}
