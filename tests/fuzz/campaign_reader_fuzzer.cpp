// libFuzzer target: io::parse_campaign on arbitrary text (keys, distributions, designs, grids; the case's
// targets are checked by load_campaign, which needs the case file). Bad input must end in io::InputError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "io/campaign_file.hpp"
#include "io/errors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    breakup::io::parse_campaign("campaign.toml", text);
  } catch (const breakup::io::InputError&) {
  }
  return 0;
}
