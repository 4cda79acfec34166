// libFuzzer target: io::load_atmosphere_csv on arbitrary bytes. Bad input must end in io::InputError.
#include <cstddef>
#include <cstdint>

#include "io/atmosphere_file.hpp"
#include "io/errors.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file =
      breakup::fuzz::write_input(breakup::fuzz::scratch("atmosphere") / "table.csv", data, size);
  try {
    breakup::io::load_atmosphere_csv(file);
  } catch (const breakup::io::InputError&) {
  }
  return 0;
}
